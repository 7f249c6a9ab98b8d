// Parameter reflection: every parameter struct lists its fields once, in a
// `visit(V&)` member, with the rule each value must obey. The io layer uses the same
// list to read YAML, print YAML and apply `--set`; validation uses it to check values.
// Nothing here does I/O.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace amfce {

/// A closed or open interval a scalar (or each element of a vector) must lie in.
struct Bound {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  bool admits(double x) const {
    if (!std::isfinite(x)) return false;
    if (lo_open ? !(x > lo) : !(x >= lo)) return false;
    if (hi_open ? !(x < hi) : !(x <= hi)) return false;
    return true;
  }
  std::string describe() const;  // e.g. "must be finite and > 0"
};

constexpr Bound finite() { return {}; }
constexpr Bound positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
constexpr Bound nonNegative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
constexpr Bound closed(double lo, double hi) { return {lo, hi, false, false}; }
constexpr Bound open(double lo, double hi) { return {lo, hi, true, true}; }
constexpr Bound atLeast(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, false}; }

/// Metadata of one field: its rule, unit and where its value comes from.
struct FieldInfo {
  Bound bound{};
  const char* unit = "";
  const char* source = "";  // "Table 1", "assumption: ...", ...
};

/// A violated rule: names the key, the value and the rule.
struct Problem {
  std::string key;
  std::string value;
  std::string rule;
};

/// Collects cross-field problems (limits ordered, ...) during validation.
class ProblemList {
 public:
  void require(bool ok, const std::string& key, double value, const std::string& rule);
  void add(Problem p) { problems_.push_back(std::move(p)); }
  bool empty() const { return problems_.empty(); }
  const std::vector<Problem>& items() const { return problems_; }

 private:
  std::vector<Problem> problems_;
};

/// Shortest round-trip text of a double ("19.12", "1.435e-05").
std::string formatNumber(double x);

/// Levenshtein distance, for "did you mean" suggestions.
std::size_t editDistance(const std::string& a, const std::string& b);

}  // namespace amfce
