// Reading, overriding, printing and validating parameter structs.
//
// Works on any struct T with a `template <class V> void visit(V& v)` member that calls
//   v.field(name, value, FieldInfo{...})   for leaves (double, int, bool, Vec3, std::string)
//   v.group(name, substruct)              for nested structs.
// Keys are dotted paths ("vehicle.mass"). Nothing here prints; problems are returned
// in a vector and turned into one-line messages with formatProblem().
//
// Problems that concern a whole file or a whole `--set` argument have an empty key; their
// value is the file name (or the argument text) and their rule says what is wrong.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "amfce/core/math.hpp"
#include "amfce/core/reflect.hpp"

namespace amfce {

/// One line: "error: <source>: key '<key>' = <value>: <rule>" (source = file name or "--set").
/// A problem without a key prints as "error: <source>: <rule>" (or "error: <source>: <value>: <rule>"
/// when the value is not the source itself). Control characters are escaped, so the result
/// never spans more than one line.
std::string formatProblem(const Problem& p, const std::string& source);

namespace param_io_detail {

template <class X>
inline constexpr bool is_leaf_type_v = std::is_same_v<X, double> || std::is_same_v<X, int> ||
                                       std::is_same_v<X, bool> || std::is_same_v<X, Vec3> ||
                                       std::is_same_v<X, std::string>;

// --- leaf readers: parse `node` into `out` if its type and bound are right; else add a problem
// and leave `out` untouched.
void readLeaf(const YAML::Node& node, const std::string& key, const FieldInfo& info, double& out,
              std::vector<Problem>& problems);
void readLeaf(const YAML::Node& node, const std::string& key, const FieldInfo& info, int& out,
              std::vector<Problem>& problems);
void readLeaf(const YAML::Node& node, const std::string& key, const FieldInfo& info, bool& out,
              std::vector<Problem>& problems);
void readLeaf(const YAML::Node& node, const std::string& key, const FieldInfo& info, Vec3& out,
              std::vector<Problem>& problems);
void readLeaf(const YAML::Node& node, const std::string& key, const FieldInfo& info, std::string& out,
              std::vector<Problem>& problems);

// --- leaf bound checks of already stored values (validate()).
void checkLeaf(const std::string& key, const FieldInfo& info, double value, std::vector<Problem>& problems);
void checkLeaf(const std::string& key, const FieldInfo& info, int value, std::vector<Problem>& problems);
void checkLeaf(const std::string& key, const FieldInfo& info, bool value, std::vector<Problem>& problems);
void checkLeaf(const std::string& key, const FieldInfo& info, const Vec3& value, std::vector<Problem>& problems);
void checkLeaf(const std::string& key, const FieldInfo& info, const std::string& value,
               std::vector<Problem>& problems);

// --- YAML text of a leaf value, loading back to the identical value (dumpYaml()).
std::string leafYaml(double value);
std::string leafYaml(int value);
std::string leafYaml(bool value);
std::string leafYaml(const Vec3& value);
std::string leafYaml(const std::string& value);
/// "  # unit, source" or "" when both are empty.
std::string leafComment(const FieldInfo& info);

/// Every dotted key of a tree: leaves (in visit order) and groups.
struct KeyIndex {
  std::vector<std::string> leaves;
  std::vector<std::string> groups;
};

class KeyCollector {
 public:
  KeyCollector(KeyIndex& index, std::string prefix) : index_(index), prefix_(std::move(prefix)) {}
  template <class X>
  void field(std::string_view name, X&, const FieldInfo& = {}) {
    static_assert(is_leaf_type_v<X>, "parameter leaves must be double, int, bool, Vec3 or std::string");
    index_.leaves.push_back(prefix_ + std::string(name));
  }
  template <class G>
  void group(std::string_view name, G& g) {
    const std::string key = prefix_ + std::string(name);
    index_.groups.push_back(key);
    KeyCollector child(index_, key + ".");
    g.visit(child);
  }

 private:
  KeyIndex& index_;
  std::string prefix_;
};

template <class T>
KeyIndex collectKeys(T& params) {
  KeyIndex index;
  KeyCollector c(index, "");
  params.visit(c);
  return index;
}

/// The entries of one YAML map level; reports duplicate and non-scalar keys on construction
/// and, in reportUnknown(), every entry no field or group asked for.
class MapLevel {
 public:
  MapLevel(const YAML::Node& map, std::string prefix, std::vector<Problem>& problems);
  /// The value stored under `name`, marking it used; nullptr when absent.
  const YAML::Node* take(std::string_view name);
  void reportUnknown(const KeyIndex& keys, std::vector<Problem>& problems) const;
  const std::string& prefix() const { return prefix_; }

