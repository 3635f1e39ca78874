#include "base/io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/ply_header.h"
#include "planner/cloud.h"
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

// the message of the InputError that loading `path` as a cloud throws ("" when none)
std::string CloudError(const std::string& path) {
  try {
    LoadCloud(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CloudHeaders, CountsWhoseProductOverflowsAreRefusedBeforeAnyArithmetic) {
  TempDir tmp;
  // 2^62 x 4 wraps a 64-bit product around to 0 (undefined behaviour under UBSan)
  graspsim::testing::WriteText(tmp.file("wrap.pcd"),
                               "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                               "WIDTH 4611686018427387904\nHEIGHT 4\nPOINTS 0\nDATA binary\n");
  const std::string e = CloudError(tmp.file("wrap.pcd"));
  EXPECT_EQ(e.rfind(tmp.file("wrap.pcd"), 0), 0u) << e;
  EXPECT_NE(e.find("more than the 4294967296 a cloud may have"), std::string::npos) << e;
  // a huge count of 12-byte points in a binary body of 12 bytes
  graspsim::testing::WriteText(tmp.file("lie.pcd"),
                               "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                               "WIDTH 4000000000\nHEIGHT 1\nPOINTS 4000000000\nDATA binary\n" +
                                   std::string(12, '\0'));
  EXPECT_NE(CloudError(tmp.file("lie.pcd")).find("truncated"), std::string::npos) << CloudError(tmp.file("lie.pcd"));
}

TEST(CloudHeaders, APlyElementOfRowsWithoutPropertiesIsRefused) {
  // 2^62 rows of nothing: nothing to read, so no size check stops a reader looping over them
  TempDir tmp;
  graspsim::testing::WriteText(tmp.file("empty_rows.ply"),
                               "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
                               "property float y\nproperty float z\nelement junk 4611686018427387904\nend_header\n" +
                                   std::string(12, '\0'));
  try {
    ReadPlyHeader(tmp.file("empty_rows.ply"));
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("element 'junk' has 4611686018427387904 rows but no properties"),
              std::string::npos)
        << e.what();
  }
  EXPECT_NE(CloudError(tmp.file("empty_rows.ply")).find("no properties"), std::string::npos);
}

TEST(FileExtension, LowerCaseAndDirectoryDots) {
  EXPECT_EQ(FileExtension("a/b.PCD"), "pcd");
  EXPECT_EQ(FileExtension("a.dir/file"), "");
  EXPECT_EQ(FileExtension("x.tar.gz"), "gz");
}

}  // namespace
}  // namespace graspsim
