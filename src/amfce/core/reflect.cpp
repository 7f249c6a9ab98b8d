#include "amfce/core/reflect.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>

namespace amfce {

std::string formatNumber(double x) {
  if (std::isnan(x)) return ".nan";
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, x);
  std::string s(buf, res.ptr);
  // Make sure YAML reads the text back as a float, not an int.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string Bound::describe() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (!has_lo && !has_hi) return "must be a finite number";
  if (has_lo && !has_hi) return std::string("must be ") + (lo_open ? "> " : ">= ") + formatNumber(lo);
  if (!has_lo && has_hi) return std::string("must be ") + (hi_open ? "< " : "<= ") + formatNumber(hi);
  return std::string("must be in ") + (lo_open ? "(" : "[") + formatNumber(lo) + ", " + formatNumber(hi) +
         (hi_open ? ")" : "]");
}

void ProblemList::require(bool ok, const std::string& key, double value, const std::string& rule) {
  if (!ok) problems_.push_back({key, formatNumber(value), rule});
}

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace amfce
