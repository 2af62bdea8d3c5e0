// `fringe simulate`: render pattern captures on the virtual rig, with ground truth.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "args.h"
#include "commands.h"
#include "fringe/capture/virtual_rig.h"
#include "fringe/core/clock.h"
#include "fringe/decode/metric_decoder.h"
#include "fringe/io/atomic_file.h"
#include "fringe/io/calibration_file.h"
#include "fringe/io/writers.h"

namespace fringe::tools {

namespace {

// What `fringe simulate` is told besides the scene and calibration (--scene, --calib). The
// photometric ranges are the command line's (tighter than PhotometricOptions::check()'s, which
// the rig applies too); the pattern set's are PatternSetSpec::check()'s.
struct SimulateOptions {
  std::string output;
  std::string patterns_dir;  // project these PNGs; "": generate `pattern_set`
  decode::PatternSetSpec pattern_set;
  capture::PhotometricOptions photometric;
  int seed = 1;               // into photometric.seed
  std::optional<int> frames;  // unset: one per pattern

  // The pattern set's problems too, so its projector size must be set first.
  std::vector<std::string> check() const {
    std::vector<std::string> problems;
    const double gamma = photometric.projector_response.gamma;
    if (!(gamma >= 0.1 && gamma <= 10.0)) problems.push_back("gamma must be 0.1..10");
    if (!(photometric.read_noise >= 0.0 && photometric.read_noise <= 100.0))
      problems.push_back("noise must be 0..100 grey levels");
    if (!(photometric.exposure >= 1e-3 && photometric.exposure <= 100.0))
      problems.push_back("exposure must be 0.001..100 (fraction of full scale)");
    if (!(photometric.ambient >= 0.0 && photometric.ambient <= 10.0))
      problems.push_back("ambient light must be 0..10 (relative to the projector's white)");
    if (!(photometric.camera_blur_pixels >= 0.0 && photometric.camera_blur_pixels <= 50.0))
      problems.push_back("blur must be 0..50 pixels");
    if (seed < 0 || seed > (1 << 30)) problems.push_back("the seed must be 0..2^30");
    if (frames && (*frames < 1 || *frames > 100000)) problems.push_back("frames must be 1..100000");
    if (patterns_dir.empty())
      for (auto& p : pattern_set.check()) problems.push_back(p);
    return problems;
  }
};

}  // namespace

int runSimulate(int argc, char** argv) {
  ArgParser p(
      "simulate", "-o DIR [options]",
      "Renders what the virtual rig's camera sees while its projector shows each pattern of a\n"
      "set, on a ray-cast scene, and writes the camera frames (DIR/NN-name.png, in projection\n"
      "order), the ground truth (DIR/truth.exr: Z, X, Y in mm, projector_u, projector_v,\n"
      "visibility 0 nothing / 1 seen but unlit / 2 lit) and the calibration used\n"
      "(DIR/calib.yml). With no options: the built-in rig, scene and Gray-code set.\n"
      "Scene spec: objects separated by ';' (or a file with one per line), e.g.\n"
      "  \"plane at=0,0,1300; sphere r=150 at=-150,-20,950; steps size=300,360,150 "
      "at=220,20,1100\"\n"
      "Shapes plane [size=W,H], sphere r=R, box size=W,H,D, steps size=W,H,D count=N,\n"
      "mesh file=PATH [scale=S]; on all: at=X,Y,Z rot=RX,RY,RZ (deg) albedo=A vel=... spin=...");
  SimulateOptions o;
  capture::PhotometricOptions& ph = o.photometric;
  p.bind("output", o.output, "DIR", "output folder (created if missing)");
  p.alias('o', "output");
  p.option("scene", "SPEC|FILE", "scene spec, or a file holding one", "built-in scene");
  p.option("calib", "FILE", "rig calibration (OpenCV YAML)",
           "built-in 1280x1024 camera + 1280x800 projector");
  p.bind("patterns", o.patterns_dir, "DIR",
         "project these PNGs (sorted by name) instead of generating a set");
  addPatternSetOptions(p, o.pattern_set, true);
  p.bind("gamma", ph.projector_response.gamma, "G", "projector gamma (its response p^G)");
  p.bind("noise", ph.read_noise, "SIGMA", "camera read noise, 8-bit grey levels");
  p.bind("exposure", ph.exposure, "E",
         "signal for albedo 1 under projector white at 1 m, fraction of full scale");
  p.bind("ambient", ph.ambient, "A", "ambient light, relative to the projector's white");
  p.bind("blur", ph.camera_blur_pixels, "SIGMA", "camera defocus, pixels");
  p.bindChoice<int>("bit-depth", ph.bit_depth, {{"8", 8}, {"10", 10}, {"12", 12}, {"16", 16}},
                    "camera bit depth (above 8: 16-bit PNG, MSB-aligned)");
  p.bindWith("frames", "N",
             "frames to capture, cycling through the patterns (motion advances per frame)",
             "one per pattern", [&o](const std::string& text) {
               int count = 0;
               const char* end = text.data() + text.size();
               const auto r = std::from_chars(text.data(), end, count);
               if (text.empty() || r.ec != std::errc() || r.ptr != end)
                 return invalidArgument("--frames must be a whole number, got '" + text + "'");
               o.frames = count;
               return Status::ok();
             });
  p.bind("seed", o.seed, "N", "noise seed");
  if (const auto code = parseCommandLine(p, "simulate", argc, argv, false)) return *code;
  if (o.output.empty()) return reportFailure("simulate", invalidArgument("missing -o DIR"));

  auto calibration = calibrationFrom(p);
  if (!calibration) return reportFailure("simulate", calibration.status());
  const decode::RigCalibration rig = *calibration;
  auto scene_read = sceneFrom(p);
  if (!scene_read) return reportFailure("simulate", scene_read.status());
  const capture::SceneSpec scene = *scene_read;
  o.pattern_set = patternSetFrom(p, o.pattern_set);
  o.pattern_set.projector_width = rig.projector.width;
  o.pattern_set.projector_height = rig.projector.height;
  if (const auto problems = o.check(); !problems.empty())
    return reportFailure("simulate", invalidArgument(joinProblems(problems)));
  ph.seed = uint32_t(o.seed);

  // The patterns: a folder of PNGs, or a generated set.
  std::vector<Image<float>> patterns;
  std::vector<std::string> names;
  if (!o.patterns_dir.empty()) {
    std::vector<std::filesystem::path> files;
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(o.patterns_dir, ec)) {
      if (entry.path().extension() == ".png") files.push_back(entry.path());
    }
    if (ec)
      return reportFailure("simulate", notFound("cannot read pattern folder " + o.patterns_dir +
                                                ": " + ec.message()));
    if (files.empty())
      return reportFailure("simulate", badInput("no .png patterns in " + o.patterns_dir));
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      auto image = io::loadImage(f.string());
      if (!image) return reportFailure("simulate", image.status());
      if (image->width != rig.projector.width || image->height != rig.projector.height) {
        return reportFailure(
            "simulate", badInput("pattern " + f.string() + " is " + std::to_string(image->width) +
                                 "x" + std::to_string(image->height) + " but the projector is " +
                                 std::to_string(rig.projector.width) + "x" +
                                 std::to_string(rig.projector.height)));
      }
      Image<float> unit(image->width, image->height);
      if (image->bit_depth == 8)
        capture::patternToUnit(image->luma8.cview(), unit.view());
      else
        capture::patternToUnit(image->luma16.cview(), unit.view());
      patterns.push_back(std::move(unit));
      names.push_back(f.stem().string());
    }
  } else {
    const decode::PatternSetSpec& spec = o.pattern_set;
    auto set = decode::generatePatternSet(spec);
    if (!set) return reportFailure("simulate", set.status());
    patterns = std::move(set.value());
    for (int i = 0; i < int(patterns.size()); ++i) {
      char name[96];
      std::snprintf(name, sizeof(name), "%02d-%s", i + 1, spec.frameName(i).c_str());
      names.push_back(name);
    }
  }
  const int frame_count = o.frames.value_or(int(patterns.size()));

  auto made = capture::VirtualRig::create(rig, scene, ph);
  if (!made) return reportFailure("simulate", made.status());
  capture::VirtualRig& virtual_rig = **made;
  Status status = io::prepareOutputDirectory(o.output);
  if (!status.isOk()) return reportFailure("simulate", status);
  const std::filesystem::path dir(o.output);
  Stopwatch timer;
  Image<uint8_t> frame8(rig.camera.width, rig.camera.height);
  Image<uint16_t> frame16(rig.camera.width, rig.camera.height);
  const bool cycling = o.frames.has_value();
  for (int f = 0; f < frame_count; ++f) {
    const std::size_t k = std::size_t(f) % patterns.size();
    char name[128];
    if (cycling)
      std::snprintf(name, sizeof(name), "frame-%05d-%s.png", f, names[k].c_str());
    else
      std::snprintf(name, sizeof(name), "%s.png", names[k].c_str());
    const std::string path = (dir / name).string();
    if (ph.bit_depth == 8) {
      status = virtual_rig.render(f, patterns[k].cview(), frame8.view());
      if (status.isOk()) status = io::writePng8(path, frame8.cview(), frame8.width(), 1);
    } else {
      status = virtual_rig.render(f, patterns[k].cview(), frame16.view());
      if (status.isOk()) status = io::writePng16(path, frame16.cview());
    }
    if (!status.isOk()) return reportFailure("simulate", status);
    if (f == 0 || virtual_rig.sceneMoves()) {
      auto truth = virtual_rig.truth(f);
      if (!truth) return reportFailure("simulate", truth.status());
      const capture::GroundTruth& t = **truth;
      Image<float> visibility(t.visibility.width(), t.visibility.height());
      for (std::size_t i = 0; i < visibility.pixelCount(); ++i)
        visibility.data()[i] = float(t.visibility.data()[i]);
      char truth_name[64];
      if (virtual_rig.sceneMoves())
        std::snprintf(truth_name, sizeof(truth_name), "truth-%05d.exr", f);
      else
        std::snprintf(truth_name, sizeof(truth_name), "truth.exr");
      status = io::writeExr((dir / truth_name).string(), {{"Z", t.depth.cview()},
                                                          {"X", t.x.cview()},
                                                          {"Y", t.y.cview()},
                                                          {"projector_u", t.projector_u.cview()},
                                                          {"projector_v", t.projector_v.cview()},
                                                          {"visibility", visibility.cview()}});
      if (!status.isOk()) return reportFailure("simulate", status);
    }
  }
  status = io::writeCalibration(dir / "calib.yml", rig);
  if (!status.isOk()) return reportFailure("simulate", status);
  auto truth = virtual_rig.truth(0);
  std::printf(
      "simulated %d frame%s of %zu objects on a %dx%d camera (%d-bit), %llu lit pixels, %.0f ms -> "
      "%s\n",
      frame_count, frame_count == 1 ? "" : "s", scene.objects.size(), rig.camera.width,
      rig.camera.height, ph.bit_depth, static_cast<unsigned long long>((*truth)->lit_pixels),
      timer.elapsedMs(), o.output.c_str());
  return 0;
}

