// `amfce bench`: wall-clock speed of a whole mission of the native closed loop.
#pragma once

#include <string>

namespace amfce {

/// Builds `scenario` as `amfce run` does (resolveSetup, default preset, ndo_nftsm controller)
/// and flies the whole mission `repeats` times with logging off, then `repeats` times with a
/// CsvLog sink (rows kept in memory, not formatted) when `with_log` is set. Prints the control
/// steps per second (median over the repeats), the real-time factor, the wall time per
/// mission and the logging overhead. Returns 0, 1 if a run did not complete, 2 on bad input.
/// Figures compare only between runs on the same machine.
int runBenchCommand(const std::string& scenario, int repeats, bool with_log);

}  // namespace amfce
