#pragma once
/// Progress on stderr for long work, shown only when stderr is a terminal and
/// the command was not given --quiet (DESIGN.md §4).
#include <string>

namespace graspsim {

/// Process-wide switch set once by the CLI from --quiet.
void SetQuiet(bool quiet);
bool IsQuiet();

/// One status line "<stage>: <message>" on stderr when progress is shown.
void ReportProgress(const std::string& stage, const std::string& message);

/// A warning line on stderr (shown unless --quiet).
void Warn(const std::string& message);

}  // namespace graspsim
