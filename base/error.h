#pragma once
/// Error tiers: a broken invariant aborts; bad input throws
/// InputError (exit code 2); an expected negative outcome is a result value.
#include <stdexcept>
#include <string>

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

}  // namespace graspsim::base