namespace {

// What the response table did, and whether pre-compensated patterns are the better cure.
nlohmann::json responseCorrectionReport(const decode::MetricDecoder& decoder, const std::string& response) {
  const decode::PhaseCorrection& table = decoder.phaseCorrection();
  nlohmann::json out = {{"mode", response}, {"table_max_rad", table.maxError()}};
  if (table.isIdentity() && decoder.responseBlurPx() == 0.0 && !decoder.responseAttenuation().estimated) {
    out["note"] = response == "none" ? "not corrected" : "nothing to correct: the chain is linear";
    return out;
  }
  const decode::ResponseAttenuation& a = decoder.responseAttenuation();
  out["harmonic_blur_px"] = decoder.responseBlurPx();
  out["harmonic_blur"] = decoder.options().response_blur_px < 0.0 ? (a.estimated ? "measured" : "too few fringe pixels to measure: none assumed") : "given";
  if (a.estimated) {
    out["phase_ripple_rad"] = {{"uncorrected", a.ripple_uncorrected},
                               {"curve_only_table", a.ripple_curve_only},
                               {"corrected", a.ripple_corrected},
                               {"pixels", a.pixels}};
  }
  out["advice"] =
      "the table removes the response's ripple but not the noise it adds (the dark half of each fringe rests on "
      "fewer grey levels): for new captures, project patterns pre-compensated for the response "
      "(fringe patterns --precompensate --calib, decode with --response precompensated)";
  return out;
}

}  // namespace

