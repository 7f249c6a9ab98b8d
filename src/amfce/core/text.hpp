// Small text helpers shared by the writers of CSV and Markdown tables.
#pragma once

#include <cstdio>
#include <string>

namespace amfce {

/// A CSV field: as is, or quoted (quotes doubled, line breaks as spaces) when it holds a
/// comma, a quote or a line break.
inline std::string csvText(const std::string& x) {
  if (x.find_first_of(",\"\n\r") == std::string::npos) return x;
  std::string s = "\"";
  for (char c : x) {
    if (c == '"') s += '"';
    s += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return s + "\"";
}

/// x with `decimals` digits after the point (printf's %.*f).
inline std::string fixed(double x, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  return buf;
}

/// "x" (built with +=: GCC 12 warns falsely on a + chain of a literal and a string).
inline std::string quoted(const std::string& x) {
  std::string q = "\"";
  q += x;
  q += "\"";
  return q;
}

}  // namespace amfce
