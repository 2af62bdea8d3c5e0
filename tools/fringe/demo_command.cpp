// `fringe demo --still`: renders one synthetic fringe capture of a known scene, decodes it with
// the uncalibrated decoder and reports how close the result is to the truth. (`fringe demo`
// without --still runs the live pipeline: live_commands.cpp.)
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "args.h"
#include "commands.h"
#include "fringe/capture/synthetic_fringes.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/writers.h"

namespace fringe::tools {

int runStillDemo(int argc, char** argv) {
  ArgParser p("demo --still", "[-o DIR] [options]",
              "Renders three fringe images of a synthetic scene (a sphere on a plane, sensor noise\n"
              "included), writes them to DIR/capture/, decodes them into DIR/ exactly as `fringe\n"
              "decode` would, and compares the unwrapped phase with the scene's true phase.");
  p.option("output", "DIR", "output folder", "fringe-demo-still");
  p.alias('o', "output");
  p.option("scene", "NAME", "plane, sphere, steps or two-objects", "sphere");
  p.option("size", "WxH", "camera resolution", "640x480");
  p.option("noise", "SIGMA", "sensor noise, grey levels", "1");
  p.option("unwrap", "quality|fast", "spatial unwrapping mode", "quality");
  if (const auto code = parseCommandLine(p, "demo --still", argc, argv, false)) return *code;
  Status status;
  capture::SyntheticOptions scene;
  auto shape = capture::parseSyntheticShape(p.get("scene").value_or("sphere"));
  if (!shape) return reportFailure("demo", shape.status());
  scene.shape = *shape;
  auto size = parseSize(p.get("size").value_or("640x480"));
  if (!size) return reportFailure("demo", size.status());
  scene.width = size->first;
  scene.height = size->second;
  auto noise = p.getDouble("noise", 1.0, 0.0, 100.0);
  if (!noise) return reportFailure("demo", noise.status());
  scene.noise_sigma = *noise;
  auto mode = p.getChoice("unwrap", "quality", {"quality", "fast"});
  if (!mode) return reportFailure("demo", mode.status());
  const auto problems = scene.check();
  if (!problems.empty()) return reportFailure("demo", invalidArgument(problems.front()));

  auto capture = capture::renderSyntheticFringes(scene);
  if (!capture) return reportFailure("demo", capture.status());
  const std::string out = p.get("output").value_or("fringe-demo-still");
  const std::string capture_dir = (std::filesystem::path(out) / "capture").string();
  status = io::prepareOutputDirectory(capture_dir);
  if (!status.isOk()) return reportFailure("demo", status);

  DecodeJob job;
  job.output_dir = out;
  job.options.unwrap.mode = *mode == "quality" ? decode::UnwrapMode::kQuality : decode::UnwrapMode::kFast;
  std::array<io::LoadedImage, 3> frames;
  for (int k = 0; k < 3; ++k) {
    const std::string name = (std::filesystem::path(capture_dir) / ("phase" + std::to_string(k + 1) + ".png")).string();
    status = io::writePng8(name, capture->frames8[std::size_t(k)].cview(), scene.width, 1);
    if (!status.isOk()) return reportFailure("demo", status);
    job.inputs.push_back(name);
    io::LoadedImage& f = frames[std::size_t(k)];
    f.width = scene.width;
    f.height = scene.height;
    f.luma8 = std::move(capture->frames8[std::size_t(k)]);
  }
  std::printf("rendered %s scene %dx%d (noise %.1f grey levels) -> %s/phase1.png phase2.png phase3.png\n",
              capture::toString(scene.shape), scene.width, scene.height, scene.noise_sigma,
              capture_dir.c_str());
  status = decodeAndWrite(job, frames);
  if (!status.isOk()) return reportFailure("demo", status);

  // Compare with the truth: read back the phase map just written, remove the arbitrary
  // per-region offset (spatial unwrapping is relative) and count pixels off by a fringe.
  auto phase = io::readExr((std::filesystem::path(out) / "phase.exr").string());
  if (phase && !phase->channels.empty()) {
    const auto& u = phase->channels[0].second;
    double offset_sum = 0.0;
    uint64_t n = 0, wrong = 0, lit = 0;
    for (std::size_t i = 0; i < u.size(); ++i) {
      const float t = capture->true_phase.data()[i];
      if (!std::isnan(t)) ++lit;
      if (std::isnan(u[i]) || std::isnan(t)) continue;
      offset_sum += double(u[i]) - double(t);
      ++n;
    }
    const double turns = n ? std::round(offset_sum / double(n) / (2.0 * M_PI)) : 0.0;
    double sq = 0.0;
    for (std::size_t i = 0; i < u.size(); ++i) {
      const float t = capture->true_phase.data()[i];
      if (std::isnan(u[i]) || std::isnan(t)) continue;
      const double e = double(u[i]) - double(t) - turns * 2.0 * M_PI;
      if (std::fabs(e) > M_PI) ++wrong;
      sq += e * e;
    }
    std::printf("against the truth: %.1f%% of lit pixels decoded, phase RMS error %.4f rad, "
                "%llu pixel%s off by a fringe\n",
                lit ? 100.0 * double(n) / double(lit) : 0.0, n ? std::sqrt(sq / double(n)) : 0.0,
                static_cast<unsigned long long>(wrong), wrong == 1 ? "" : "s");
  }
  std::printf("outputs: %s/cloud.ply mesh.obj depth.exr phase.exr depth.png texture.png "
              "depth-preview.png report.json\n",
              out.c_str());
  return 0;
}

}  // namespace fringe::tools
