#include "amfce/io/param_io.hpp"
#include "amfce/core/text.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <unordered_set>
#include <system_error>

namespace amfce {

namespace {

constexpr std::size_t kMaxValueText = 80;  // longer values are cut in problems

/// Escapes control characters so a text stays on one line.
std::string oneLine(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

/// Cuts `s` to about `n` bytes without splitting a UTF-8 sequence.
std::string shorten(const std::string& s, std::size_t n) {
  if (s.size() <= n) return s;
  std::size_t cut = n;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
  return s.substr(0, cut) + "...";
}

bool isQuoted(const YAML::Node& n) {
  // yaml-cpp tags plain scalars "?" and quoted ones "!"; an explicit !!str is a string too.
  const std::string& tag = n.Tag();
  return tag == "!" || tag == "tag:yaml.org,2002:str" || tag == "!!str";
}

enum class NumberText { ok, not_a_number, out_of_range };

/// A number in YAML 1.2 core-schema syntax: decimal/exponent forms, [-+].inf, .nan.
NumberText parseNumber(const std::string& s, double& out) {
  std::size_t i = 0;
  bool negative = false;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) {
    negative = s[i] == '-';
    ++i;
  }
  const std::string rest = s.substr(i);
  if (rest == ".inf" || rest == ".Inf" || rest == ".INF") {
    out = negative ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
    return NumberText::ok;
  }
  if (i == 0 && (rest == ".nan" || rest == ".NaN" || rest == ".NAN")) {
    out = std::numeric_limits<double>::quiet_NaN();
    return NumberText::ok;
  }
  // (\.[0-9]+ | [0-9]+(\.[0-9]*)?) ([eE][-+]?[0-9]+)?
  std::size_t j = 0;
  auto digits = [&] {
    const std::size_t start = j;
    while (j < rest.size() && rest[j] >= '0' && rest[j] <= '9') ++j;
    return j - start;
  };
  const std::size_t int_digits = digits();
  std::size_t frac_digits = 0;
  if (j < rest.size() && rest[j] == '.') {
    ++j;
    frac_digits = digits();
  }
  if (int_digits == 0 && frac_digits == 0) return NumberText::not_a_number;
  if (j < rest.size() && (rest[j] == 'e' || rest[j] == 'E')) {
    ++j;
    if (j < rest.size() && (rest[j] == '+' || rest[j] == '-')) ++j;
    if (digits() == 0) return NumberText::not_a_number;
  }
  if (j != rest.size()) return NumberText::not_a_number;
  double x = 0.0;
  const auto res = std::from_chars(rest.data(), rest.data() + rest.size(), x, std::chars_format::general);
  if (res.ec == std::errc::result_out_of_range) return NumberText::out_of_range;
  if (res.ec != std::errc() || res.ptr != rest.data() + rest.size()) return NumberText::not_a_number;
  out = negative ? -x : x;
  return NumberText::ok;
}

bool isBoolText(const std::string& s, bool& out) {
  if (s == "true" || s == "True" || s == "TRUE") {
    out = true;
    return true;
  }
  if (s == "false" || s == "False" || s == "FALSE") {
    out = false;
    return true;
  }
  return false;
}

/// What a node is, for "expected X, got Y".
std::string kindOf(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "an empty value";
  if (n.IsMap()) return "a map";
  if (n.IsSequence()) {
    const std::size_t k = n.size();
    return "a sequence of " + std::to_string(k) + (k == 1 ? " element" : " elements");
  }
  if (isQuoted(n)) return "a quoted string";
  double x = 0.0;
  bool b = false;
  if (parseNumber(n.Scalar(), x) != NumberText::not_a_number) return "a number";
  if (isBoolText(n.Scalar(), b)) return "a boolean";
  return "a string";
}

/// The bound's rule; for NaN/Inf values it says the value must be finite.
std::string boundRule(const Bound& b, double x) {
  std::string r = b.describe();
  if (std::isfinite(x) || r.find("finite") != std::string::npos) return r;
  const std::string head = "must be ";
  if (r.compare(0, head.size(), head) == 0) return "must be finite and " + r.substr(head.size());
  return "must be finite; " + r;
}

std::string elementName(std::size_t i) { return "element " + std::to_string(i + 1) + " of 3"; }

/// Parses a scalar number; on failure adds "expected <expected>, got ..." and returns false.
bool readNumber(const YAML::Node& n, const std::string& key, const std::string& expected, double& x,
                std::vector<Problem>& problems) {
  if (!n.IsScalar() || isQuoted(n)) {
    problems.push_back({key, param_io_detail::nodeText(n), "expected " + expected + ", got " + kindOf(n)});
    return false;
  }
  switch (parseNumber(n.Scalar(), x)) {
    case NumberText::ok:
      return true;
    case NumberText::out_of_range:
      problems.push_back({key, param_io_detail::nodeText(n), "is out of the range of a double"});
      return false;
    case NumberText::not_a_number:
      break;
  }
  problems.push_back({key, param_io_detail::nodeText(n), "expected " + expected + ", got " + kindOf(n)});
  return false;
}

/// Offset of the first byte that cannot be in a YAML text file (NUL, other control characters,
/// invalid UTF-8), or npos.
std::size_t firstBinaryByte(const std::string& s) {
  const std::size_t n = s.size();
  std::size_t i = 0;
  while (i < n) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f) return i;
      ++i;
      continue;
    }
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return i;
    }
    if (i + len > n) return i;
    for (std::size_t k = 1; k < len; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      const unsigned char dlo = k == 1 ? lo : 0x80, dhi = k == 1 ? hi : 0xBF;
      if (d < dlo || d > dhi) return i;
    }
    i += len;
  }
  return std::string::npos;
}

