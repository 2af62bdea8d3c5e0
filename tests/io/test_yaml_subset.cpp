// The calibration files' YAML reader (io/src/yaml_subset.h): it reads what OpenCV's
// FileStorage writes — scalars, strings, lists, matrices, nested maps, comments — and refuses
// everything else with the line, including the inputs on which OpenCV 4.6's own parser loops
// forever (found by the calibration fuzzer).
#include <gtest/gtest.h>

#include <chrono>
#include <opencv2/core.hpp>

#include "yaml_subset.h"

namespace fringe::io::yaml {
namespace {

TEST(YamlSubset, ReadsWhatOpenCvWrites) {
  cv::FileStorage fs(
      ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs.writeComment("a comment: with a colon");
  fs << "width" << 1280 << "gamma" << 2.2 << "name"
     << "a \"quoted\" name: here";
  fs << "levels" << std::vector<double>{0.0, 0.25, 1e-300, -3.5};
  cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 2, 3, 4, 5, 6.5);
  fs << "M" << m;
  fs << "nested"
     << "{"
     << "a" << 1 << "inner"
     << "{"
     << "b"
     << "x y"
     << "}"
     << "}";
  fs << "words"
     << "["
     << "one"
     << "two words"
     << "]";
  const std::string text = fs.releaseAndGetString();
  auto root = parse(text);
  ASSERT_TRUE(root.isOk()) << root.status().message() << "\n" << text;
  long width = 0;
  ASSERT_TRUE(root->get("width") && root->get("width")->integer(&width));
  EXPECT_EQ(width, 1280);
  double gamma = 0;
  ASSERT_TRUE(root->get("gamma")->number(&gamma));
  EXPECT_DOUBLE_EQ(gamma, 2.2);
  EXPECT_EQ(root->get("name")->text, "a \"quoted\" name: here");
  const Node* levels = root->get("levels");
  ASSERT_EQ(levels->items.size(), 4u);
  double v = 0;
  ASSERT_TRUE(levels->items[2].number(&v));
  EXPECT_DOUBLE_EQ(v, 1e-300);
  const Node* matrix = root->get("M");
  EXPECT_EQ(matrix->tag, "opencv-matrix");
  ASSERT_EQ(matrix->get("data")->items.size(), 6u);
  ASSERT_TRUE(matrix->get("data")->items[5].number(&v));
  EXPECT_DOUBLE_EQ(v, 6.5);
  EXPECT_EQ(root->get("nested")->get("inner")->get("b")->text, "x y");
  EXPECT_EQ(root->get("words")->items[1].text, "two words");
}

TEST(YamlSubset, ReadsBlockListsFlowMapsAndYamlSpellings) {
  auto root = parse(
      "%YAML 1.2\n---\nlist:\n- 1\n- -2.5\nflow: { a: 1, b: [ 2, 3 ] }\nn: .nan\ni: -.inf\n"
      "deep:\n  k:\n    - x\n");
  ASSERT_TRUE(root.isOk()) << root.status().message();
  EXPECT_EQ(root->get("list")->items.size(), 2u);
  EXPECT_EQ(root->get("flow")->get("b")->items[1].text, "3");
  double v = 0;
  ASSERT_TRUE(root->get("n")->number(&v));
  EXPECT_TRUE(std::isnan(v));
  ASSERT_TRUE(root->get("i")->number(&v));
  EXPECT_TRUE(std::isinf(v) && v < 0);
  EXPECT_EQ(root->get("deep")->get("k")->items[0].text, "x");
}

TEST(YamlSubset, RefusesTheRestWithTheLineAndNeverHangs) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      // The inputs OpenCV 4.6's parser loops on (minimised fuzzer findings).
      {"%YAML:1.0\n---A:1\n-#--\n#", "line 2: text after the --- marker"},
      {"%YAML:1.0\n\n   rews: 3\n  02, -1.0e-02, 0., 0., 0. ]\nprojector_width: 1280\n", "line 4"},
      {"%YAML:1.0\n---\nR: [ 1, 2,\n", "never closed"},
      {"%YAML:1.0\na: 1\na: 2\n", "appears twice"},
      {"%YAML:1.0\na: 1\n---\nb: 2\n", "only one YAML document"},
      {"%YAML:1.0\na: \"open\n", "unterminated"},
      {"%YAML:1.x\na: 1\n", "expected %YAML:1.0"},
      {"a: 1\n\tb: 2\n", "tab"},
      {"a: [ 1,, 2 ]\n", "empty item"},
      {"a: 1\n  b: 2\n", "unexpected indentation"},
      {"just text\n", "expected key: value"},
      {"a: x]\n", "bracket"},
      {"a: " + std::string(200, '[') + std::string(200, ']'), "nested too deeply"},
  };
  for (const auto& [text, message] : cases) {
    const auto start = std::chrono::steady_clock::now();
    auto root = parse(text);
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
    ASSERT_FALSE(root.isOk()) << text;
    EXPECT_NE(root.status().message().find(message), std::string::npos)
        << text << " -> " << root.status().message();
  }
}

}  // namespace
}  // namespace fringe::io::yaml
