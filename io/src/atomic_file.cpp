// Atomic file replacement: temp file in the same folder, fsync, rename, fsync the folder.
#include "fringe/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace fringe::io {
namespace {

std::string makeTempPath(const std::string& final_path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(final_path);
  std::string name = ".";  // appended piecewise: GCC 12 warns falsely on chained operator+
  name += p.filename().string();
  name += ".tmp-";
  name += std::to_string(::getpid());
  name += '-';
  name += std::to_string(counter.fetch_add(1));
  return (p.parent_path() / name).string();
}

Status syncPath(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) return ioError("cannot open " + path + ": " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && !(directory && err == EINVAL)) {
    return ioError("cannot flush " + path + " to disk: " + std::strerror(err));
  }
  return Status::ok();
}

}  // namespace

AtomicOutput::AtomicOutput(std::string final_path)
    : final_path_(std::move(final_path)), temp_path_(makeTempPath(final_path_)) {}

AtomicOutput::AtomicOutput(AtomicOutput&& other) noexcept
    : final_path_(std::move(other.final_path_)),
      temp_path_(std::move(other.temp_path_)),
      committed_(other.committed_) {
  other.committed_ = true;  // the moved-from object owns no temporary file any more
}

AtomicOutput::~AtomicOutput() {
  if (!committed_ && !temp_path_.empty()) ::unlink(temp_path_.c_str());
}

Status AtomicOutput::commit() {
  FRINGE_RETURN_IF_ERROR(syncPath(temp_path_, false));
  if (::rename(temp_path_.c_str(), final_path_.c_str()) != 0) {
    return ioError("cannot move " + temp_path_ + " to " + final_path_ + ": " + std::strerror(errno));
  }
  committed_ = true;
  const std::string dir = std::filesystem::path(final_path_).parent_path().string();
  return syncPath(dir.empty() ? "." : dir, true);
}

Status writeFileAtomically(const std::string& path, std::string_view bytes) {
  AtomicOutput out(path);
  const int fd = ::open(out.tempPath().c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return ioError("cannot create " + path + ": " + std::strerror(errno));
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      return ioError("cannot write " + path + ": " + std::strerror(err));
    }
    written += std::size_t(n);
  }
  if (::close(fd) != 0) return ioError("cannot write " + path + ": " + std::strerror(errno));
  return out.commit();
}

Status prepareOutputDirectory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return ioError("cannot create output folder " + dir + ": " + ec.message());
  if (!std::filesystem::is_directory(dir, ec)) {
    return ioError("output path " + dir + " exists and is not a folder");
  }
  const std::string probe = (std::filesystem::path(dir) / ".fringe-write-test").string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return ioError("cannot write to output folder " + dir + ": " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
  return Status::ok();
}

}  // namespace fringe::io
