// Calibration files: written with cv::FileStorage (YAML), read with Fringe's own strict reader
// of that YAML (yaml_subset.h), validated on the way in.
#include "fringe/io/calibration_file.h"

#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/core/persistence.hpp>
#include <sstream>

#include "fringe/io/atomic_file.h"
#include "yaml_subset.h"

namespace fringe::io {
namespace {

using decode::LensModel;
using decode::RigCalibration;

// Collects every problem in the file so the user fixes them all at once.
class Reader {
 public:
  explicit Reader(const yaml::Node& root) : root_(root) {}
  std::vector<std::string> problems;

  // A rows x cols matrix, row-major: an !!opencv-matrix (rows, cols, dt, data) or a plain
  // list of rows*cols numbers. Empty when missing or malformed (the problem is noted).
  std::vector<double> matrix(const char* key, int rows, int cols, bool required = true) {
    const yaml::Node* node = root_.get(key);
    if (!node || node->kind == yaml::Node::Kind::kNull) {
      if (required) problems.push_back(std::string("missing key ") + key);
      return {};
    }
    const yaml::Node* data = node;
    if (node->kind == yaml::Node::Kind::kMap) {
      const yaml::Node* r = node->get("rows");
      const yaml::Node* c = node->get("cols");
      long nr = 0, nc = 0;
      if (!r || !c || !r->integer(&nr) || !c->integer(&nc)) {
        problems.push_back(std::string(key) + " is not a matrix (rows and cols are missing)");
        return {};
      }
      const bool transposed_vector = (rows == 1 || cols == 1) && nr == cols && nc == rows;
      if (!(nr == rows && nc == cols) && !transposed_vector) {
        problems.push_back(std::string(key) + " is " + std::to_string(nr) + "x" +
                           std::to_string(nc) + ", expected " + std::to_string(rows) + "x" +
                           std::to_string(cols));
        return {};
      }
      data = node->get("data");
      if (!data) {
        problems.push_back(std::string(key) + " is not a matrix (no data)");
        return {};
      }
    }
    if (data->kind != yaml::Node::Kind::kSequence ||
        data->items.size() != std::size_t(rows) * std::size_t(cols)) {
      problems.push_back(std::string(key) + " is not a matrix of " + std::to_string(rows * cols) +
                         " numbers");
      return {};
    }
    std::vector<double> values(data->items.size());
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (!data->items[i].number(&values[i])) {
        problems.push_back(std::string(key) + " holds something that is not a number");
        return {};
      }
    }
    return values;
  }

  int integer(const char* key) {
    const yaml::Node* node = root_.get(key);
    if (!node || node->kind == yaml::Node::Kind::kNull) {
      problems.push_back(std::string("missing key ") + key);
      return 0;
    }
    long v = 0;
    if (!node->integer(&v) || v < INT32_MIN || v > INT32_MAX) {
      problems.push_back(std::string(key) + " must be a whole number");
      return 0;
    }
    return int(v);
  }

  // A list of numbers (response levels and values).
  bool numbers(const yaml::Node& node, std::vector<double>& out) {
    if (node.kind != yaml::Node::Kind::kSequence) return false;
    out.resize(node.items.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (!node.items[i].number(&out[i])) return false;
    }
    return true;
  }

  void lens(const std::string& name, LensModel& lens) {
    const std::vector<double> k = matrix((name + "_matrix").c_str(), 3, 3);
    const std::vector<double> d = matrix((name + "_distortion").c_str(), 1, 5);
    lens.width = integer((name + "_width").c_str());
    lens.height = integer((name + "_height").c_str());
    if (!k.empty()) {
      lens.fx = k[0];
      lens.skew = k[1];
      lens.cx = k[2];
      lens.fy = k[4];
      lens.cy = k[5];
      if (k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0) {
        problems.push_back(name + "_matrix must have the form [fx s cx; 0 fy cy; 0 0 1]");
      }
    }
    if (!d.empty()) {
      for (int i = 0; i < 5; ++i) lens.distortion[std::size_t(i)] = d[std::size_t(i)];
    }
  }

 private:
  const yaml::Node& root_;
};

std::string joined(const std::vector<std::string>& problems) {
  std::string out;
  for (const auto& p : problems) out += (out.empty() ? "" : "; ") + p;
  return out;
}

}  // namespace

