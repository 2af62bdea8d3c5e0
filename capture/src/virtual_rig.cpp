// Virtual rig: ray casting for geometry and shadowing, then the photometric model per pattern.
#include "fringe/capture/virtual_rig.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace fringe::capture {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void gaussianBlurInPlace(ImageView<float> image, double sigma) {
  if (sigma <= 0.0) return;
  cv::Mat m(image.height(), image.width(), CV_32F, image.data(),
            std::size_t(image.stride()) * sizeof(float));
  cv::GaussianBlur(m, m, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
}

// Bilinear sample of a pattern at projector pixel coordinates (pixel centres at integers).
float samplePattern(ImageView<const float> p, float u, float v) {
  const float fu = std::floor(u), fv = std::floor(v);
  const int x0 = std::clamp(int(fu), 0, p.width() - 1), y0 = std::clamp(int(fv), 0, p.height() - 1);
  const int x1 = std::min(x0 + 1, p.width() - 1), y1 = std::min(y0 + 1, p.height() - 1);
  const float ax = std::clamp(u - fu, 0.0f, 1.0f), ay = std::clamp(v - fv, 0.0f, 1.0f);
  const float top = p.row(y0)[x0] + ax * (p.row(y0)[x1] - p.row(y0)[x0]);
  const float bottom = p.row(y1)[x0] + ax * (p.row(y1)[x1] - p.row(y1)[x0]);
  return top + ay * (bottom - top);
}

}  // namespace

std::vector<std::string> PhotometricOptions::check() const {
  std::vector<std::string> problems;
  if (!(exposure > 0.0 && exposure <= 100.0)) problems.push_back("exposure must be in (0, 100]");
  if (!(ambient >= 0.0 && ambient <= 10.0)) problems.push_back("ambient must be in [0, 10]");
  if (!(projector_black >= 0.0 && projector_black < 1.0))
    problems.push_back("projector black level must be in [0, 1)");
  if (!(read_noise >= 0.0 && read_noise <= 100.0))
    problems.push_back("read noise must be 0..100 grey levels");
  if (!(full_well_electrons >= 0.0)) problems.push_back("full-well capacity must be >= 0");
  if (!(camera_blur_pixels >= 0.0 && camera_blur_pixels <= 50.0))
    problems.push_back("camera blur must be 0..50 pixels");
  if (!(projector_blur_pixels >= 0.0 && projector_blur_pixels <= 50.0))
    problems.push_back("projector blur must be 0..50 pixels");
  if (bit_depth != 8 && bit_depth != 10 && bit_depth != 12 && bit_depth != 16)
    problems.push_back("bit depth must be 8, 10, 12 or 16");
  for (auto& p : projector_response.check()) problems.push_back(p);
  return problems;
}

Result<std::unique_ptr<VirtualRig>> VirtualRig::create(const decode::RigCalibration& calibration,
                                                       const SceneSpec& scene,
                                                       const PhotometricOptions& photometric) {
  std::vector<std::string> problems = calibration.check();
  for (auto& p : photometric.check()) problems.push_back(p);
  if (scene.objects.empty()) problems.push_back("the scene has no objects");
  if (!problems.empty()) {
    std::string all;
    for (const auto& p : problems) all += (all.empty() ? "" : "; ") + p;
    return invalidArgument("virtual rig: " + all);
  }
  std::unique_ptr<VirtualRig> rig(new VirtualRig());
  rig->calibration_ = calibration;
  rig->scene_spec_ = scene;
  auto meshes = Scene::loadMeshes(scene);
  if (!meshes.isOk()) return meshes.status();
  rig->scene_meshes_ = std::move(meshes).value();
  rig->photometric_ = photometric;
  rig->rng_.seed(photometric.seed);
  for (const auto& o : scene.objects) {
    if (o.velocity != Eigen::Vector3d::Zero() || o.spin_degrees != Eigen::Vector3d::Zero() ||
        o.sway_degrees != Eigen::Vector3d::Zero()) {
      rig->moves_ = true;
    }
  }
  // Camera rays once: undistortion is the costly part of a primary ray.
  const auto& cam = calibration.camera;
  rig->camera_rays_.reset(2 * cam.width, cam.height);
  for (int y = 0; y < cam.height; ++y) {
    float* r = rig->camera_rays_.row(y);
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector2d n = cam.pixelToNormalised({double(x), double(y)});
      r[2 * x] = float(n.x());
      r[2 * x + 1] = float(n.y());
    }
  }
  return rig;
}

Result<const GroundTruth*> VirtualRig::truth(int frame) {
  if (frame < 0) return invalidArgument("frame index must be >= 0");
  const int key = moves_ ? frame : 0;
  if (key != truth_frame_) {
    if (Status s = computeTruth(key); !s.isOk()) return s;
    truth_frame_ = key;
  }
  return &truth_;
}

