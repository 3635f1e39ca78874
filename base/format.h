#pragma once
/// The one number formatter of the project, for JSON-adjacent text, tables and messages: every
/// number a person reads is printed by printf's rules through these two, so a value prints the
/// same in an error line, a table and a CSV cell.
#include <string>

namespace graspsim::base {

/// Significant digits that print every double so that it reads back bit for bit.
inline constexpr int kRoundTripDigits = 17;

/// `v` as printf's "%.*g" with `significant` digits: 6 (the default, as printf's "%g" and
/// std::ostream's default) for messages, 3 or 4 for short table cells, kRoundTripDigits for
/// values that must read back exactly. "inf", "-inf" and "nan" as printf prints them.
std::string FormatG(double v, int significant = 6);

/// `v` as printf's "%.*f": `digits` digits after the point.
std::string FormatFixed(double v, int digits);

}  // namespace graspsim::base
