// OpenEXR float channels, written atomically.
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfStringAttribute.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImathBox.h>

#include <exception>

#include "fringe/io/atomic_file.h"
#include "fringe/io/writers.h"

namespace fringe::io {

Status writeExr(const std::string& path, const std::vector<ExrChannel>& channels) {
  return writeExr(path, channels, ExrOptions{});
}

Status writeExr(const std::string& path, const std::vector<ExrChannel>& channels, const ExrOptions& options) {
  if (channels.empty()) return invalidArgument("EXR needs at least one channel");
  const int width = channels[0].plane.width();
  const int height = channels[0].plane.height();
  AtomicOutput out(path);
  try {
    Imf::Header header(width, height);
    header.compression() = options.fast_compression ? Imf::NO_COMPRESSION : Imf::ZIP_COMPRESSION;
    for (const auto& [name, value] : options.attributes) header.insert(name, Imf::StringAttribute(value));
    Imf::FrameBuffer frame_buffer;
    for (const ExrChannel& c : channels) {
      header.channels().insert(c.name, Imf::Channel(Imf::FLOAT));
      frame_buffer.insert(
          c.name, Imf::Slice(Imf::FLOAT,
                             reinterpret_cast<char*>(const_cast<float*>(c.plane.data())),
                             sizeof(float), sizeof(float) * std::size_t(c.plane.stride())));
    }
    Imf::OutputFile file(out.tempPath().c_str(), header);
    file.setFrameBuffer(frame_buffer);
    file.writePixels(height);
  } catch (const std::exception& e) {
    return ioError("cannot write " + path + ": " + e.what());
  }
  return out.commit();
}

Result<ExrImage> readExr(const std::string& path) {
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i window = file.header().dataWindow();
    ExrImage image;
    image.width = window.max.x - window.min.x + 1;
    image.height = window.max.y - window.min.y + 1;
    Imf::FrameBuffer frame_buffer;
    const std::size_t count = std::size_t(image.width) * std::size_t(image.height);
    for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
      image.channels.emplace_back(it.name(), std::vector<float>(count));
    }
    for (auto& [name, data] : image.channels) {
      char* base = reinterpret_cast<char*>(data.data()) -
                   (std::ptrdiff_t(window.min.x) + std::ptrdiff_t(window.min.y) * image.width) *
                       std::ptrdiff_t(sizeof(float));
      frame_buffer.insert(name, Imf::Slice(Imf::FLOAT, base, sizeof(float),
                                           sizeof(float) * std::size_t(image.width)));
    }
    file.setFrameBuffer(frame_buffer);
    file.readPixels(window.min.y, window.max.y);
    for (auto it = file.header().begin(); it != file.header().end(); ++it) {
      if (const auto* text = dynamic_cast<const Imf::StringAttribute*>(&it.attribute())) {
        image.attributes.emplace_back(it.name(), text->value());
      }
    }
    return image;
  } catch (const std::exception& e) {
    return badInput(path + ": not a readable EXR file (" + e.what() + ")");
  }
}

}  // namespace fringe::io
