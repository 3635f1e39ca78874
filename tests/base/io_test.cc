// JSON inputs give one clear line naming the file: overflowing numbers, syntax
// errors, directories, FIFOs, devices and oversize files (issue 18).
#include "base/io.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <string>

#include "base/error.h"
#include "tests/fixture.h"

namespace graspsim {
namespace {

std::string Refusal(const std::string& path) {
  try {
    ReadJsonFile(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool Has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(ReadJsonFile, NumberThatOverflowsNamesFileAndLine) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("g.json");
  graspsim::testing::WriteText(path, "{\"grasps\": [\n  {\"width_m\": 1e999}\n]}\n");
  EXPECT_EQ(Refusal(path), path + ": number 1e999 at line 2, column 15 is out of range (not a finite double)");
  graspsim::testing::WriteText(path, "[-1e400]");
  EXPECT_EQ(Refusal(path), path + ": number -1e400 at line 1, column 2 is out of range (not a finite double)");
}

TEST(ReadJsonFile, SyntaxErrorsAndNonFiniteLiteralsNameFileAndLine) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("bad.json");
  graspsim::testing::WriteText(path, "{\"a\": [1, 2,");
  std::string e = Refusal(path);
  EXPECT_TRUE(Has(e, path + ": not valid JSON at line 1")) << e;
  EXPECT_FALSE(Has(e, "[json.exception")) << e;
  for (const char* text : {"{\"a\": NaN}", "{\"a\": Infinity}", "{\"a\": -inf}"}) {
    graspsim::testing::WriteText(path, text);
    e = Refusal(path);
    EXPECT_TRUE(Has(e, path + ": not valid JSON at line 1, column ")) << e;
  }
  graspsim::testing::WriteText(path, "{}\n{}");
  EXPECT_TRUE(Has(Refusal(path), path + ": not valid JSON at line 2")) << Refusal(path);
  graspsim::testing::WriteText(path, std::string(20000, '[') + std::string(20000, ']'));
  EXPECT_EQ(Refusal(path), path + ": not a usable JSON file: nested deeper than 10000 levels");
  graspsim::testing::WriteText(path, "{\"k\": [1.5, 2]}");
  EXPECT_EQ(ReadJsonFile(path)["k"][0].get<double>(), 1.5);
}

TEST(ReadJsonFile, DirectoryFifoAndDeviceAreRefusedWithoutBlocking) {
  graspsim::testing::TempDir tmp;
  EXPECT_EQ(Refusal(tmp.path()), tmp.path() + ": is a directory, not a file");
  const std::string fifo = tmp.file("grasps.json");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // no writer ever opens the FIFO: a blocking open or read would hang here
  EXPECT_EQ(Refusal(fifo), fifo + ": is not a regular file (a FIFO)");
  EXPECT_EQ(Refusal("/dev/urandom"), "/dev/urandom: is not a regular file (a character device)");
  EXPECT_EQ(Refusal(tmp.file("missing.json")), tmp.file("missing.json") + ": cannot open: No such file or directory");
  graspsim::testing::WriteText(tmp.file("empty.json"), "");
  EXPECT_EQ(Refusal(tmp.file("empty.json")), tmp.file("empty.json") + ": file is empty");
}

TEST(ReadJsonFile, OversizeFileIsRefusedBeforeReading) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("huge.json");
  graspsim::testing::WriteText(path, "{}");
  // sparse: no 2.2 GB are written or read
  ASSERT_EQ(::truncate(path.c_str(), 2362232013ll), 0);
  EXPECT_EQ(Refusal(path), path + ": 2.2 GiB is larger than the 256 MiB a JSON input may be");
  ASSERT_EQ(::truncate(path.c_str(), static_cast<off_t>(kMaxJsonInputBytes) + 1), 0);
  EXPECT_EQ(Refusal(path), path + ": 268435457 bytes is larger than the 256 MiB a JSON input may be");
}

TEST(ReadRegularFile, CapAndWhatAreTheCallers) {
  graspsim::testing::TempDir tmp;
  const std::string path = tmp.file("x.yaml");
  graspsim::testing::WriteText(path, std::string(3000, 'a'));
  EXPECT_EQ(ReadRegularFile(path, 3000).size(), 3000u);
  try {
    ReadRegularFile(path, 2048, "a scene");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": 2.9 KiB is larger than the 2 KiB a scene may be");
  }
}

TEST(JsonExceptionText, DropsTheLibraryPrefix) {
  try {
    nlohmann::json j = 3;
    (void)j.at("x");
    FAIL();
  } catch (const nlohmann::json::exception& e) {
    EXPECT_EQ(JsonExceptionText(e).find("[json"), std::string::npos) << JsonExceptionText(e);
  }
}

}  // namespace
}  // namespace graspsim
