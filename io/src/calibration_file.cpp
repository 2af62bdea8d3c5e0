// Calibration file I/O through cv::FileStorage (YAML), validated on the way in.
#include "fringe/io/calibration_file.h"

#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/core/persistence.hpp>
#include <sstream>

#include "fringe/io/atomic_file.h"

namespace fringe::io {
namespace {

using decode::LensModel;
using decode::RigCalibration;

// Collects every problem in the file so the user fixes them all at once.
class Reader {
 public:
  explicit Reader(const cv::FileStorage& fs) : fs_(fs) {}
  std::vector<std::string> problems;

  cv::Mat matrix(const char* key, int rows, int cols, bool required = true) {
    const cv::FileNode node = fs_[key];
    if (node.empty() || node.isNone()) {
      if (required) problems.push_back(std::string("missing key ") + key);
      return {};
    }
    // The stated size is checked before OpenCV allocates it (a damaged file can claim
    // billions of rows; found by the fuzzer).
    if (node.isMap()) {
      const cv::FileNode r = node["rows"], c = node["cols"];
      if (!r.isInt() || !c.isInt() || int(r) != rows || int(c) != cols) {
        problems.push_back(std::string(key) + " must be a " + std::to_string(rows) + "x" +
                           std::to_string(cols) + " matrix");
        return {};
      }
    }
    cv::Mat m;
    try {
      node >> m;
    } catch (const cv::Exception&) {
      m.release();
    }
    if (m.empty()) {
      problems.push_back(std::string(key) + " is not a matrix");
      return {};
    }
    m.convertTo(m, CV_64F);
    if (!(m.rows == rows && m.cols == cols) &&
        !(m.rows == cols && m.cols == rows && (rows == 1 || cols == 1))) {
      problems.push_back(std::string(key) + " is " + std::to_string(m.rows) + "x" +
                         std::to_string(m.cols) + ", expected " + std::to_string(rows) + "x" +
                         std::to_string(cols));
      return {};
    }
    return m.reshape(1, rows);
  }

  int integer(const char* key) {
    const cv::FileNode node = fs_[key];
    if (node.empty() || node.isNone()) {
      problems.push_back(std::string("missing key ") + key);
      return 0;
    }
    if (!node.isInt()) {
      problems.push_back(std::string(key) + " must be a whole number");
      return 0;
    }
    return int(node);
  }

  void lens(const std::string& name, LensModel& lens) {
    const cv::Mat k = matrix((name + "_matrix").c_str(), 3, 3);
    const cv::Mat d = matrix((name + "_distortion").c_str(), 1, 5);
    lens.width = integer((name + "_width").c_str());
    lens.height = integer((name + "_height").c_str());
    if (!k.empty()) {
      lens.fx = k.at<double>(0, 0);
      lens.skew = k.at<double>(0, 1);
      lens.cx = k.at<double>(0, 2);
      lens.fy = k.at<double>(1, 1);
      lens.cy = k.at<double>(1, 2);
      const double rest[4] = {k.at<double>(1, 0), k.at<double>(2, 0), k.at<double>(2, 1),
                              k.at<double>(2, 2)};
      if (rest[0] != 0.0 || rest[1] != 0.0 || rest[2] != 0.0 || rest[3] != 1.0) {
        problems.push_back(name + "_matrix must have the form [fx s cx; 0 fy cy; 0 0 1]");
      }
    }
    if (!d.empty()) {
      for (int i = 0; i < 5; ++i) lens.distortion[std::size_t(i)] = d.at<double>(0, i);
    }
  }

 private:
  const cv::FileStorage& fs_;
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

// OpenCV's YAML layer throws on some malformed input (a document that is not a map, sizes
// beyond reason) wherever it is touched, not only in open(); found by the calibration fuzzer.
Result<RigCalibration> parseCalibration(const std::string& text, const std::string& name) {
  try {
    return parseCalibrationOrThrow(text, name);
  } catch (const cv::Exception& e) {
    return badInput("calibration file " + name + " is not a valid calibration: " +
                    (e.err.empty() ? std::string("unreadable") : e.err));
  } catch (const std::exception& e) {
    return badInput("calibration file " + name + " is not a valid calibration (" + e.what() + ")");
  }
}

namespace {
// The line of the first bracket that closes nothing or is never closed; 0 when they balance.
// OpenCV 4.6's YAML parser can loop forever on a stray "]" (found by the calibration fuzzer),
// so such a file is refused before it reaches the parser.
int unbalancedBracketLine(const std::string& text) {
  int line = 1, open_line = 0, depth = 0;
  char quote = 0;
  bool comment = false;
  for (char ch : text) {
    if (ch == '\n') {
      ++line;
      comment = false;
      continue;
    }
    if (comment) continue;
    if (quote) {
      if (ch == quote) quote = 0;
      continue;
    }
    if (ch == '"' || ch == '\'')
      quote = ch;
    else if (ch == '#')
      comment = true;
    else if (ch == '[' || ch == '{') {
      if (depth++ == 0) open_line = line;
    } else if (ch == ']' || ch == '}') {
      if (--depth < 0) return line;
    }
  }
  return depth != 0 ? open_line : 0;
}

Result<RigCalibration> parseCalibrationOrThrow(const std::string& text, const std::string& name) {
  const std::filesystem::path path(name);
  if (text.empty()) return badInput("calibration file " + path.string() + " is empty");
  if (const int line = unbalancedBracketLine(text)) {
    return badInput("calibration file " + path.string() +
                    " is not valid YAML: unbalanced [ ] or { } at line " + std::to_string(line));
  }
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    // OpenCV's message carries the parser's reason after the function name.
    std::string reason = e.err.empty() ? "unreadable" : e.err;
    return badInput("calibration file " + path.string() +
                    " is not valid YAML (truncated?): " + reason);
  }
  if (!fs.isOpened()) return badInput("calibration file " + path.string() + " is not valid YAML");

  RigCalibration rig;
  Reader reader(fs);
  reader.lens("camera", rig.camera);
  reader.lens("projector", rig.projector);
  const cv::Mat r = reader.matrix("R", 3, 3);
  const cv::Mat t = reader.matrix("T", 3, 1);
  if (!r.empty()) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) rig.R(i, j) = r.at<double>(i, j);
  }
  if (!t.empty()) {
    for (int i = 0; i < 3; ++i) rig.T(i) = t.at<double>(i, 0);
  }
  const cv::FileNode gamma = fs["response_gamma"];
  if (!gamma.empty() && !gamma.isNone()) {
    if (!gamma.isReal() && !gamma.isInt()) {
      reader.problems.push_back("response_gamma must be a number");
    } else {
      rig.response.gamma = double(gamma);
    }
  }
  const cv::FileNode levels = fs["response_levels"];
  const cv::FileNode values = fs["response_values"];
  if (levels.empty() != values.empty()) {
    reader.problems.push_back("response_levels and response_values must be given together");
  } else if (!levels.empty()) {
    try {
      levels >> rig.response.levels;
      values >> rig.response.response;
    } catch (const cv::Exception&) {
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