// A printed texture's albedo averaged over pixel (x, y)'s footprint: a pixel integrates the
// light over its area, which is what puts a board corner at a sub-pixel position. Sub-pixel
// rays interpolate the neighbouring pixel centres' undistorted rays (the distortion is smooth
// at this scale); a pixel whose corners and centre agree is taken as uniform.
double VirtualRig::footprintAlbedo(const Scene& scene, int object, int x, int y,
                                   double centre) const {
  const int w = camera_rays_.width() / 2, h = camera_rays_.height();
  auto ray = [&](int px, int py) {
    const float* r = camera_rays_.row(std::clamp(py, 0, h - 1)) + 2 * std::clamp(px, 0, w - 1);
    return Eigen::Vector2d(r[0], r[1]);
  };
  const Eigen::Vector2d c = ray(x, y);
  const Eigen::Vector2d gx =
      0.5 * (ray(x + 1, y) - ray(x - 1, y)) * (x > 0 && x < w - 1 ? 1.0 : 2.0);
  const Eigen::Vector2d gy =
      0.5 * (ray(x, y + 1) - ray(x, y - 1)) * (y > 0 && y < h - 1 ? 1.0 : 2.0);
  auto sample = [&](double sx, double sy) {
    const Eigen::Vector2d n = c + sx * gx + sy * gy;
    return scene.albedoAlong(
        object, {Eigen::Vector3d::Zero(), Eigen::Vector3d(n.x(), n.y(), 1.0).normalized()});
  };
  bool uniform = true;
  for (const auto& [sx, sy] : {std::pair{-0.5, -0.5}, {0.5, -0.5}, {-0.5, 0.5}, {0.5, 0.5}}) {
    if (sample(sx, sy) != centre) uniform = false;
  }
  if (uniform) return centre;
  constexpr int kSide = 8;
  double sum = 0.0;
  int count = 0;
  for (int j = 0; j < kSide; ++j) {
    for (int i = 0; i < kSide; ++i) {
      const double a = sample((i + 0.5) / kSide - 0.5, (j + 0.5) / kSide - 0.5);
      if (std::isfinite(a)) {
        sum += a;
        ++count;
      }
    }
  }
  return count > 0 ? sum / count : centre;
}

Status VirtualRig::computeTruth(int frame) {
  const std::unique_ptr<Scene> posed = Scene::pose(scene_spec_, *scene_meshes_, frame);
  const Scene& scene = *posed;
  const auto& cam = calibration_.camera;
  const auto& proj = calibration_.projector;
  const int w = cam.width, h = cam.height;
  GroundTruth& t = truth_;
  for (Image<float>* img :
       {&t.depth, &t.x, &t.y, &t.projector_u, &t.projector_v, &t.irradiance, &t.albedo})
    img->reset(w, h);
  t.visibility.reset(w, h);
  t.lit_pixels = 0;
  const Eigen::Vector3d projector_centre = calibration_.projectorCentre();
  const Eigen::Matrix3d& R = calibration_.R;
  const Eigen::Vector3d& T = calibration_.T;
  for (int y = 0; y < h; ++y) {
    const float* rays = camera_rays_.row(y);
    for (int x = 0; x < w; ++x) {
      t.depth.at(x, y) = t.x.at(x, y) = t.y.at(x, y) = kNaN;
      t.projector_u.at(x, y) = t.projector_v.at(x, y) = kNaN;
      t.irradiance.at(x, y) = 0.0f;
      t.albedo.at(x, y) = 0.0f;
      t.visibility.at(x, y) = GroundTruth::kNothing;
      const Eigen::Vector3d dir = Eigen::Vector3d(rays[2 * x], rays[2 * x + 1], 1.0).normalized();
      Hit hit;
      if (!scene.intersect({Eigen::Vector3d::Zero(), dir}, 1e-6, 1e9, &hit)) continue;
      const Eigen::Vector3d p = hit.t * dir;
      t.depth.at(x, y) = float(p.z());
      t.x.at(x, y) = float(p.x());
      t.y.at(x, y) = float(p.y());
      if (scene.textured(hit.object))
        hit.albedo = footprintAlbedo(scene, hit.object, x, y, hit.albedo);
      t.albedo.at(x, y) = float(hit.albedo);
      t.visibility.at(x, y) = GroundTruth::kUnlit;
      // Lit: faces the projector, nothing in between, and inside the pattern.
      const Eigen::Vector3d to_projector = projector_centre - p;
      const double distance = to_projector.norm();
      const Eigen::Vector3d l = to_projector / distance;
      const double cos_incidence = hit.normal.dot(l);
      if (cos_incidence <= 0.0) continue;
      const Eigen::Vector3d pp = R * p + T;
      if (pp.z() <= 0.0) continue;
      const Eigen::Vector2d uv = proj.project(pp);
      if (!(uv.x() >= -0.5 && uv.x() <= proj.width - 0.5 && uv.y() >= -0.5 &&
            uv.y() <= proj.height - 0.5))
        continue;
      if (scene.occluded({projector_centre, -l}, 1e-6, distance - 0.05)) continue;
      t.projector_u.at(x, y) = float(uv.x());
      t.projector_v.at(x, y) = float(uv.y());
      t.irradiance.at(x, y) =
          float(hit.albedo * cos_incidence * (1000.0 / distance) * (1000.0 / distance));
      t.visibility.at(x, y) = GroundTruth::kLit;
      ++t.lit_pixels;
    }
  }
  return Status::ok();
}

