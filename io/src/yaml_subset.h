// A strict reader for the YAML that OpenCV's FileStorage writes (block mappings, "- " items,
// flow [ ] and { }, quoted and plain scalars, !!tags such as !!opencv-matrix, # comments, one
// document with an optional %YAML directive). Calibration files are read with it rather than
// with cv::FileStorage, whose 4.6 parser throws from unexpected places and loops forever on
// some malformed input (found by the calibration fuzzer). Everything else is an error naming
// the line. Private to fringe::io.
#pragma once

#include <string>
#include <vector>

#include "fringe/core/result.h"

namespace fringe::io::yaml {

struct Node {
  enum class Kind { kNull, kScalar, kSequence, kMap };
  Kind kind = Kind::kNull;
  std::string text;  // a scalar's value (quotes and escapes resolved)
  bool quoted = false;
  std::string tag;  // without the "!!", e.g. "opencv-matrix"
  std::vector<Node> items;
  struct Entry;
  std::vector<Entry> entries;  // a map's, in file order

  const Node* get(const std::string& key) const;  // a map's value; null when absent
  // A plain scalar as a number (".nan", ".inf", "-.inf" as OpenCV writes them); false when it
  // is not one.
  bool number(double* out) const;
  bool integer(long* out) const;
};

struct Node::Entry {
  std::string key;
  Node value;
};

// The document's root node, or an error "line N: what is wrong".
Result<Node> parse(const std::string& text);

}  // namespace fringe::io::yaml
