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

}  // namespace amfce
