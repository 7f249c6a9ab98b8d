// Shared by the tests that run the real `amfce` binary (AMFCE_BINARY) through the shell in a
// fresh temporary directory: quoting, reading back, and the run itself.
#pragma once

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace amfce::testing_support {

namespace fs = std::filesystem;

/// The tests' short flight: takeoff to 1 m in 1 s, hold 0.5 s, land in 1 s (+1 s settling),
/// 3.5 s simulated.
inline const char* const kShortScenario =
    "# short test flight\n"
    "mission:\n"
    "  - {type: takeoff, altitude: 1.0, duration: 1.0}\n"
    "  - {type: hold, duration: 0.5}\n"
    "  - {type: land, duration: 1.0}\n";

/// `s` as one shell word.
inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

inline std::string readAll(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

inline std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

/// Every entry under `dir` (relative path -> size, -1 for directories).
inline std::map<std::string, long long> snapshot(const fs::path& dir) {
  std::map<std::string, long long> m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    m[fs::relative(e.path(), dir).string()] = e.is_directory() ? -1 : static_cast<long long>(e.file_size());
  return m;
}

struct RunResult {
  int code = -1;  // exit code; -1 if the process did not exit normally (signal)
  std::string out, err;
  std::vector<std::string> err_lines;
};

/// A scratch directory per test, `prefix` + the test's suite and name: `work` is the binary's
/// working directory (everything it writes lands there), `cap` holds its stdout and stderr.
struct Scratch {
  fs::path base, work, cap;
  explicit Scratch(const std::string& prefix) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    base = fs::temp_directory_path() / (prefix + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(base);
    work = base / "work";
    cap = base / "cap";
    fs::create_directories(work);
    fs::create_directories(cap);
  }
  ~Scratch() { fs::remove_all(base); }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
};

/// Runs `amfce ARGS` in `s.work`, with `env` (VAR=value words) in front, stdin empty.
inline RunResult runAmfce(const Scratch& s, const std::vector<std::string>& args, const std::string& env = "") {
  std::string cmd = "cd " + quote(s.work.string()) + " && ";
  cmd += env;
  cmd += ' ';
  cmd += quote(AMFCE_BINARY);
  for (const auto& a : args) {
    cmd += ' ';  // (appended in two steps: GCC 12 warns falsely on " " + quote(a) here)
    cmd += quote(a);
  }
  cmd += " < /dev/null > " + quote((s.cap / "stdout").string()) + " 2> " + quote((s.cap / "stderr").string());
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.code = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
  r.out = readAll(s.cap / "stdout");
  r.err = readAll(s.cap / "stderr");
  r.err_lines = lines(r.err);
  return r;
}

}  // namespace amfce::testing_support