 private:
  struct Entry {
    std::string name;
    YAML::Node value;
    bool used = false;
  };
  std::vector<Entry> entries_;
  std::string prefix_;
};

/// Problem for a group key whose value is not a map.
Problem groupNotMap(const std::string& key, const YAML::Node& node);
/// Problem for a document whose top level is not a map.
Problem topLevelNotMap(const std::string& source_name, const YAML::Node& node);
/// Problem for an exception yaml-cpp threw while reading a document.
Problem yamlFailure(const std::string& source_name, const std::string& what);

class YamlApplier {
 public:
  YamlApplier(const YAML::Node& map, std::string prefix, const KeyIndex& keys, std::vector<Problem>& problems)
      : level_(map, std::move(prefix), problems), keys_(keys), problems_(problems) {}

  template <class X>
  void field(std::string_view name, X& value, const FieldInfo& info = {}) {
    static_assert(is_leaf_type_v<X>, "parameter leaves must be double, int, bool, Vec3 or std::string");
    if (const YAML::Node* n = level_.take(name)) readLeaf(*n, level_.prefix() + std::string(name), info, value, problems_);
  }
  template <class G>
  void group(std::string_view name, G& g) {
    const YAML::Node* n = level_.take(name);
    if (n == nullptr || n->IsNull()) return;  // absent or an empty section: no overrides
    const std::string key = level_.prefix() + std::string(name);
    if (!n->IsMap()) {
      problems_.push_back(groupNotMap(key, *n));
      return;
    }
    YamlApplier child(*n, key + ".", keys_, problems_);
    g.visit(child);
    child.finish();
  }
  void finish() const { level_.reportUnknown(keys_, problems_); }

 private:
  MapLevel level_;
  const KeyIndex& keys_;
  std::vector<Problem>& problems_;
};

class YamlDumper {
 public:
  YamlDumper(std::string& out, int indent) : out_(out), indent_(indent) {}
  template <class X>
  void field(std::string_view name, X& value, const FieldInfo& info = {}) {
    static_assert(is_leaf_type_v<X>, "parameter leaves must be double, int, bool, Vec3 or std::string");
    out_.append(static_cast<std::size_t>(indent_), ' ');
    out_ += name;
    out_ += ": ";
    out_ += leafYaml(value);
    out_ += leafComment(info);
    out_ += '\n';
  }
  template <class G>
  void group(std::string_view name, G& g) {
    out_.append(static_cast<std::size_t>(indent_), ' ');
    out_ += name;
    out_ += ':';
    const std::size_t header_end = out_.size();
    out_ += '\n';
    YamlDumper child(out_, indent_ + 2);
    g.visit(child);
    if (out_.size() == header_end + 1) out_.replace(header_end, 1, " {}\n");  // a group without fields
  }

 private:
  std::string& out_;
  int indent_;
};

class BoundChecker {
 public:
  BoundChecker(std::string prefix, std::vector<Problem>& problems)
      : prefix_(std::move(prefix)), problems_(problems) {}
  template <class X>
  void field(std::string_view name, X& value, const FieldInfo& info = {}) {
    static_assert(is_leaf_type_v<X>, "parameter leaves must be double, int, bool, Vec3 or std::string");
    checkLeaf(prefix_ + std::string(name), info, value, problems_);
  }
  template <class G>
  void group(std::string_view name, G& g) {
    BoundChecker child(prefix_ + std::string(name) + ".", problems_);
    g.visit(child);
  }

 private:
  std::string prefix_;
  std::vector<Problem>& problems_;
};

template <class S>
concept HasPrefixedCheck = requires(S& s, ProblemList& p, const std::string& prefix) { s.check(p, prefix); };
template <class S>
concept HasRootCheck = requires(S& s, ProblemList& p) { s.check(p); };

void appendPrefixed(const ProblemList& from, const std::string& prefix, std::vector<Problem>& to);
/// Removes exact repeats (same key, value and rule), keeping the first of each.
void removeDuplicates(std::vector<Problem>& problems, std::size_t from);

template <class S>
void runChecks(S& s, const std::string& prefix, std::vector<Problem>& problems);

class CheckRunner {
 public:
  CheckRunner(std::string prefix, std::vector<Problem>& problems) : prefix_(std::move(prefix)), problems_(problems) {}
  template <class X>
  void field(std::string_view, X&, const FieldInfo& = {}) {}
  template <class G>
  void group(std::string_view name, G& g) {
    runChecks(g, prefix_ + std::string(name) + ".", problems_);
  }

