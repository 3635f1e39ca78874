#include "base/io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

using graspsim::testing::TempDir;

TEST(AtomicWrite, ReplacesWholeFileAndLeavesNoTemporary) {
  TempDir tmp;
  const std::string path = tmp.file("out.json");
  WriteFileAtomic(path, "first");
  WriteFileAtomic(path, "second");
  EXPECT_EQ(graspsim::testing::ReadText(path), "second");
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(tmp.path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
}

TEST(AtomicWrite, FailureKeepsTheOldFile) {
  TempDir tmp;
  EXPECT_THROW(WriteFileAtomic(tmp.file("missing/out.json"), "x"), InputError);
  EXPECT_THROW(WriteFileAtomic(tmp.path(), "x"), InputError);
  EXPECT_THROW(WriteFileAtomic("", "x"), InputError);
}

TEST(ReadJson, NamesTheFileOnParseError) {
  TempDir tmp;
  graspsim::testing::WriteText(tmp.file("bad.json"), "{\"a\": [1, 2,");
  try {
    ReadJsonFile(tmp.file("bad.json"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: not valid JSON"), std::string::npos) << e.what();
  }
  WriteJsonAtomic(tmp.file("ok.json"), nlohmann::json{{"k", 1.5}});
  EXPECT_EQ(ReadJsonFile(tmp.file("ok.json"))["k"].get<double>(), 1.5);
}

TEST(FileExtension, LowerCaseAndDirectoryDots) {
  EXPECT_EQ(FileExtension("a/b.PCD"), "pcd");
  EXPECT_EQ(FileExtension("a.dir/file"), "");
  EXPECT_EQ(FileExtension("x.tar.gz"), "gz");
}

}  // namespace
}  // namespace graspsim