std::string lastPart(const std::string& key) {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

}  // namespace

std::string formatProblem(const Problem& p, const std::string& source) {
  const std::string src = oneLine(source.empty() ? p.value : source);
  if (!p.key.empty())
    return "error: " + src + ": key '" + oneLine(p.key) + "' = " + oneLine(p.value) + ": " + oneLine(p.rule);
  if (p.value.empty() || p.value == source || source.empty()) return "error: " + src + ": " + oneLine(p.rule);
  return "error: " + src + ": " + oneLine(p.value) + ": " + oneLine(p.rule);
}

namespace param_io_detail {

std::string nodeText(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "null";
  if (n.IsScalar()) return shorten(isQuoted(n) ? "\"" + n.Scalar() + "\"" : n.Scalar(), kMaxValueText);
  YAML::Emitter em;
  em.SetSeqFormat(YAML::Flow);
  em.SetMapFormat(YAML::Flow);
  em << n;
  return shorten(em.good() ? std::string(em.c_str()) : kindOf(n), kMaxValueText);
}

// --- readers ---------------------------------------------------------------------------------

void readLeaf(const YAML::Node& n, const std::string& key, const FieldInfo& info, double& out,
              std::vector<Problem>& problems) {
  double x = 0.0;
  if (!readNumber(n, key, "a number", x, problems)) return;
  if (!info.bound.admits(x)) {
    problems.push_back({key, nodeText(n), boundRule(info.bound, x)});
    return;
  }
  out = x;
}

void readLeaf(const YAML::Node& n, const std::string& key, const FieldInfo& info, int& out,
              std::vector<Problem>& problems) {
  double x = 0.0;
  if (!readNumber(n, key, "an integer", x, problems)) return;
  if (!info.bound.admits(x)) {
    problems.push_back({key, nodeText(n), boundRule(info.bound, x)});
    return;
  }
  if (std::trunc(x) != x) {
    problems.push_back({key, nodeText(n), "must be an integer"});
    return;
  }
  if (x < static_cast<double>(INT_MIN) || x > static_cast<double>(INT_MAX)) {
    problems.push_back({key, nodeText(n),
                        "must be an integer in [" + std::to_string(INT_MIN) + ", " + std::to_string(INT_MAX) + "]"});
    return;
  }
  out = static_cast<int>(x);
}

void readLeaf(const YAML::Node& n, const std::string& key, const FieldInfo&, bool& out,
              std::vector<Problem>& problems) {
  bool b = false;
  if (!n.IsScalar() || isQuoted(n) || !isBoolText(n.Scalar(), b)) {
    problems.push_back({key, nodeText(n), "expected true or false, got " + kindOf(n)});
    return;
  }
  out = b;
}

void readLeaf(const YAML::Node& n, const std::string& key, const FieldInfo& info, Vec3& out,
              std::vector<Problem>& problems) {
  const std::string expected = "expected a sequence of 3 numbers";
  if (!n.IsSequence() || n.size() != 3) {
    problems.push_back({key, nodeText(n), expected + ", got " + kindOf(n)});
    return;
  }
  Vec3 v;
  for (std::size_t i = 0; i < 3; ++i) {
    const YAML::Node e = n[i];
    double x = 0.0;
    const NumberText t =
        (e.IsScalar() && !isQuoted(e)) ? parseNumber(e.Scalar(), x) : NumberText::not_a_number;
    if (t == NumberText::out_of_range) {
      problems.push_back({key, nodeText(n), elementName(i) + " is out of the range of a double"});
      return;
    }
    if (t == NumberText::not_a_number) {
      problems.push_back({key, nodeText(n), expected + "; " + elementName(i) + " is " + kindOf(e)});
      return;
    }
    if (!info.bound.admits(x)) {
      problems.push_back({key, nodeText(n), elementName(i) + " " + boundRule(info.bound, x)});
      return;
    }
    v[static_cast<Eigen::Index>(i)] = x;
  }
  out = v;
}

void readLeaf(const YAML::Node& n, const std::string& key, const FieldInfo&, std::string& out,
              std::vector<Problem>& problems) {
  if (!n.IsScalar()) {
    std::string rule = "expected a string, got " + kindOf(n);
    if (!n.IsDefined() || n.IsNull()) rule += " (write \"\" for an empty string)";
    problems.push_back({key, nodeText(n), rule});
    return;
  }
  out = n.Scalar();
}

// --- bound checks of stored values -----------------------------------------------------------

void checkLeaf(const std::string& key, const FieldInfo& info, double value, std::vector<Problem>& problems) {
  if (!info.bound.admits(value)) problems.push_back({key, formatNumber(value), boundRule(info.bound, value)});
}

void checkLeaf(const std::string& key, const FieldInfo& info, int value, std::vector<Problem>& problems) {
  const double x = static_cast<double>(value);
  if (!info.bound.admits(x)) problems.push_back({key, std::to_string(value), boundRule(info.bound, x)});
}

void checkLeaf(const std::string&, const FieldInfo&, bool, std::vector<Problem>&) {}

void checkLeaf(const std::string& key, const FieldInfo& info, const Vec3& value, std::vector<Problem>& problems) {
  for (std::size_t i = 0; i < 3; ++i) {
    const double x = value[static_cast<Eigen::Index>(i)];
    if (!info.bound.admits(x)) {
      problems.push_back({key, leafYaml(value), elementName(i) + " " + boundRule(info.bound, x)});
      return;
    }
  }
}

void checkLeaf(const std::string&, const FieldInfo&, const std::string&, std::vector<Problem>&) {}

// --- dump ------------------------------------------------------------------------------------

std::string leafYaml(double value) { return formatNumber(value); }
std::string leafYaml(int value) { return std::to_string(value); }
std::string leafYaml(bool value) { return value ? "true" : "false"; }
std::string leafYaml(const Vec3& value) {
  return "[" + formatNumber(value.x()) + ", " + formatNumber(value.y()) + ", " + formatNumber(value.z()) + "]";
}

std::string leafYaml(const std::string& value) {
  // Double-quoted, so any text (":", "#", leading spaces, "true", "1.5") reads back as itself.
  std::string out = "\"";
  for (const char c : value) {
    const auto u = static_cast<unsigned char>(c);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (u < 0x20 || u == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\x%02x", u);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string leafComment(const FieldInfo& info) {
  const std::string unit = info.unit ? info.unit : "";
  const std::string source = info.source ? info.source : "";
  std::string text = unit;
  if (!unit.empty() && !source.empty()) text += ", ";
  text += source;
  if (text.empty()) return "";
  std::replace(text.begin(), text.end(), '\n', ' ');
  std::replace(text.begin(), text.end(), '\r', ' ');
  return "  # " + text;
}

// --- map levels and key problems -------------------------------------------------------------

MapLevel::MapLevel(const YAML::Node& map, std::string prefix, std::vector<Problem>& problems)
    : prefix_(std::move(prefix)) {
  // The names seen so far, hashed: a scan of the entries per key made a file of 100 000 unknown
  // keys take 29 s (quadratic); 9.4 s with the hash, 1.1 s with the suggestion cap below.
  std::unordered_set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    const YAML::Node k = it->first;
    const YAML::Node v = it->second;
    if (!k.IsScalar()) {
      problems.push_back({prefix_ + nodeText(k), nodeText(v), "keys must be plain names, got " + kindOf(k)});
      continue;
    }
    const std::string name = k.Scalar();
    if (!seen.insert(name).second) {
      problems.push_back({prefix_ + name, nodeText(v), "duplicate key (given more than once in this map)"});
      continue;
    }
    entries_.push_back({name, v, false});
  }
}

const YAML::Node* MapLevel::take(std::string_view name) {
  for (auto& e : entries_) {
    if (e.name == name) {
      e.used = true;
      return &e.value;
    }
  }
  return nullptr;
}

void MapLevel::reportUnknown(const KeyIndex& keys, std::vector<Problem>& problems) const {
  // A spelling is suggested for the first unknown keys only: each costs an edit distance to every
  // known key, and nobody reads past the first screenful (printed errors stop at 50).
  constexpr int kSuggested = 50;
  int unknown = 0;
  for (const auto& e : entries_) {
    if (e.used) continue;
    const std::string key = prefix_ + e.name;
    if (++unknown > kSuggested) {
      problems.push_back({key, nodeText(e.value), "unknown key '" + key + "'"});
      continue;
    }
    const bool dotted_known = e.name.find('.') != std::string::npos &&
                              (std::find(keys.leaves.begin(), keys.leaves.end(), key) != keys.leaves.end() ||
                               std::find(keys.groups.begin(), keys.groups.end(), key) != keys.groups.end());
    if (dotted_known) {
      const auto dot = key.rfind('.');
      problems.push_back({key, nodeText(e.value),
                          "unknown key '" + key + "'; dotted keys work with --set only, in a file nest it ('" +
                              key.substr(0, dot) + "' then '" + key.substr(dot + 1) + "')"});
      continue;
    }
    problems.push_back(unknownKey(key, nodeText(e.value), keys));
  }
}

Problem unknownKey(const std::string& key, const std::string& value_text, const KeyIndex& keys) {
  const std::size_t limit = std::max<std::size_t>(2, key.size() / 3);
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  auto consider = [&](const std::vector<std::string>& list) {
    for (const auto& k : list) {
      const std::size_t d = editDistance(key, k);
      if (d < best_d) {
        best_d = d;
        best = k;
      }
    }
  };
  consider(keys.leaves);
  consider(keys.groups);
  if (best_d > limit) {
    // No close spelling: a field of that name elsewhere ("mass" -> "vehicle.mass")?
    best.clear();
    const std::string tail = lastPart(key);
    for (const auto& k : keys.leaves) {
      if (lastPart(k) == tail) {
        best = k;
        break;
      }
    }
  }
  std::string rule = "unknown key '" + key + "'";
  if (!best.empty()) rule += "; did you mean '" + best + "'?";
  return {key, value_text, rule};
}

Problem groupNotMap(const std::string& key, const YAML::Node& node) {
  return {key, nodeText(node), "expected a map of the group's keys, got " + kindOf(node)};
}

Problem topLevelNotMap(const std::string& source_name, const YAML::Node& node) {
  return {"", source_name, "the top level must be a map of keys, got " + kindOf(node)};
}

Problem yamlFailure(const std::string& source_name, const std::string& what) {
  return {"", source_name, "cannot read YAML: " + what};
}

// --- validate helpers ------------------------------------------------------------------------

void appendPrefixed(const ProblemList& from, const std::string& prefix, std::vector<Problem>& to) {
  for (const auto& p : from.items()) to.push_back({prefix + p.key, p.value, p.rule});
}

void removeDuplicates(std::vector<Problem>& problems, std::size_t from) {
  std::vector<Problem> kept(problems.begin(), problems.begin() + static_cast<std::ptrdiff_t>(from));
  for (std::size_t i = from; i < problems.size(); ++i) {
    const Problem& p = problems[i];
    const bool seen = std::any_of(kept.begin() + static_cast<std::ptrdiff_t>(from), kept.end(), [&](const Problem& q) {
      return q.key == p.key && q.value == p.value && q.rule == p.rule;
    });
    if (!seen) kept.push_back(p);
  }
  problems = std::move(kept);
}

// --- --set -----------------------------------------------------------------------------------

bool parseSetArgument(const std::string& text, std::vector<std::string>& key_parts, std::string& key,
                      YAML::Node& value, std::vector<Problem>& problems) {
  const auto eq = text.find('=');
  if (eq == std::string::npos) {
    problems.push_back({"", text, "expected KEY=VALUE (e.g. vehicle.mass=20), found no '='"});
    return false;
  }
  key = trim(text.substr(0, eq));
  const std::string value_text = trim(text.substr(eq + 1));
  if (key.empty()) {
    problems.push_back({"", text, "expected KEY=VALUE (e.g. vehicle.mass=20), found no key before '='"});
    return false;
  }
  key_parts.clear();
  std::size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (part.empty() || part.find_first_of(" \t") != std::string::npos) {
      problems.push_back({key, value_text, "malformed key (expected dotted names such as vehicle.mass)"});
      return false;
    }
    key_parts.push_back(part);
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  try {
    value = YAML::Load(value_text);
  } catch (const YAML::ParserException& e) {
    problems.push_back({key, value_text, "cannot parse the value as YAML: " + e.msg});
    return false;
  } catch (const YAML::Exception& e) {
    problems.push_back({key, value_text, std::string("cannot parse the value as YAML: ") + e.what()});
    return false;
  }
  return true;
}

YAML::Node nestUnderKey(const std::vector<std::string>& parts, const YAML::Node& value) {
  YAML::Node cur = value;
  for (auto it = parts.rbegin(); it != parts.rend(); ++it) {
    YAML::Node map(YAML::NodeType::Map);
    map[*it] = cur;
    cur.reset(map);  // rebind (operator= would assign through the handle)
  }
  return cur;
}

}  // namespace param_io_detail

// --- files -----------------------------------------------------------------------------------

YAML::Node readYamlFile(const std::string& path, std::vector<Problem>& problems) {
  namespace fs = std::filesystem;
  auto fail = [&](const std::string& rule) {
    problems.push_back({"", path, rule});
    return YAML::Node();
  };
  if (path.empty()) return fail("no file name given");
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (st.type() == fs::file_type::not_found) return fail("file not found");
  if (ec) return fail("cannot access the file: " + ec.message());
  if (fs::is_directory(st)) return fail("is a directory, not a file");
  if (!fs::is_regular_file(st)) return fail("is not a regular file");

  if (fs::file_size(path, ec) > (std::uintmax_t{1} << 20) && !ec)
    return fail("is larger than 1 MiB; parameter and scenario files are a few kB");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return fail(std::string("cannot open the file: ") + std::strerror(errno));
  std::string content;
  char buf[65536];
  std::size_t got = 0;
  while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) content.append(buf, got);
  const bool read_error = std::ferror(f) != 0;
  std::fclose(f);
  if (read_error) return fail("cannot read the file");
  return parseYamlText(content, path, problems);
}

