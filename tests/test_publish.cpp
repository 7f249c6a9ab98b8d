// Result sets are published whole or not at all (io/results.hpp, writeResultSet): `kill -9` at
// random instants of `amfce run --force` always leaves the complete earlier set or the complete new
// one, never a mix and never a temporary file a later run keeps; a full file system gives exit 4
// with the OS error and keeps the earlier set; a user's own files in a result directory survive
// an overwrite.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "amfce/io/results.hpp"
#include "cli_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace amfce::testing_support;


const std::vector<std::string> kSet{"config.yaml", "log.csv", "log.schema.json", "metrics.json"};

/// Starts `amfce ARGS` in `work` (stdout and stderr to /dev/null); returns its pid.
pid_t spawn(const fs::path& work, const std::vector<std::string>& args) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(work.c_str()) != 0) ::_exit(127);
    std::FILE* null = std::fopen("/dev/null", "w");
    if (null != nullptr) {
      ::dup2(::fileno(null), 1);
      ::dup2(::fileno(null), 2);
    }
    std::vector<char*> argv{const_cast<char*>(AMFCE_BINARY)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(AMFCE_BINARY, argv.data());
    ::_exit(127);
  }
  return pid;
}

/// What a published set must be: exactly the four files, each complete, all from one run (the
/// seed and the log rate of config.yaml are those of metrics.json and of log.csv's rows).
/// Returns the run's seed, or -1 with `why` filled.
long checkCompleteSet(const fs::path& dir, std::string& why) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  if (names != kSet) {
    why = "entries: ";
    for (const auto& n : names) why += n + " ";
    return -1;
  }
  try {
    const YAML::Node cfg = YAML::LoadFile((dir / "config.yaml").string());
    const YAML::Node m = YAML::LoadFile((dir / "metrics.json").string());
    const long seed = std::stol(cfg["run"]["seed"].as<std::string>());
    if (m["seed"].as<long>() != seed) {
      why = "config.yaml and metrics.json of different runs";
      return -1;
    }
    if (m["status"].as<std::string>() != "completed") {
      why = "metrics.json: " + m["status"].as<std::string>();
      return -1;
    }
    const std::string log = readAll(dir / "log.csv");
    if (log.empty() || log.back() != '\n') {
      why = "log.csv incomplete";
      return -1;
    }
    const double rate = cfg["simulation"]["log_rate"].as<double>();
    const long rows = static_cast<long>(std::count(log.begin(), log.end(), '\n')) - 1;
    const double expected = m["sim_time_s"].as<double>() * rate;
    if (std::abs(static_cast<double>(rows) - expected) > 2.0) {
      why = "log.csv has " + std::to_string(rows) + " rows, config.yaml's log rate gives " + std::to_string(expected);
      return -1;
    }
    YAML::LoadFile((dir / "log.schema.json").string());
    return seed;
  } catch (const std::exception& e) {
    why = e.what();
    return -1;
  }
}

class Publish : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<Scratch>("amfce_publish_");
    work_ = scratch_->work;
    std::ofstream(work_ / "short.yaml") << kShortScenario;
  }
  /// `run short.yaml --out out --force` with this seed and log rate (rtk sensing: the seed
  /// changes the log).
  std::vector<std::string> runArgs(long seed, int log_rate) const {
    return {"run", "short.yaml", "--out", "out", "--force", "--quiet", "--sensing", "rtk", "--seed", std::to_string(seed),
            "--log-rate", std::to_string(log_rate)};
  }
  std::unique_ptr<Scratch> scratch_;
  fs::path work_;
};

TEST_F(Publish, KillNineAtAnyInstantLeavesTheEarlierOrTheNewSetComplete) {
  // A first complete set, and how long a run takes.
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(runAmfce(*scratch_, runArgs(0, 1000)).code, 0);
  const double run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string why;
  ASSERT_EQ(checkCompleteSet(work_ / "out", why), 0) << why;

  std::mt19937_64 rng(12345);
  long last_complete = 0;  // the seed of the last run that exited normally
  int killed = 0, killed_while_publishing = 0, iterations = 0;
  while (killed < 100 && iterations < 400) {
    ++iterations;
    const long seed = iterations;
    const int rate = 400 + 100 * static_cast<int>(seed % 7);  // 400..1000 Hz: log length tells runs apart
    const double delay = std::uniform_real_distribution<double>(0.0, 1.2 * run_s)(rng);
    const pid_t pid = spawn(work_, runArgs(seed, rate));
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    const bool sent = ::kill(pid, SIGKILL) == 0;
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    const bool was_killed = sent && WIFSIGNALED(status);
    if (was_killed) {
      ++killed;
      for (const auto& e : fs::directory_iterator(work_))
        if (e.path().filename().string().rfind(".out.new.", 0) == 0) ++killed_while_publishing;
    } else {
      ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "run " << seed;
      last_complete = seed;
    }
    // The target: the earlier set, or (a kill after the exchange) the new one; always whole.
    const long found = checkCompleteSet(work_ / "out", why);
    ASSERT_GE(found, 0) << "after run " << seed << (was_killed ? " (killed)" : "") << ": " << why;
    ASSERT_TRUE(found == seed || found == last_complete) << "found run " << found << " after run " << seed;
    if (found == seed) last_complete = seed;
  }
  EXPECT_GE(killed, 100) << "in " << iterations << " runs of " << run_s << " s";
  // Some kills must have come during the publication, or this test did not test it.
  EXPECT_GE(killed_while_publishing, 3) << killed << " kills";
  std::cout << "  " << killed << " kills in " << iterations << " runs, " << killed_while_publishing
            << " of them while a set was being staged\n";

  // A normal run afterwards leaves no staging directory, leftover or lock file behind.
  ASSERT_EQ(runAmfce(*scratch_, runArgs(999, 1000)).code, 0);
  EXPECT_EQ(checkCompleteSet(work_ / "out", why), 999) << why;
  for (const auto& e : fs::directory_iterator(work_)) {
    const std::string n = e.path().filename().string();
    EXPECT_TRUE(n == "out" || n == "short.yaml") << "left behind: " << n;
  }
}