Status metricDecodeAndWrite(const std::string& calib_path, const decode::RigCalibration& rig,
                            const decode::MetricDecodeOptions& options, const std::string& response,
                            const std::vector<std::string>& files, const std::string& output_dir,
                            const OutputSelection& outputs) {
  if (int(files.size()) != options.patterns.frameCount()) {
    return invalidArgument(std::string("the ") + decode::toString(options.patterns.method) +
                           " set (period " + std::to_string(int(options.patterns.period)) +
                           " px, " + std::to_string(rig.projector.width) + "x" +
                           std::to_string(rig.projector.height) + " projector) has " +
                           std::to_string(options.patterns.frameCount()) + " frames but " +
                           std::to_string(files.size()) + " images were given");
  }
  Stopwatch load_timer;
  std::vector<io::LoadedImage> images;
  for (const auto& f : files) {
    auto image = io::loadImage(f);
    if (!image) return image.status();
    if (!images.empty() && image->bit_depth != images[0].bit_depth) {
      return badInput("image " + f + " is " + std::to_string(image->bit_depth) +
                      "-bit but the first is " + std::to_string(images[0].bit_depth) + "-bit");
    }
    images.push_back(std::move(image.value()));
  }
  const double load_ms = load_timer.elapsedMs();
  if (const auto problems = rig.checkImageSize(images[0].width, images[0].height);
      !problems.empty()) {
    return badInput(problems.back());
  }
  decode::MetricDecoder decoder;
  FRINGE_RETURN_IF_ERROR(decoder.prepare(rig, options));
  if (options.patterns.method == decode::AbsoluteMethod::kGeometric &&
      decoder.geometricMaxDepth() < options.z_max) {
    std::fprintf(stderr,
                 "fringe decode: warning: at period %g px the geometric method resolves depths "
                 "%.0f-%.0f mm only; "
                 "beyond that fringe orders repeat (use a period >= %.0f px for --z-max %.0f)\n",
                 options.patterns.period, options.z_min, decoder.geometricMaxDepth(),
                 std::ceil(decode::geometricPeriodFor(rig, options.patterns.orientation,
                                                      options.z_min, options.z_max)),
                 options.z_max);
  }
  Status status;
  if (images[0].bit_depth == 8) {
    std::vector<ImageView<const uint8_t>> views;
    for (const auto& im : images) views.push_back(im.luma8.cview());
    status = decoder.decode(views);
  } else {
    std::vector<ImageView<const uint16_t>> views;
    for (const auto& im : images) views.push_back(im.luma16.cview());
    status = decoder.decode(views, 16);
  }
  FRINGE_RETURN_IF_ERROR(status);
  const decode::MetricResult& r = decoder.result();

  FRINGE_RETURN_IF_ERROR(io::prepareOutputDirectory(output_dir));
  const std::filesystem::path dir(output_dir);
  auto path = [&](const char* name) { return (dir / name).string(); };
  nlohmann::json written = nlohmann::json::object();
  Stopwatch write_timer;
  if (outputs.ply) {
    FRINGE_RETURN_IF_ERROR(
        io::writePly(path("cloud.ply"), r.cloud_storage.data(), r.cloud_size, outputs.ascii_ply));
    written["cloud.ply"] = {
        {"points", r.cloud_size}, {"unit", "mm"}, {"frame", "camera: x right, y down, z forward"}};
  }
  if (outputs.obj) {
    const double step = outputs.mesh_max_step >= 0.0 ? outputs.mesh_max_step : 10.0;
    auto mesh = io::writeObjGridMesh(path("mesh.obj"), r.depth.cview(), r.x.cview(), r.y.cview(),
                                     float(step), outputs.png ? "texture.png" : "");
    if (!mesh) return mesh.status();
    written["mesh.obj"] = {
        {"vertices", mesh->vertices}, {"triangles", mesh->triangles}, {"max_depth_step_mm", step}};
  }
  if (outputs.exr) {
    Image<float> luminance(r.width, r.height), phase(r.width, r.height);
    const double period = options.patterns.levels().back();
    for (std::size_t i = 0; i < luminance.pixelCount(); ++i) {
      luminance.data()[i] = float(r.texture.data()[i]) / 255.0f;
      phase.data()[i] =
          float(-2.0 * 3.14159265358979323846 * double(r.coordinate.data()[i]) / period);
    }
    FRINGE_RETURN_IF_ERROR(io::writeExr(
        path("depth.exr"),
        {{"Z", r.depth.cview()}, {"confidence", r.confidence.cview()}, {"Y", luminance.cview()}}));
    FRINGE_RETURN_IF_ERROR(
        io::writeExr(path("phase.exr"),
                     {{"phase", phase.cview()}, {"projector_coordinate", r.coordinate.cview()}}));
    written["depth.exr"] = {
        {"channels", {"Z", "confidence", "Y"}}, {"unit", "mm"}, {"no_data", "NaN"}};
    written["phase.exr"] = {{"channels", {"phase", "projector_coordinate"}},
                            {"phase", "absolute, radians, -2 pi u / period"}};
  }
  if (outputs.png) {
    auto enc = io::writeDepthPng16(path("depth.png"), r.depth.cview(), "mm");
    if (!enc) return enc.status();
    written["depth.png"] = {{"offset", enc->offset},
                            {"scale", enc->scale},
                            {"unit", enc->unit},
                            {"formula", "depth = offset + (code - 1) / scale; code 0 = no data"}};
    FRINGE_RETURN_IF_ERROR(io::writePng8(path("texture.png"), r.texture.cview(), r.width, 1));
    written["texture.png"] = {{"channels", 1}};
  }
  const uint64_t total = uint64_t(r.width) * uint64_t(r.height);
  nlohmann::json report = {
      {"fringe_version", "0.1.0"},
      {"command", "decode"},
      {"calibrated", true},
      {"calibration", calib_path},
      {"inputs", files},
      {"image", {{"width", r.width}, {"height", r.height}, {"bit_depth", images[0].bit_depth}}},
      {"parameters",
       {{"method", decode::toString(options.patterns.method)},
        {"periods", options.patterns.levels()},
        {"orientation", decode::toString(options.patterns.orientation)},
        {"gray_inverse", options.patterns.gray_inverse},
        {"noise_threshold", options.noise_threshold},
        {"z_min_mm", options.z_min},
        {"z_max_mm", options.z_max},
        {"response", response},
        {"response_gamma", rig.response.gamma},
        {"response_curve_levels", rig.response.levels.size()}}},
      {"response_correction_max_rad", decoder.phaseCorrection().maxError()},
      {"response_correction", responseCorrectionReport(decoder, response)},
      {"pixels",
       {{"total", total}, {"valid", r.cloud_size}, {"rejected_outside_range", r.rejected_range}}},
      {"valid_fraction", double(r.cloud_size) / double(total)},
      {"depth_unit", "mm"},
      {"timings_ms",
       {{"load", load_ms},
        {"wrap", r.timings.wrap_ms},
        {"fringe_order", r.timings.order_ms},
        {"triangulate", r.timings.triangulate_ms},
        {"cloud", r.timings.cloud_ms},
        {"decode_total", r.timings.total_ms},
        {"write", write_timer.elapsedMs()}}},
      {"outputs", written}};
  if (options.patterns.method == decode::AbsoluteMethod::kGeometric) {
    report["geometric_max_depth_mm"] = decoder.geometricMaxDepth();
  }
  if (options.patterns.method == decode::AbsoluteMethod::kMarker) {
    report["marker"] = {{"regions", r.marker_regions},
                        {"regions_resolved", r.marker_regions_resolved},
                        {"regions_refused_depth_step", r.marker_regions_refused},
                        {"pixels_rejected_no_marker", r.rejected_no_marker},
                        {"pixels_removed_at_depth_steps", r.rejected_discontinuity}};
    if (r.rejected_no_marker > 0) {
      const int unresolved = r.marker_regions - r.marker_regions_resolved;
      std::fprintf(stderr,
                   "fringe decode: warning: %d of %d regions have no depth (%d did not show the "
                   "marker stripe, %d have a depth step running through them): %llu pixels\n",
                   unresolved, r.marker_regions, unresolved - r.marker_regions_refused,
                   r.marker_regions_refused, static_cast<unsigned long long>(r.rejected_no_marker));
    }
  }
  FRINGE_RETURN_IF_ERROR(io::writeFileAtomically(path("report.json"), report.dump(2) + "\n"));
  std::string correction;
  if (!decoder.phaseCorrection().isIdentity()) {
    char text[96];
    std::snprintf(text, sizeof(text), ", projector response corrected (up to %.3f rad, harmonic blur %.2f px)",
                  decoder.phaseCorrection().maxError(), decoder.responseBlurPx());
    correction = text;
  }
  std::printf(
      "decoded %dx%d (%s, calibrated): %zu points (%.1f%%) in %.0f-%.0f mm%s, decode %.2f ms -> "
      "%s\n",
      r.width, r.height, decode::toString(options.patterns.method), r.cloud_size,
      100.0 * double(r.cloud_size) / double(total), options.z_min, options.z_max,
      correction.c_str(), r.timings.total_ms, output_dir.c_str());
  return Status::ok();
}

}  // namespace fringe::tools
