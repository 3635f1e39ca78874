// Strict reading of YAML documents written by people (scene files, batch manifests): every error
// is an InputError naming the file and line; unknown and duplicate keys are refused.
//
// Built into graspsim's own libraries and tools only: not installed (yaml-cpp types in it).
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include <Eigen/Core>

#include "base/error.h"

namespace graspsim::sim {

/// A document being read: its path (for messages) and its folder (for relative paths in it).
struct YamlCheck {
  std::string path;
  std::filesystem::path dir;

  /// "path:line" of node n (or "path" when n has no position).
  std::string Where(const YAML::Node& n) const {
    const YAML::Mark m = n.Mark();
    return m.line >= 0 ? path + ":" + std::to_string(m.line + 1) : path;
  }
  /// Throws InputError at Where(n).
  [[noreturn]] void Fail(const YAML::Node& n, const std::string& what) const { throw base::InputError(Where(n), what); }
  /// n is a mapping whose every key is in `allowed`, each given once (yaml-cpp keeps both copies of a
  /// duplicate and finds the first).
  void Keys(const YAML::Node& n, const std::string& where, const std::set<std::string>& allowed) const {
    if (!n.IsMap()) Fail(n, where + " must be a mapping");
    std::map<std::string, int> seen;  // key -> line of its first occurrence
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) Fail(kv.first, "a key in " + where + " must be a plain name");
      const std::string k = kv.first.Scalar();
      const auto [it, fresh] = seen.emplace(k, kv.first.Mark().line + 1);
      if (!fresh) Fail(kv.first, "duplicate key '" + k + "' (first at line " + std::to_string(it->second) + ")");
      if (!allowed.count(k)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Fail(kv.first, "unknown key '" + k + "' in " + where + " (expected one of: " + list + ")");
      }
    }
  }
  /// A finite number.
  double Num(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) Fail(n, what + " must be a number");
    double d = 0.0;
    try {
      d = n.as<double>();
    } catch (const YAML::BadConversion&) {
      Fail(n, what + " must be a number, got '" + n.Scalar() + "'");
    }
    if (!std::isfinite(d)) Fail(n, what + " must be finite");
    return d;
  }
  /// A finite number > 0.
  double Positive(const YAML::Node& n, const std::string& what) const {
    const double d = Num(n, what);
    if (!(d > 0.0)) Fail(n, what + " must be positive");
    return d;
  }
  /// A list of exactly 3 finite numbers.
  Eigen::Vector3d Vec3(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence() || n.size() != 3) Fail(n, what + " must be a list of 3 numbers");
    return {Num(n[0], what), Num(n[1], what), Num(n[2], what)};
  }
};

}  // namespace graspsim::sim
