// The command-line parser: strict numbers, ranges, unknown options, aliases, help.
#include <gtest/gtest.h>

#include "args.h"

namespace fringe::tools {
namespace {

Status parse(ArgParser& p, std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return p.parse(int(argv.size()), argv.data());
}

ArgParser makeParser() {
  ArgParser p("test", "[options]", "A parser for tests.");
  p.option("zscale", "S", "depth scale", "130");
  p.option("output", "DIR", "output");
  p.alias('o', "output");
  p.flag("ascii", "ascii output");
  return p;
}

TEST(Args, ParsesOptionsAliasesAndPositionals) {
  ArgParser p = makeParser();
  ASSERT_TRUE(parse(p, {"a.png", "--zscale", "-12.5", "-o", "out", "--ascii", "b.png"}).isOk());
  EXPECT_EQ(p.positionals(), (std::vector<std::string>{"a.png", "b.png"}));
  EXPECT_EQ(*p.get("output"), "out");
  EXPECT_TRUE(p.has("ascii"));
  EXPECT_DOUBLE_EQ(*p.getDouble("zscale", 0, -1e9, 1e9), -12.5);
}

TEST(Args, RejectsMalformedNumbersAndRanges) {
  ArgParser p = makeParser();
  ASSERT_TRUE(parse(p, {"--zscale=12abc"}).isOk());
  auto v = p.getDouble("zscale", 0, -1e9, 1e9);
  ASSERT_FALSE(v);
  EXPECT_NE(v.status().message().find("must be a number"), std::string::npos);
  ArgParser q = makeParser();
  ASSERT_TRUE(parse(q, {"--zscale", "nan"}).isOk());
  EXPECT_FALSE(q.getDouble("zscale", 0, -1e9, 1e9));
  ArgParser r = makeParser();
  ASSERT_TRUE(parse(r, {"--zscale", "5"}).isOk());
  auto out_of_range = r.getInt("zscale", 0, 10, 20);
  ASSERT_FALSE(out_of_range);
  EXPECT_NE(out_of_range.status().message().find("between 10 and 20"), std::string::npos);
}

TEST(Args, RejectsUnknownOptionsAndMissingValues) {
  ArgParser p = makeParser();
  EXPECT_FALSE(parse(p, {"--zsclae", "3"}).isOk());
  ArgParser q = makeParser();
  EXPECT_FALSE(parse(q, {"--zscale"}).isOk());
  ArgParser r = makeParser();
  EXPECT_FALSE(parse(r, {"--ascii=1"}).isOk());
}

TEST(Args, HelpListsEveryOptionWithDefaults) {
  ArgParser p = makeParser();
  const std::string help = p.help();
  EXPECT_NE(help.find("--zscale S"), std::string::npos);
  EXPECT_NE(help.find("[default: 130]"), std::string::npos);
  EXPECT_NE(help.find("-o, --output DIR"), std::string::npos);
}

TEST(Args, HelpContinuationLinesAreIndentedUnderTheirOption) {
  ArgParser p("x", "", "");
  p.option("sync", "MODE", "locked: paced by the vsync;\nsoftware: matched by timestamps", "locked");
  const std::string help = p.help();
  EXPECT_NE(help.find("locked: paced by the vsync;\n" + std::string(30, ' ') +
                      "software: matched by timestamps [default: locked]"),
            std::string::npos)
      << help;
}

TEST(Args, ParsesSizes) {
  EXPECT_EQ(*parseSize("1920x1080"), std::make_pair(1920, 1080));
  EXPECT_FALSE(parseSize("1920"));
  EXPECT_FALSE(parseSize("0x10"));
  EXPECT_FALSE(parseSize("10x10x"));
}

}  // namespace
}  // namespace fringe::tools
