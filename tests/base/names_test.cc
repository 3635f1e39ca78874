// Names at the edges: base::Renamed turns a library's error about a field into the caller's
// spelling (one pass, the first entry that matches wins, other errors untouched), and the enum name
// tables of base/enum_names.h read both ways.
#include "base/enum_names.h"

#include <gtest/gtest.h>

#include <string>

#include "base/error.h"

namespace graspsim {
namespace {

TEST(Renamed, OnePassFirstEntryWinsAndAReplacementIsNotSearchedAgain) {
  const base::NameMap names = {
      {"needs trial.robustness.samples N", "needs --robustness N (or trial.robustness.samples)"},
      {"trial.robustness.samples", "--robustness"},
      {"trial.protocol", "--protocol"}};
  EXPECT_EQ(base::Renamed("needs trial.robustness.samples N", names),
            "needs --robustness N (or trial.robustness.samples)");
  EXPECT_EQ(base::Renamed("trial.protocol and trial.robustness.samples", names), "--protocol and --robustness");
  EXPECT_EQ(base::Renamed("", names), "");
  EXPECT_EQ(base::Renamed("nothing to rename", names), "nothing to rename");
}

TEST(Renamed, OnlyAnErrorAboutAFieldIsRenamed) {
  const base::NameMap names = {{"simulate.margin", "--margin"}, {"trial.protocol", "--protocol"}};
  const base::InputError field("simulate.margin", "not under dexgraspbench; use trial.protocol graspsim");
  const base::InputError renamed = base::Renamed(field, names);
  EXPECT_EQ(renamed.source(), "--margin");
  EXPECT_STREQ(renamed.what(), "--margin: not under dexgraspbench; use --protocol graspsim");
  // a scene file's error names its own keys: kept as it is
  const base::InputError scene("scene.yaml:4", "trial.protocol must be graspsim or dexgraspbench, not 'x'");
  EXPECT_STREQ(base::Renamed(scene, names).what(), scene.what());
  EXPECT_THROW(base::WithNames(names, [&]() -> int { throw field; }), base::InputError);
  try {
    base::WithNames(names, [&]() -> int { throw field; });
  } catch (const base::InputError& e) {
    EXPECT_EQ(e.source(), "--margin");
  }
  EXPECT_EQ(base::WithNames(names, [] { return 7; }), 7);
}

enum class Colour { kRed, kGreen, kBlue, kUnnamed };
constexpr std::pair<Colour, const char*> kColourNames[] = {
    {Colour::kRed, "red"}, {Colour::kGreen, "green"}, {Colour::kBlue, "blue"}};

TEST(EnumNames, BothWaysAndAListForMessages) {
  for (const auto& [value, name] : kColourNames) {
    EXPECT_STREQ(base::NameOf(kColourNames, value), name);
    EXPECT_EQ(base::ValueOf(kColourNames, name), value);
  }
  EXPECT_STREQ(base::NameOf(kColourNames, Colour::kUnnamed), "?");
  EXPECT_EQ(base::ValueOf(kColourNames, "Red"), std::nullopt);
  EXPECT_EQ(base::ValueOf(kColourNames, ""), std::nullopt);
  EXPECT_EQ(base::NameList(kColourNames), "red, green or blue");
  constexpr std::pair<Colour, const char*> two[] = {{Colour::kRed, "red"}, {Colour::kBlue, "blue"}};
  EXPECT_EQ(base::NameList(two), "red or blue");
}

}  // namespace
}  // namespace graspsim
