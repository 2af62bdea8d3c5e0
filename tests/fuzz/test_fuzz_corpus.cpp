// The fuzzers' corpus — seeds and every finding, fixed — replayed through the same harness
// in the normal suite, so the ASan/UBSan build checks each one on every CI run even where
// libFuzzer itself is not built. FUZZ_CORPUS_DIR names the harness's corpus folder.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size);

TEST(FuzzCorpus, EveryEntryRunsCleanThroughItsHarness) {
  namespace fs = std::filesystem;
  ASSERT_TRUE(fs::is_directory(FUZZ_CORPUS_DIR)) << FUZZ_CORPUS_DIR;
  int entries = 0, findings = 0;
  for (const auto& entry : fs::directory_iterator(FUZZ_CORPUS_DIR)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                     std::istreambuf_iterator<char>());
    EXPECT_EQ(LLVMFuzzerTestOneInput(bytes.data(), bytes.size()), 0) << entry.path();
    ++entries;
    findings += entry.path().filename().string().rfind("finding-", 0) == 0;
  }
  std::printf("fuzz corpus %s: %d entries (%d former findings), all clean\n", FUZZ_CORPUS_DIR,
              entries, findings);
  EXPECT_GT(entries, 0);
}