TEST_F(Publish, AnOverwriteKeepsTheUsersOwnFiles) {
  ASSERT_EQ(runAmfce(*scratch_, runArgs(1, 100)).code, 0);
  std::ofstream(work_ / "out" / "notes.txt") << "my notes\n";
  fs::create_directories(work_ / "out" / "figures");
  std::ofstream(work_ / "out" / "figures" / "a.png") << "png";
  ASSERT_EQ(runAmfce(*scratch_, runArgs(2, 100)).code, 0);
  EXPECT_EQ(readAll(work_ / "out" / "notes.txt"), "my notes\n");
  EXPECT_EQ(readAll(work_ / "out" / "figures" / "a.png"), "png");
  const YAML::Node m = YAML::LoadFile((work_ / "out" / "metrics.json").string());
  EXPECT_EQ(m["seed"].as<long>(), 2);
  for (const auto& e : fs::directory_iterator(work_)) {
    const std::string n = e.path().filename().string();
    EXPECT_TRUE(n == "out" || n == "short.yaml") << "left behind: " << n;
  }
}

// What is beside or behind the output directory and not the program's is never removed: a user's
// file whose name starts like a staging directory, a stale staging directory holding a file of the
// user's (kept, renamed to out.leftover.*), the target of a symbolic link given as --out
// (refused), and '.' as --out (refused).
TEST_F(Publish, NothingThatIsNotTheProgramsIsRemoved) {
  std::ofstream(work_ / ".out.new.txt") << "mine\n";
  fs::create_directories(work_ / ".out.new.AbC123");  // a stale staging directory of a killed writer
  std::ofstream(work_ / ".out.new.AbC123" / "config.yaml") << "partial";  // the set's: cleared
  fs::create_directories(work_ / ".out.new.XyZ789");
  std::ofstream(work_ / ".out.new.XyZ789" / "notes.txt") << "not the program's";  // kept
  ASSERT_EQ(runAmfce(*scratch_, runArgs(1, 100)).code, 0);
  EXPECT_EQ(readAll(work_ / ".out.new.txt"), "mine\n");
  EXPECT_FALSE(fs::exists(work_ / ".out.new.AbC123"));
  EXPECT_FALSE(fs::exists(work_ / ".out.new.XyZ789"));
  EXPECT_EQ(readAll(work_ / "out.leftover.XyZ789" / "notes.txt"), "not the program's");
  std::string why;
  EXPECT_EQ(checkCompleteSet(work_ / "out", why), 1) << why;

  fs::create_directories(work_ / "real");
  std::ofstream(work_ / "real" / "keep.txt") << "keep";
  fs::create_directory_symlink("real", work_ / "link");
  const RunResult l = runAmfce(*scratch_, {"run", "short.yaml", "--out", "link", "--force", "--quiet"});
  EXPECT_EQ(l.code, 2);
  ASSERT_EQ(l.err_lines.size(), 1u) << l.err;
  EXPECT_NE(l.err_lines[0].find("'link' is a symbolic link"), std::string::npos) << l.err_lines[0];
  EXPECT_TRUE(fs::is_symlink(work_ / "link"));
  EXPECT_EQ(readAll(work_ / "real" / "keep.txt"), "keep");

  const RunResult d = runAmfce(*scratch_, {"run", "short.yaml", "--out", ".", "--force", "--quiet"});
  EXPECT_EQ(d.code, 2);
  ASSERT_EQ(d.err_lines.size(), 1u) << d.err;
  EXPECT_NE(d.err_lines[0].find("must name a directory of its own"), std::string::npos) << d.err_lines[0];
}

/// A small tmpfs mounted at `at` for the test's life (root only; skipped otherwise).
struct SmallDisk {
  fs::path at;
  bool mounted = false;
  SmallDisk(const fs::path& where, const char* size) : at(where) {
    fs::create_directories(at);
    mounted = ::mount("tmpfs", at.c_str(), "tmpfs", 0, (std::string("size=") + size).c_str()) == 0;
  }
  ~SmallDisk() {
    if (mounted) ::umount2(at.c_str(), MNT_DETACH);
  }
};

