// Small text helpers shared by the writers of CSV, JSON and Markdown: numbers, quoted strings.
#pragma once

#include <charconv>
#include <cmath>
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

/// Appends x: with significant = 0 the shortest form that reads back to the same double, else
/// the shortest with at most `significant` significant digits; nan, inf and -inf as words.
inline void appendNumber(std::string& s, double x, int significant = 0) {
  if (!std::isfinite(x)) {
    s += std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
    return;
  }
  char buf[32];
  const std::to_chars_result res = significant > 0
                                       ? std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, significant)
                                       : std::to_chars(buf, buf + sizeof buf, x);
  s.append(buf, res.ptr);
}

/// A JSON number as appendNumber writes it; null when x is not finite (JSON has no nan or inf).
/// s without leading and trailing blanks and tabs.
inline std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

inline std::string jsonNumber(double x, int significant = 0) {
  if (!std::isfinite(x)) return "null";
  std::string s;
  appendNumber(s, x, significant);
  return s;
}

/// A JSON string: quotes and backslashes escaped, control characters as \u00XX.
inline std::string jsonString(const std::string& x) {
  std::string s = "\"";
  for (char c : x) {
    if (c == '"' || c == '\\') {
      s += '\\';
      s += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      s += b;
    } else {
      s += c;
    }
  }
  s += '"';
  return s;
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
