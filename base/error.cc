#include "base/error.h"

namespace graspsim::base {

std::string Renamed(const std::string& text, const NameMap& names) {
  std::string out;
  out.reserve(text.size());
  for (size_t at = 0; at < text.size();) {
    bool replaced = false;
    for (const auto& [from, to] : names) {
      if (!from.empty() && text.compare(at, from.size(), from) == 0) {
        out += to;
        at += from.size();
        replaced = true;
        break;
      }
    }
    if (!replaced) out += text[at++];
  }
  return out;
}

InputError Renamed(const InputError& e, const NameMap& names) {
  bool about_a_field = false;
  for (const auto& entry : names) about_a_field = about_a_field || entry.first == e.source();
  if (!about_a_field) return e;
  return InputError(Renamed(e.source(), names), Renamed(e.problem(), names));
}

}  // namespace graspsim::base