Status VirtualRig::renderSignal(int frame, ImageView<const float> pattern, ImageView<float> out) {
  const auto& cam = calibration_.camera;
  const auto& proj = calibration_.projector;
  if (pattern.width() != proj.width || pattern.height() != proj.height) {
    return invalidArgument("pattern is " + std::to_string(pattern.width()) + "x" +
                           std::to_string(pattern.height()) + " but the projector is " +
                           std::to_string(proj.width) + "x" + std::to_string(proj.height));
  }
  if (out.width() != cam.width || out.height() != cam.height)
    return invalidArgument("output must be camera-sized");
  auto truth_or = truth(frame);
  if (!truth_or.isOk()) return truth_or.status();
  const GroundTruth& t = *truth_or.value();
  const PhotometricOptions& ph = photometric_;

  // The projector's emitted light per pattern pixel, defocused.
  blurred_pattern_.reset(proj.width, proj.height);
  const bool linear = ph.projector_response.isLinear();
  for (int y = 0; y < proj.height; ++y) {
    const float* src = pattern.row(y);
    float* dst = blurred_pattern_.row(y);
    for (int x = 0; x < proj.width; ++x) {
      const double r =
          linear ? double(std::clamp(src[x], 0.0f, 1.0f)) : ph.projector_response.evaluate(src[x]);
      dst[x] = float(ph.projector_black + (1.0 - ph.projector_black) * r);
    }
  }
  gaussianBlurInPlace(blurred_pattern_.view(), ph.projector_blur_pixels);
  const ImageView<const float> emitted = blurred_pattern_.view();
  for (int y = 0; y < cam.height; ++y) {
    float* o = out.row(y);
    for (int x = 0; x < cam.width; ++x) {
      double s = ph.ambient * t.albedo.at(x, y);
      if (t.visibility.at(x, y) == GroundTruth::kLit) {
        s += t.irradiance.at(x, y) *
             samplePattern(emitted, t.projector_u.at(x, y), t.projector_v.at(x, y));
      }
      o[x] = float(ph.exposure * s);
    }
  }
  gaussianBlurInPlace(out, ph.camera_blur_pixels);
  return Status::ok();
}

namespace {

template <typename T>
void quantise(ImageView<const float> signal, const PhotometricOptions& ph, std::mt19937_64& rng,
              ImageView<T> out) {
  const double levels = double((1u << ph.bit_depth) - 1);
  const double read_sigma = ph.read_noise / 255.0;  // in units of full scale
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double align = sizeof(T) == 2 ? double(1u << (16 - ph.bit_depth)) : 1.0;
  for (int y = 0; y < signal.height(); ++y) {
    const float* s = signal.row(y);
    T* o = out.row(y);
    for (int x = 0; x < signal.width(); ++x) {
      double v = s[x];
      double variance = read_sigma * read_sigma;
      if (ph.full_well_electrons > 0.0) variance += std::max(v, 0.0) / ph.full_well_electrons;
      if (variance > 0.0) v += std::sqrt(variance) * gauss(rng);
      const double q = std::clamp(std::nearbyint(v * levels), 0.0, levels);
      o[x] = T(q * align);
    }
  }
}

}  // namespace

Status VirtualRig::render(int frame, ImageView<const float> pattern, ImageView<uint8_t> out) {
  if (photometric_.bit_depth != 8)
    return invalidArgument("this rig is " + std::to_string(photometric_.bit_depth) +
                           "-bit: render into a 16-bit image");
  signal_.reset(calibration_.camera.width, calibration_.camera.height);
  if (Status s = renderSignal(frame, pattern, signal_.view()); !s.isOk()) return s;
  quantise<uint8_t>(signal_.cview(), photometric_, rng_, out);
  return Status::ok();
}

Status VirtualRig::render(int frame, ImageView<const float> pattern, ImageView<uint16_t> out) {
  if (photometric_.bit_depth == 8)
    return invalidArgument("this rig is 8-bit: render into an 8-bit image");
  signal_.reset(calibration_.camera.width, calibration_.camera.height);
  if (Status s = renderSignal(frame, pattern, signal_.view()); !s.isOk()) return s;
  quantise<uint16_t>(signal_.cview(), photometric_, rng_, out);
  return Status::ok();
}

void patternToUnit(ImageView<const uint8_t> pattern, ImageView<float> out) {
  for (int y = 0; y < pattern.height(); ++y) {
    for (int x = 0; x < pattern.width(); ++x) out.row(y)[x] = float(pattern.row(y)[x]) / 255.0f;
  }
}

void patternToUnit(ImageView<const uint16_t> pattern, ImageView<float> out) {
  for (int y = 0; y < pattern.height(); ++y) {
    for (int x = 0; x < pattern.width(); ++x) out.row(y)[x] = float(pattern.row(y)[x]) / 65535.0f;
  }
}

}  // namespace fringe::capture