 private:
  std::string prefix_;
  std::vector<Problem>& problems_;
};

// A struct with check(ProblemList&, prefix) checks itself; its groups are then visited for
// their own checks. A struct with only check(ProblemList&) (PlantParams) is taken to check its
// whole subtree with keys relative to itself: its problems get the struct's prefix and its
// groups are not visited again. Structs without check() just pass on to their groups.
template <class S>
void runChecks(S& s, const std::string& prefix, std::vector<Problem>& problems) {
  if constexpr (HasPrefixedCheck<S>) {
    ProblemList list;
    s.check(list, prefix);
    appendPrefixed(list, "", problems);
  } else if constexpr (HasRootCheck<S>) {
    ProblemList list;
    s.check(list);
    appendPrefixed(list, prefix, problems);
    return;
  }
  CheckRunner runner(prefix, problems);
  s.visit(runner);
}

/// Splits "key.path=value": the key's parts and the value parsed as YAML. False (with a
/// problem) when the text is malformed.
bool parseSetArgument(const std::string& text, std::vector<std::string>& key_parts, std::string& key,
                      YAML::Node& value, std::vector<Problem>& problems);
/// {parts[0]: {parts[1]: ... value}}
YAML::Node nestUnderKey(const std::vector<std::string>& parts, const YAML::Node& value);
/// Problem for an unknown dotted key, suggesting the closest known one.
Problem unknownKey(const std::string& key, const std::string& value_text, const KeyIndex& keys);
std::string nodeText(const YAML::Node& node);

}  // namespace param_io_detail

/// Overrides the fields of `params` named in the YAML map `root` (a partial override: keys not
/// in `root` keep their values). A null root (empty document) overrides nothing. Unknown keys,
/// values of the wrong type and values outside a field's bound are added to `problems`; such
/// values are not stored. `source_name` names the document in problems about the document.
template <class T>
void applyYaml(const YAML::Node& root, T& params, const std::string& source_name, std::vector<Problem>& problems) {
  try {
    if (!root.IsDefined() || root.IsNull()) return;
    if (!root.IsMap()) {
      problems.push_back(param_io_detail::topLevelNotMap(source_name, root));
      return;
    }
    const param_io_detail::KeyIndex keys = param_io_detail::collectKeys(params);
    param_io_detail::YamlApplier applier(root, "", keys, problems);
    params.visit(applier);
    applier.finish();
  } catch (const YAML::Exception& e) {
    problems.push_back(param_io_detail::yamlFailure(source_name, e.what()));
  }
}

/// Reads the YAML file at `path` and applies it with applyYaml(). An empty file (or one with
/// only comments) overrides nothing. A missing file, a directory, unreadable or binary content,
/// a syntax error (with line and column), several documents or a top level that is not a map
/// are problems whose value is `path`.
/// Returns the file's single document (null when empty or unreadable); non-template part.
YAML::Node readYamlFile(const std::string& path, std::vector<Problem>& problems);
/// The text part of readYamlFile: binary data, syntax errors, several documents; `source`
/// names the text in problems.
YAML::Node parseYamlText(const std::string& text, const std::string& source, std::vector<Problem>& problems);

template <class T>
void loadYamlFile(const std::string& path, T& params, std::vector<Problem>& problems) {
  const std::size_t before = problems.size();
  const YAML::Node doc = readYamlFile(path, problems);
  if (problems.size() != before) return;
  applyYaml(doc, params, path, problems);
}

/// Applies one `--set key.path=value` override. The value is parsed as YAML (a scalar, or a flow
/// sequence such as [1, 2, 3]); the key must name a field (or a group, with a flow map value).
template <class T>
void applySet(const std::string& assignment, T& params, std::vector<Problem>& problems) {
  std::vector<std::string> parts;
  std::string key;
  YAML::Node value;
  if (!param_io_detail::parseSetArgument(assignment, parts, key, value, problems)) return;
  const param_io_detail::KeyIndex keys = param_io_detail::collectKeys(params);
  bool known = false;
  for (const auto& k : keys.leaves) known = known || k == key;
  for (const auto& k : keys.groups) known = known || k == key;
  if (!known) {
    problems.push_back(param_io_detail::unknownKey(key, param_io_detail::nodeText(value), keys));
    return;
  }
  for (const auto& k : keys.groups) {
    if (k == key && !value.IsMap()) {  // "vehicle=3"; a flow map ("vehicle={mass: 20}") is fine
      problems.push_back(param_io_detail::groupNotMap(key, value));
      return;
    }
  }
  applyYaml(param_io_detail::nestUnderKey(parts, value), params, "--set", problems);
}

/// The fully resolved tree as YAML, one comment per leaf with its unit and source
/// ("mass: 19.12  # kg, Table 1"). Loading the text back gives bit-identical values.
template <class T>
std::string dumpYaml(const T& params) {
  T copy = params;  // visit() is not const
  std::string out;
  param_io_detail::YamlDumper dumper(out, 0);
  copy.visit(dumper);
  return out;
}

/// Dotted keys of every leaf, in visit order ("vehicle.mass", "vehicle.inertia", ...).
template <class T>
std::vector<std::string> listKeys(const T& params) {
  T copy = params;
  return param_io_detail::collectKeys(copy).leaves;
}

/// Checks every leaf against its bound, then runs the cross-field check() rules: a root
/// `check(ProblemList&)` or `check(ProblemList&, prefix)`, and `check(ProblemList&, "a.b.")` of
/// nested structs (see runChecks). Structs without check() are fine. Repeated identical
/// problems are reported once.
template <class T>
void validate(const T& params, std::vector<Problem>& problems) {
  T copy = params;
  const std::size_t before = problems.size();
  param_io_detail::BoundChecker bounds("", problems);
  copy.visit(bounds);
  param_io_detail::runChecks(copy, "", problems);
  param_io_detail::removeDuplicates(problems, before);
}

}  // namespace amfce
