// The virtual projector-camera rig: what the calibrated camera sees when the calibrated
// projector shows a pattern on a ray-cast scene, with the ground truth of every pixel.
//
// Geometry: each camera pixel's ray (through the camera's distortion) meets the nearest
// surface at X. X is lit when it faces the projector, no surface lies between X and the
// projector centre (shadowing), and X projects (through the projector's distortion) inside the
// pattern image; the pattern is sampled bilinearly there, which is the projector's pixel box
// seen through a one-projector-pixel camera footprint.
//
// Photometry, in units of the camera's full scale:
//   signal = exposure * albedo * (ambient + cos(incidence) * (1000 mm / distance)^2 *
//            (black + (1 - black) * response(pattern)))
// then optional camera blur (Gaussian), shot noise (from the full-well capacity) and read
// noise, quantisation to bit_depth and clipping at full scale (saturation). 8-bit frames are
// uint8; 10/12/16-bit frames are uint16 with the value in the top bits (MSB-aligned, as a
// 16-bit PNG holds it). Scene motion: the scene is posed per frame index (scene.h).
//
// Ownership: the rig owns its scenes and ground truth; truth() returns a reference valid until
// the next call with another frame index. Not thread-safe: one rig per thread.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "fringe/capture/scene.h"
#include "fringe/core/image.h"
#include "fringe/core/result.h"
#include "fringe/decode/calibration.h"

namespace fringe::capture {

struct PhotometricOptions {
  double exposure = 0.85;         // signal for albedo 1, projector white, 1 m, normal incidence
  double ambient = 0.05;          // ambient light relative to that projector white
  double projector_black = 0.01;  // projector's black level, fraction of its white
  decode::ResponseModel projector_response;  // shape of the projector's output (gamma)
  double read_noise = 1.0;                   // Gaussian read noise, grey levels on the 8-bit scale
  double full_well_electrons = 0;    // shot noise from this capacity at full scale; 0 = none
  double camera_blur_pixels = 0;     // Gaussian defocus sigma on the camera image
  double projector_blur_pixels = 0;  // Gaussian defocus sigma on the pattern, projector pixels
  int bit_depth = 8;                 // 8, 10, 12 or 16
  uint32_t seed = 1;                 // noise seed: the same calls in the same order repeat
  std::vector<std::string> check() const;
};

// Per-pixel truth for one frame time, camera-sized.
struct GroundTruth {
  enum Visibility : uint8_t { kNothing = 0, kUnlit = 1, kLit = 2 };
  Image<float> depth;        // Z in the camera frame, mm; NaN where the ray hits nothing
  Image<float> x, y;         // X and Y in the camera frame, mm; NaN where nothing
  Image<float> projector_u;  // projector column and row that light the point; NaN unless lit
  Image<float> projector_v;
  Image<uint8_t> visibility;
  Image<float> irradiance;  // cos(incidence) * (1000/d)^2 * albedo where lit (internal use)
  Image<float> albedo;      // albedo where something is hit, else 0
  uint64_t lit_pixels = 0;
};

class VirtualRig {
 public:
  static Result<std::unique_ptr<VirtualRig>> create(const decode::RigCalibration& calibration,
                                                    const SceneSpec& scene,
                                                    const PhotometricOptions& photometric);

  const decode::RigCalibration& calibration() const { return calibration_; }
  const PhotometricOptions& photometric() const { return photometric_; }
  bool sceneMoves() const { return moves_; }

  // Truth at frame index `frame` (computed on first use, reused while the frame stays).
  Result<const GroundTruth*> truth(int frame);

  // Renders frame `frame` with `pattern` (projector-sized, values 0..1) on the projector.
  // `out` must be camera-sized; the 8-bit overload needs bit_depth 8, the 16-bit one more.
  Status render(int frame, ImageView<const float> pattern, ImageView<uint8_t> out);
  Status render(int frame, ImageView<const float> pattern, ImageView<uint16_t> out);

  // Noise-free signal in units of full scale, before quantisation (for tests and tools).
  Status renderSignal(int frame, ImageView<const float> pattern, ImageView<float> out);

 private:
  VirtualRig() = default;
  Status computeTruth(int frame);
  double footprintAlbedo(const Scene& scene, int object, int x, int y, double centre) const;

  decode::RigCalibration calibration_;
  SceneSpec scene_spec_;
  std::shared_ptr<const SceneMeshes> scene_meshes_;  // loaded once: only the poses move
  PhotometricOptions photometric_;
  bool moves_ = false;
  int truth_frame_ = -1;
  GroundTruth truth_;
  Image<float> camera_rays_;  // undistorted normalised ray (x, y) per pixel, interleaved
  Image<float> signal_;       // scratch, camera-sized
  Image<float> blurred_pattern_;
  std::mt19937_64 rng_;
};

// Converts an 8- or 16-bit pattern image to values 0..1 for the rig.
void patternToUnit(ImageView<const uint8_t> pattern, ImageView<float> out);
void patternToUnit(ImageView<const uint16_t> pattern, ImageView<float> out);

}  // namespace fringe::capture