YAML::Node parseYamlText(const std::string& content, const std::string& path, std::vector<Problem>& problems) {
  auto fail = [&](const std::string& rule) {
    problems.push_back({"", path, rule});
    return YAML::Node();
  };
  // A parameter or scenario file is a few kB; a 1 MiB file of YAML takes yaml-cpp about 120 MB and
  // 1 s (16 MiB, the cap before, 1.4 GB and minutes).
  constexpr std::size_t kMaxBytes = std::size_t{1} << 20;
  if (content.size() > kMaxBytes)
    return fail("is " + std::to_string(content.size()) + " bytes; files larger than 1 MiB are refused");
  // yaml-cpp holds every node (about 500 bytes each): a 1 MiB flow list of 520 000 numbers took
  // 275 MB and 2 s before its error. Lines and commas bound the node count (a line holds at most a
  // key, a value and a list dash): more than 100 000 of them is refused before parsing. The
  // longest accepted mission, 10 000 segments of one line each, has 10 000 lines.
  constexpr std::size_t kMaxSeparators = 100000;
  const std::size_t separators = static_cast<std::size_t>(std::count(content.begin(), content.end(), '\n') +
                                                          std::count(content.begin(), content.end(), ','));
  if (separators > kMaxSeparators)
    return fail("has " + std::to_string(separators) + " lines and commas; more than " + std::to_string(kMaxSeparators) +
                " (values a parameter or scenario file may hold) are refused");
  const std::size_t bad = firstBinaryByte(content);
  if (bad != std::string::npos) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02x", static_cast<unsigned char>(content[bad]));
    const auto line = 1 + std::count(content.begin(), content.begin() + static_cast<std::ptrdiff_t>(bad), '\n');
    return fail("is not a YAML text file: binary data (byte " + std::string(hex) + " at offset " +
                std::to_string(bad) + ", line " + std::to_string(line) + ")");
  }

  std::vector<YAML::Node> docs;
  try {
    docs = YAML::LoadAll(content);
  } catch (const YAML::ParserException& e) {
    std::string where;
    if (e.mark.line >= 0)
      where = " at line " + std::to_string(e.mark.line + 1) + ", column " + std::to_string(e.mark.column + 1);
    return fail("YAML syntax error" + where + ": " + e.msg);
  } catch (const YAML::Exception& e) {
    return fail(std::string("cannot read YAML: ") + e.what());
  }
  if (docs.empty()) return YAML::Node();  // empty or comments only: no overrides
  if (docs.size() > 1)
    return fail("contains " + std::to_string(docs.size()) + " YAML documents; expected one");
  return docs.front();
}

}  // namespace amfce
