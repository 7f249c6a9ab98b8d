// The Monte Carlo campaign's files: runs.csv (one line per run) and summary.json.
#pragma once

#include <string>
#include <vector>

#include "amfce/io/results.hpp"
#include "amfce/sim/montecarlo.hpp"

namespace amfce {

/// runs.csv: a header and one line per row (numbers in shortest round-trip form, so equal text
/// means equal values).
std::string runsCsv(const std::vector<RunRow>& rows);
/// summary.json of a result, with the ranges used and the preset named.
std::string summaryJson(const MonteCarloResult& r, const MonteCarloRanges& ranges, const std::string& preset,
                        const Provenance& made_by = {});

/// The sampling ranges from range files (YAML, in order) and then `KEY=VALUE` overrides
/// (`--ranges`, `--range` of montecarlo and compare); the one-line errors, empty on success.
std::vector<std::string> resolveRanges(const std::vector<std::string>& files, const std::vector<std::string>& sets,
                                       MonteCarloRanges& ranges);

}  // namespace amfce
