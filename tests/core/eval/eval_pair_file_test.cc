#include "core/eval/eval_pair_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/eval/eval_json.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/core/eval/eval_test_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

TEST(EvaluationFileName, KeepsNamesApartAndSafe) {
  EXPECT_EQ(EvaluationFileName("0001"), "0001");
  EXPECT_EQ(EvaluationFileName("group/0"), "group%2F0");
  EXPECT_EQ(EvaluationFileName("a b"), "a%20b");
  EXPECT_NE(EvaluationFileName("a/b"), EvaluationFileName("a%2Fb"));
  EXPECT_EQ(EvaluationFileName(".."), "%2E.");
  EXPECT_EQ(PairFilePath("/d", "alpha", "a/0"), "/d/pairs/alpha/a%2F0.json");
}

// The pair file of pair "a/0" of "alpha" as a run of FakeOptions({"half",
// "keep"}, 4) writes it (BadPairEdits edit this one).
PairFile SomePairFile() {
  const EvaluationOptions o = test::FakeOptions({"half", "keep"}, 4);
  const auto methods = test::Instances(o);
  PairFile f;
  f.config = ConfigJson(o, "");
  f.file.label = "alpha";
  f.file.path = "/memory/alpha.h5";
  f.file.hash = "fnv1a64:alpha";
  f.pair = "a/0";
  f.records =
      EvaluatePair(test::MakePair("a/0", 0.08), "alpha", o, test::Raw(methods));
  return f;
}

TEST(PairFile, RoundTripsWithItsDigest) {
  const std::string dir = test::MakeTempDir("eval_pair_file");
  const PairFile f = SomePairFile();
  const std::string path = PairFilePath(dir, "alpha", "a/0");
  std::filesystem::create_directories(dir + "/pairs/alpha");
  WritePairFile(f, path);
  const nlohmann::json j = nlohmann::json::parse(ReadFile(path));
  EXPECT_EQ(j["digest"], PairFileDigest(j));
  EXPECT_EQ(j["digest"].get<std::string>().rfind("fnv1a64:", 0), 0u);
  const PairFile back = ReadPairFile(path);
  EXPECT_EQ(back.config, f.config);
  EXPECT_EQ(back.file.label, "alpha");
  EXPECT_EQ(back.file.hash, "fnv1a64:alpha");
  EXPECT_EQ(back.pair, "a/0");
  ASSERT_EQ(back.records.size(), f.records.size());
  for (size_t i = 0; i < f.records.size(); ++i) {
    EXPECT_EQ(TrialToJson(back.records[i]), TrialToJson(f.records[i])) << i;
  }
  // Layout only (indentation, key order) does not change the digest.
  WriteFileAtomic(path, j.dump(4));
  EXPECT_NO_THROW(ReadPairFile(path));
}

// Each bad pair file is refused with an error naming the file and what is
// wrong with it.
TEST(PairFile, RefusesEachBadFileNamingIt) {
  const std::string dir = test::MakeTempDir("eval_bad_pair");
  std::filesystem::create_directories(dir + "/pairs/alpha");
  const std::string path = PairFilePath(dir, "alpha", "a/0");
  for (const auto& bad : test::BadPairEdits()) {
    WritePairFile(SomePairFile(), path);
    ASSERT_NO_THROW(ReadPairFile(path));
    test::EditPairFile(path, bad);
    try {
      ReadPairFile(path);
      ADD_FAILURE() << bad.name << " was accepted";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << bad.name << ": " << what;
      EXPECT_NE(what.find(bad.message), std::string::npos)
          << bad.name << ": " << what;
    }
  }
}

TEST(PairFile, RefusesAFileUnderAnotherName) {
  const std::string dir = test::MakeTempDir("eval_moved_pair");
  std::filesystem::create_directories(dir + "/pairs/alpha");
  std::filesystem::create_directories(dir + "/pairs/beta");
  WritePairFile(SomePairFile(), PairFilePath(dir, "alpha", "a/1"));
  EXPECT_THROW(ReadPairFile(PairFilePath(dir, "alpha", "a/1")), Error);
  WritePairFile(SomePairFile(), PairFilePath(dir, "beta", "a/0"));
  EXPECT_THROW(ReadPairFile(PairFilePath(dir, "beta", "a/0")), Error);
  WriteFileAtomic(dir + "/pairs/alpha/x.json", "{");
  EXPECT_THROW(ReadPairFile(dir + "/pairs/alpha/x.json"), Error);
  WriteFileAtomic(dir + "/pairs/alpha/y.json", "[1, 2]");
  EXPECT_THROW(ReadPairFile(dir + "/pairs/alpha/y.json"), Error);
}

// Pair files are listed sorted; hidden files and directories are skipped.
TEST(PairFile, ListingSkipsHiddenFiles) {
  const std::string dir = test::MakeTempDir("eval_list");
  for (const char* rel : {"pairs/b/2.json", "pairs/a/1.json", "pairs/a/.t.json",
                          "pairs/.hidden/3.json", "pairs/a/4.txt"}) {
    const std::string path = dir + "/" + rel;
    std::filesystem::create_directories(
        std::filesystem::path(path).parent_path());
    WriteFileAtomic(path, "{}");
  }
  EXPECT_EQ(ListPairFiles(dir),
            (std::vector<std::string>{dir + "/pairs/a/1.json",
                                      dir + "/pairs/b/2.json"}));
  EXPECT_TRUE(ListPairFiles(dir + "/none").empty());
}

}  // namespace
}  // namespace regnet
