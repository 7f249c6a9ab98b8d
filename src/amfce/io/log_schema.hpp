// The log's schema, from the one table that also makes the CSV header and the rows
// (sim/log_columns.hpp, kLogTable): docs/log.md is logSchemaMarkdown(), and every run writes
// logSchemaJson() beside its log.csv as log.schema.json, so other tools can label, convert and
// decode it (units, frames, the values of enumerated columns). `amfce log-schema` prints either.
#pragma once

#include <string>

namespace amfce {

/// docs/log.md: the frames, then one table row per column (name, unit, frame, meaning, values).
std::string logSchemaMarkdown();
/// log.schema.json: {"format", "version", "frames", "columns": [{"name", "unit", "frame",
/// "meaning", "values": {"0": "name", ...} or absent}]} in the CSV's column order.
std::string logSchemaJson();

}  // namespace amfce