TEST_F(Publish, AFullDiskGivesExitFourWithTheOsErrorAndKeepsTheEarlierSet) {
  SmallDisk disk(work_ / "disk", "400k");
  if (!disk.mounted) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): " << std::strerror(errno);
  // A set that fits (10 Hz log), then one that does not (1 kHz: about 1.6 MB of log.csv).
  std::vector<std::string> small{"run", "short.yaml", "--out", "disk/out", "--quiet", "--log-rate", "10"};
  ASSERT_EQ(runAmfce(*scratch_, small).code, 0);
  std::string why;
  const auto before = snapshot(work_ / "disk");
  const std::string metrics_before = readAll(work_ / "disk" / "out" / "metrics.json");
  const RunResult r = runAmfce(*scratch_, {"run", "short.yaml", "--out", "disk/out", "--force", "--quiet", "--log-rate", "1000"});
  EXPECT_EQ(r.code, 4) << r.err;
  ASSERT_EQ(r.err_lines.size(), 1u) << r.err;
  EXPECT_EQ(r.err_lines[0].rfind("error: --out: cannot write ", 0), 0u) << r.err_lines[0];
  EXPECT_NE(r.err_lines[0].find("No space left on device"), std::string::npos) << r.err_lines[0];
  EXPECT_EQ(snapshot(work_ / "disk"), before) << "the earlier set changed, or the new one left a file";
  EXPECT_EQ(readAll(work_ / "disk" / "out" / "metrics.json"), metrics_before);
  // A new directory on the full disk: nothing of it is left.
  const RunResult n = runAmfce(*scratch_, {"run", "short.yaml", "--out", "disk/new/out", "--quiet", "--log-rate", "1000"});
  EXPECT_EQ(n.code, 4) << n.err;
  EXPECT_FALSE(fs::exists(work_ / "disk" / "new"));
}

/// Peak resident memory (kB) of `amfce ARGS` run in `work`.
long peakKb(const fs::path& work, const std::vector<std::string>& args, int& code) {
  const pid_t pid = spawn(work, args);
  int status = 0;
  struct rusage ru {};
  if (::wait4(pid, &status, 0, &ru) != pid) return -1;
  code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return ru.ru_maxrss;
}

// log.csv streams to disk in a bounded buffer: `run`'s peak memory does not grow with the
// mission (a 1000 s hold writes 100 000 rows at the default 100 Hz; held in memory they took
// about 86 MB and their CSV text 90 MB more).
TEST_F(Publish, RunPeakMemoryDoesNotGrowWithTheMission) {
  auto mission = [this](const char* name, int hold_s) {
    std::ofstream(work_ / name) << "mission:\n  - {type: takeoff, altitude: 1.0, duration: 1.0}\n  - {type: hold, duration: "
                                << hold_s << "}\n  - {type: land, duration: 1.0}\n";
  };
  mission("h100.yaml", 100);
  mission("h1000.yaml", 1000);
  int code = -1;
  const long short_kb = peakKb(work_, {"run", "h100.yaml", "--out", "a", "--quiet"}, code);
  ASSERT_EQ(code, 0);
  const long long_kb = peakKb(work_, {"run", "h1000.yaml", "--out", "b", "--quiet"}, code);
  ASSERT_EQ(code, 0);
  const long rows = static_cast<long>(std::count(std::istreambuf_iterator<char>(std::ifstream(work_ / "b" / "log.csv").rdbuf()),
                                                 std::istreambuf_iterator<char>(), '\n')) - 1;
  EXPECT_GE(rows, 100000);
  std::cout << "  peak " << short_kb / 1024.0 << " MiB for 100 s, " << long_kb / 1024.0 << " MiB for 1000 s (" << rows
            << " rows)\n";
  EXPECT_LT(long_kb - short_kb, 8 * 1024) << short_kb << " kB against " << long_kb << " kB";
}

}  // namespace

// writeFileAtomic: the whole new text replaces the old, no temporary is left behind, and a
// directory that does not exist is an error naming the file.
TEST(WriteFileAtomic, ReplacesWholeLeavesNoTemporaryAndNamesAFailure) {
  const fs::path dir = fs::temp_directory_path() / ("amfce_atomic_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path f = dir / "out.txt";
  ASSERT_EQ(amfce::writeFileAtomic(f.string(), "first\n"), "");
  // A temporary a crashed process with this pid left is replaced, not in the way.
  { std::ofstream(f.string() + ".tmp." + std::to_string(::getpid())) << "stale"; }
  ASSERT_EQ(amfce::writeFileAtomic(f.string(), "second, longer\n"), "");
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), "second, longer\n");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  EXPECT_EQ(names, std::vector<std::string>{"out.txt"});
  const std::string e = amfce::writeFileAtomic((dir / "missing" / "x.txt").string(), "x");
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
  fs::remove_all(dir);
}
