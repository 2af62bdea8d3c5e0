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

struct TestOptions {
  double zscale = 130;
  int count = 0;
};

ArgParser makeParser(TestOptions& o) {
  ArgParser p("test", "[options]", "A parser for tests.");
  p.bind("zscale", o.zscale, "S", "depth scale");
  p.bind("count", o.count, "N", "a whole number");
  p.option("output", "DIR", "output");
  p.alias('o', "output");
  p.flag("ascii", "ascii output");
  return p;
}

TEST(Args, ParsesOptionsAliasesAndPositionals) {
  TestOptions o;
  ArgParser p = makeParser(o);
  ASSERT_TRUE(parse(p, {"a.png", "--zscale", "-12.5", "-o", "out", "--ascii", "b.png"}).isOk());
  EXPECT_EQ(p.positionals(), (std::vector<std::string>{"a.png", "b.png"}));
  EXPECT_EQ(*p.get("output"), "out");
  EXPECT_TRUE(p.has("ascii"));
  EXPECT_DOUBLE_EQ(o.zscale, -12.5);
}

TEST(Args, RejectsMalformedNumbersNamingTheOption) {
  TestOptions o;
  ArgParser p = makeParser(o);
  const Status bad = parse(p, {"--zscale=12abc"});
  ASSERT_FALSE(bad.isOk());
  EXPECT_NE(bad.message().find("--zscale must be a number"), std::string::npos) << bad.message();
  EXPECT_DOUBLE_EQ(o.zscale, 130);  // untouched
  TestOptions o2;
  ArgParser q = makeParser(o2);
  EXPECT_FALSE(parse(q, {"--zscale", "nan"}).isOk());
  TestOptions o3;
  ArgParser r = makeParser(o3);
  const Status fraction = parse(r, {"--count", "2.5"});
  ASSERT_FALSE(fraction.isOk());
  EXPECT_NE(fraction.message().find("--count must be a whole number"), std::string::npos);
}

TEST(Args, RejectsUnknownOptionsAndMissingValues) {
  TestOptions o;
  ArgParser p = makeParser(o);
  EXPECT_FALSE(parse(p, {"--zsclae", "3"}).isOk());
  ArgParser q = makeParser(o);
  EXPECT_FALSE(parse(q, {"--zscale"}).isOk());
  ArgParser r = makeParser(o);
  EXPECT_FALSE(parse(r, {"--ascii=1"}).isOk());
}

TEST(Args, HelpListsEveryOptionWithDefaults) {
  TestOptions o;
  ArgParser p = makeParser(o);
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

TEST(Args, BoundOptionsAreDeclaredOnceAndWriteTheirFields) {
  struct Settings {
    int workers = 1;
    double gate_mm = 4.0;
    std::size_t ring = 8;
    std::string file;
    bool motion = true, raw = false;
    uint64_t segment_bytes = 0;
    double alpha = 0.0;
  } s;
  auto declare = [&](ArgParser& p) {
    p.bind("workers", s.workers, "N", "decode workers");
    p.bind("gate", s.gate_mm, "MM", "gate");
    p.bind("ring", s.ring, "FRAMES", "ring");
    p.bind("record", s.file, "FILE", "record here");
    p.bindFlag("no-motion", s.motion, "keep moving pixels", false);
    p.bindFlag("raw", s.raw, "raw frames too");
    p.bindScaled("segment-mb", s.segment_bytes, 1e6, "MB", "segment size");
    p.bindScaled("filter", s.alpha, 1.0, "ALPHA", "temporal filter");
  };
  {
    ArgParser p("x", "", "");
    declare(p);
    const std::string help = p.help();
    for (const char* d : {"decode workers [default: 1]", "gate [default: 4]", "ring [default: 8]",
                          "segment size [default: off]", "temporal filter [default: off]"}) {
      EXPECT_NE(help.find(d), std::string::npos) << d << " in " << help;
    }
    std::vector<std::string> args = {"--workers", "3", "--gate=2.5", "--ring", "64",
                                     "--record", "a.mcap", "--no-motion", "--raw",
                                     "--segment-mb", "1.5", "--filter", "0.25"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    ASSERT_TRUE(p.parse(int(argv.size()), argv.data()).isOk());
  }
  EXPECT_EQ(s.workers, 3);
  EXPECT_DOUBLE_EQ(s.gate_mm, 2.5);
  EXPECT_EQ(s.ring, 64u);
  EXPECT_EQ(s.file, "a.mcap");
  EXPECT_FALSE(s.motion);
  EXPECT_TRUE(s.raw);
  EXPECT_EQ(s.segment_bytes, 1500000u);
  EXPECT_DOUBLE_EQ(s.alpha, 0.25);
  // Malformed values are errors naming the option; the field keeps its value.
  ArgParser q("x", "", "");
  declare(q);
  std::string bad[] = {"--workers", "2.5"};
  char* bad_argv[] = {bad[0].data(), bad[1].data()};
  const Status st = q.parse(2, bad_argv);
  ASSERT_FALSE(st.isOk());
  EXPECT_EQ(st.message(), "--workers must be a whole number, got '2.5'");
  EXPECT_EQ(s.workers, 3);
  // set() writes a bound field like a typed value; "off" clears a scaled one.
  ASSERT_TRUE(q.set("segment-mb", "off").isOk());
  EXPECT_EQ(s.segment_bytes, 0u);
  EXPECT_FALSE(q.set("gate", "wide").isOk());
}

TEST(Args, ParsesSizes) {
  EXPECT_EQ(*parseSize("1920x1080"), std::make_pair(1920, 1080));
  EXPECT_FALSE(parseSize("1920"));
  EXPECT_FALSE(parseSize("0x10"));
  EXPECT_FALSE(parseSize("10x10x"));
}

}  // namespace
}  // namespace fringe::tools