Result<RigCalibration> readCalibration(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return notFound("cannot open calibration file " + path.string() + ": " + std::strerror(errno));
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return parseCalibration(bytes.str(), path.string());
}

namespace {
Result<RigCalibration> parseCalibrationOrThrow(const std::string& text, const std::string& name);
}  // namespace

// Nothing below should throw (the YAML reader is Fringe's own, see yaml_subset.h); a
// std::exception that still escapes (memory) becomes a clear error, never a crash.
Result<RigCalibration> parseCalibration(const std::string& text, const std::string& name) {
  try {
    return parseCalibrationOrThrow(text, name);
  } catch (const std::exception& e) {
    return badInput("calibration file " + name + " is not a valid calibration (" + e.what() + ")");
  }
}

namespace {
Result<RigCalibration> parseCalibrationOrThrow(const std::string& text, const std::string& name) {
  const std::filesystem::path path(name);
  if (text.empty()) return badInput("calibration file " + path.string() + " is empty");
  auto root = yaml::parse(text);
  if (!root) {
    return badInput("calibration file " + path.string() +
                    " is not valid YAML (truncated?): " + root.status().message());
  }
  if (root->kind != yaml::Node::Kind::kMap)
    return badInput("calibration file " + path.string() + " is not a YAML map of keys");

  RigCalibration rig;
  Reader reader(*root);
  reader.lens("camera", rig.camera);
  reader.lens("projector", rig.projector);
  const std::vector<double> r = reader.matrix("R", 3, 3);
  const std::vector<double> t = reader.matrix("T", 3, 1);
  if (!r.empty()) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) rig.R(i, j) = r[std::size_t(3 * i + j)];
  }
  if (!t.empty()) {
    for (int i = 0; i < 3; ++i) rig.T(i) = t[std::size_t(i)];
  }
  if (const yaml::Node* gamma = root->get("response_gamma");
      gamma && gamma->kind != yaml::Node::Kind::kNull) {
    if (!gamma->number(&rig.response.gamma))
      reader.problems.push_back("response_gamma must be a number");
  }
  const yaml::Node* levels = root->get("response_levels");
  const yaml::Node* values = root->get("response_values");
  if (bool(levels) != bool(values)) {
    reader.problems.push_back("response_levels and response_values must be given together");
  } else if (levels) {
    if (!reader.numbers(*levels, rig.response.levels) ||
        !reader.numbers(*values, rig.response.response)) {
      reader.problems.push_back("response_levels and response_values must be lists of numbers");
    }
  }
  if (reader.problems.empty()) reader.problems = rig.check();
  if (!reader.problems.empty()) {
    return badInput("calibration file " + path.string() + ": " + joined(reader.problems));
  }
  return rig;
}
}  // namespace

Status writeCalibration(const std::filesystem::path& path, const RigCalibration& rig) {
  if (const auto problems = rig.check(); !problems.empty()) {
    return invalidArgument("refusing to write an invalid calibration: " + joined(problems));
  }
  cv::FileStorage fs(
      ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  auto lens = [&](const std::string& name, const LensModel& l) {
    const cv::Matx33d k(l.fx, l.skew, l.cx, 0.0, l.fy, l.cy, 0.0, 0.0, 1.0);
    fs << name + "_matrix" << cv::Mat(k);
    cv::Mat d(1, 5, CV_64F);
    for (int i = 0; i < 5; ++i) d.at<double>(0, i) = l.distortion[std::size_t(i)];
    fs << name + "_distortion" << d;
    fs << name + "_width" << l.width;
    fs << name + "_height" << l.height;
  };
  fs.writeComment(
      "Fringe rig calibration: X_proj = R * X_cam + T, millimetres; distortion k1 k2 p1 p2 k3");
  lens("camera", rig.camera);
  lens("projector", rig.projector);
  cv::Mat r(3, 3, CV_64F), t(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r.at<double>(i, j) = rig.R(i, j);
    t.at<double>(i, 0) = rig.T(i);
  }
  fs << "R" << r << "T" << t;
  fs << "response_gamma" << rig.response.gamma;
  if (!rig.response.levels.empty()) {
    fs << "response_levels" << rig.response.levels;
    fs << "response_values" << rig.response.response;
  }
  const std::string text = fs.releaseAndGetString();
  return writeFileAtomically(path.string(), text);
}

}  // namespace fringe::io
