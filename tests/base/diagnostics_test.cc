#include "base/diagnostics.h"

#include <gtest/gtest.h>

#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "tests/fixture.h"

namespace graspsim {
namespace {

TEST(Diagnostics, KeepsWarningsInOrderAndPassesEveryLineToTheSink) {
  std::vector<std::pair<base::Diagnostics::Kind, std::string>> seen;
  base::Diagnostics diag([&](base::Diagnostics::Kind k, const std::string& line) { seen.emplace_back(k, line); });
  diag.Warning("a.stl: first");
  diag.Progress("scan", "six views");
  diag.Warning("b.stl: second");
  ASSERT_EQ(diag.warnings().size(), 2u);  // progress is not a warning
  EXPECT_EQ(diag.warnings()[0], "a.stl: first");
  EXPECT_EQ(diag.warnings()[1], "b.stl: second");
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_EQ(seen[1].first, base::Diagnostics::Kind::kProgress);
  EXPECT_EQ(seen[1].second, "scan: six views");
  EXPECT_EQ(seen[2].first, base::Diagnostics::Kind::kWarning);
}

TEST(Diagnostics, SerialisesTheSinkAcrossThreads) {
  long calls = 0;  // not atomic: the sink is called under the lock
  base::Diagnostics diag([&](base::Diagnostics::Kind, const std::string&) { ++calls; });
  std::vector<std::thread> pool;
  for (int t = 0; t < 4; ++t)
    pool.emplace_back([&diag, t] {
      for (int i = 0; i < 2000; ++i) diag.Warning("t" + std::to_string(t));
    });
  for (auto& th : pool) th.join();
  EXPECT_EQ(calls, 8000);
  EXPECT_EQ(diag.warnings().size(), 8000u);
}

// a closed unit cube plus one zero-area triangle: compiles (the triangle is dropped, with a warning)
std::string CubeWithDegenerateTriangle() {
  return "v 0 0 0\nv 0.04 0 0\nv 0.04 0.04 0\nv 0 0.04 0\nv 0 0 0.04\nv 0.04 0 0.04\nv 0.04 0.04 0.04\nv 0 0.04 0.04\n"
         "v 0.02 0 0\n"
         "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n"
         "f 1 9 2\n";
}

TEST(Diagnostics, QuietSilencesEveryWarningOfACommand) {
  testing::TempDir tmp;
  testing::WriteText(tmp.file("cube.obj"), CubeWithDegenerateTriangle());
  testing::WriteText(tmp.file("s.yaml"), "hand: {urdf: " + testing::SourcePath("urdf/nuaa_hand.urdf") +
                                             "}\nobjects:\n  - name: cube\n    mesh: cube.obj\n"
                                             "    pose: {xyz: [0, 0, 1.1]}\n    mass: 0.1\n");
  const std::string args = "view --scene " + tmp.file("s.yaml") + " --out " + tmp.file("v.pcd");
  const auto loud = testing::RunGraspsim(args);
  EXPECT_EQ(loud.exit_code, 0) << loud.err;
  EXPECT_NE(loud.err.find("warning: " + tmp.file("cube.obj") + ": dropped 1 of 13 triangles of zero area"),
            std::string::npos)
      << loud.err;
  const auto quiet = testing::RunGraspsim(args + " --quiet");
  EXPECT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");
}

}  // namespace
}  // namespace graspsim
