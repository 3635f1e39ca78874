#pragma once
/// Error tiers: a broken invariant aborts; bad input throws
/// InputError (exit code 2); an expected negative outcome is a result value.
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace graspsim::base {

/// Bad input: a file, argument or value that cannot be used.
/// what() is one line: "<source>: <problem>".
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& source, const std::string& problem)
      : std::runtime_error(source.empty() ? problem : source + ": " + problem), source_(source), problem_(problem) {}
  const std::string& source() const { return source_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string source_;
  std::string problem_;
};

/// Names as a library speaks them (a field such as "trial.protocol", a phrase) and as a caller's
/// edge spells them ("--protocol" on the command line, a keyword argument in Python).
using NameMap = std::vector<std::pair<std::string, std::string>>;

/// `text` with every occurrence of a name of `names` replaced by its spelling, in one pass from the
/// left: at each place the first entry of `names` that matches there wins (so list a phrase before
/// the field it contains), and a replacement is never itself searched again.
std::string Renamed(const std::string& text, const NameMap& names);

/// An error about a field (its source is one of the names of `names`) with its source and its
/// problem Renamed: what an edge (the CLI, Python, a batch manifest) throws for a library's error
/// about a field, in its own spelling. Any other error (a file's, naming its path) as it is.
InputError Renamed(const InputError& e, const NameMap& names);

/// Calls `f`; an InputError about a field that it throws comes out Renamed by `names`.
template <class F>
auto WithNames(const NameMap& names, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    throw Renamed(e, names);
  }
}

}  // namespace graspsim::base
