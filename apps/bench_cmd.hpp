// `amfce bench`: wall-clock speed of a whole mission of the closed loop, per physics engine.
#pragma once

#include <string>
#include <vector>

namespace amfce {

/// Builds `scenario` as `amfce run` does (resolveSetup, default preset, ndo_nftsm controller;
/// empty: "cut"), flies the whole mission once to warm up, then `repeats` times with logging
/// off and, when `with_log` is set, once more with the CsvLog sink `amfce run` uses. Prints the
/// control steps per second (median over the repeats), the real-time factor, the wall time per
/// mission (Simulation::run only) and the logging overhead in % of the median (plus the time
/// CsvLog::text takes to format the rows). Returns 0, 1 if a run did not complete, 2 on bad
/// input. Figures compare only between runs on the same machine.
/// `engines` are measured one after the other in this one process (each with its warm-up), and
/// their steps-per-second ratios printed; likewise each of `sensing` (sensing.profile; empty: as
/// the scenario configures it), so `--sensing ideal,rtk` gives the cost of the vehicle's own
/// sensors and Kalman filter as a ratio measured in one process.
int runBenchCommand(const std::string& scenario, int repeats, bool with_log, const std::vector<std::string>& engines,
                    const std::vector<std::string>& sensing = {});

}  // namespace amfce
