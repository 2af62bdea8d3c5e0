// Reading 3D models: PLY (ascii, binary little- and big-endian) and Wavefront OBJ, as point
// clouds or triangle meshes, with their colours. Used by `fringe view` and, for its scene
// meshes, by the virtual rig.
//
// What is read: PLY vertex x y z (any numeric type), red green blue (or r g b; uchar, or float
// in [0, 1]), face vertex_indices (or vertex_index) lists, polygons fanned into triangles;
// every other element and property is skipped. OBJ: v x y z [r g b] (colours in [0, 1]), vt,
// f with v, v/vt, v//vn or v/vt/vn references (1-based or negative), polygons fanned; vertex
// colours from a texture when the file names one (mtllib + map_Kd, or Fringe's own
// "# texture: NAME" comment) and the faces give texture coordinates.
//
// Every count and index is checked against what the input holds: a malformed file is one
// error naming the file and the element or line, never a crash or an allocation the input
// does not pay for.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <istream>
#include <string>
#include <vector>

#include "fringe/core/result.h"

namespace fringe::io {

struct Model {
  std::vector<Eigen::Vector3f> positions;
  std::vector<std::array<uint8_t, 3>> colours;  // one per position, or empty: no colour
  std::vector<Eigen::Vector3i> triangles;       // empty: a point cloud
  std::string note;  // something the reader could not use (e.g. a missing texture), or empty
};

// Chooses PLY or OBJ by content ("ply" on the first line), loading textures relative to the
// file's folder. Errors: kNotFound (no file), kBadInput (malformed; no vertices).
Result<Model> readModel(const std::string& path);
// The same from a stream; `name` is what errors call it; textures are looked up in
// `texture_dir` (empty: none are loaded).
Result<Model> parseModel(std::istream& in, const std::string& name,
                         const std::string& texture_dir = "");

}  // namespace fringe::io
