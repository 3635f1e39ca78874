#pragma once
/// The names of an enum's values, one table per enum: the JSON and scene spelling of a protocol, an
/// outcome, a phase, a verdict. Each enum states its table once, as an array of {value, name}
/// pairs next to its ToString; these three read any such table, so no enum has a switch of its own.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace graspsim::base {

/// The name of `value` in `names` ("?" for a value the table lacks).
template <class E, std::size_t N>
constexpr const char* NameOf(const std::pair<E, const char*> (&names)[N], E value) {
  for (const auto& [v, name] : names)
    if (v == value) return name;
  return "?";
}

/// The value named `name` in `names`; nullopt for a name the table lacks.
template <class E, std::size_t N>
constexpr std::optional<E> ValueOf(const std::pair<E, const char*> (&names)[N], std::string_view name) {
  for (const auto& [v, n] : names)
    if (name == n) return v;
  return std::nullopt;
}

/// The names for a message: "a, b or c" ("a or b" for two).
template <class E, std::size_t N>
std::string NameList(const std::pair<E, const char*> (&names)[N]) {
  std::string s;
  for (std::size_t i = 0; i < N; ++i) s += std::string(i == 0 ? "" : i + 1 == N ? " or " : ", ") + names[i].second;
  return s;
}

}  // namespace graspsim::base
