// Campaigns beyond one process: shards and their merge, durable per-run records and --resume,
// re-flying one run of a campaign. The CLI tests run the real binary on the cut mission.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <thread>

#include "amfce/io/campaign_io.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/montecarlo.hpp"
#include "cli_support.hpp"

using namespace amfce;
using namespace amfce::testing_support;

namespace {

/// summary.json without its wall time (the one field that depends on the machine's load).
std::string withoutWallTime(const std::string& json) {
  std::string out;
  for (const std::string& l : lines(json))
    if (l.find("\"wall_time_s\"") == std::string::npos) out += l + "\n";
  return out;
}

class Campaign : public ::testing::Test {
 protected:
  Campaign() : s_("amfce_campaign_") {}
  RunResult amfce(const std::vector<std::string>& args) { return runAmfce(s_, args); }
  std::string file(const std::string& rel) { return readAll(s_.work / rel); }
  /// `merge out DIRS...` of every case exits 2 with one line containing its text and writes no `out`.
  void expectMergeRefused(const std::vector<std::pair<std::vector<std::string>, std::string>>& cases) {
    for (const auto& [dirs, want] : cases) {
      std::vector<std::string> a{"merge", "out"};
      a.insert(a.end(), dirs.begin(), dirs.end());
      const RunResult r = amfce(a);
      EXPECT_EQ(r.code, 2) << want;
      ASSERT_EQ(r.err_lines.size(), 1u) << r.err;
      EXPECT_NE(r.err.find(want), std::string::npos) << r.err;
      EXPECT_FALSE(fs::exists(s_.work / "out")) << want;
    }
  }
  /// `montecarlo cut` of `runs` runs, seed 11, 2 threads, into `out`, plus `extra`.
  RunResult mc(const std::string& out, long runs, std::vector<std::string> extra = {}) {
    std::vector<std::string> a{"montecarlo", "cut", "--runs", std::to_string(runs), "--threads", "2", "--quiet", "--out", out};
    if (std::find(extra.begin(), extra.end(), "--seed") == extra.end()) a.insert(a.end(), {"--seed", "11"});
    a.insert(a.end(), extra.begin(), extra.end());
    return amfce(a);
  }
  Scratch s_;
};

}  // namespace

// The runner over a shard's indices flies exactly the rows one process gives for those runs.
TEST(CampaignLibrary, ShardRowsAreTheSingleProcessRows) {
  SetupRequest req;
  req.scenario = "cut_ideal";
  amfce::Setup s;
  ASSERT_TRUE(resolveSetup(req, s).empty());
  const MonteCarloResult all = runMonteCarlo(s.config, s.scenario, "ndo_nftsm", makeController, {}, 7, 2, 3);
  std::vector<RunRow> merged;
  for (long i = 0; i < 3; ++i) {
    const std::vector<long> idx = shardIndices(7, i, 3);
    const MonteCarloResult r = runMonteCarloIndices(s.config, s.scenario, "ndo_nftsm", makeController, {}, 7, idx, 1, 3);
    ASSERT_EQ(r.rows.size(), idx.size());
    for (const RunRow& row : r.rows) merged.push_back(row);
  }
  std::sort(merged.begin(), merged.end(), [](const RunRow& a, const RunRow& b) { return a.index < b.index; });
  EXPECT_EQ(runsCsv(merged), runsCsv(all.rows));
  EXPECT_EQ(shardIndices(7, 1, 3), (std::vector<long>{1, 4}));
  EXPECT_THROW(runMonteCarloIndices(s.config, s.scenario, "ndo_nftsm", makeController, {}, 7, {3, 2}, 1, 3),
               std::invalid_argument);
}

// The merge's summary of rows given one at a time is summarize()'s, and finish() starts afresh.
TEST(CampaignLibrary, SummaryAccumulatorIsSummarizeOneRowAtATime) {
  SetupRequest req;
  req.scenario = "cut_ideal";
  amfce::Setup s;
  ASSERT_TRUE(resolveSetup(req, s).empty());
  const MonteCarloResult r = runMonteCarlo(s.config, s.scenario, "ndo_nftsm", makeController, {}, 4, 2, 9);
  ASSERT_EQ(r.rows.size(), 4u);
  SummaryAccumulator acc(true);
  acc.add(r.rows[0]);
  const MonteCarloSummary one = acc.finish(1, true);
  EXPECT_EQ(one.finished, 1);
  EXPECT_TRUE(one.interrupted);
  for (const RunRow& row : r.rows) acc.add(row);
  const MonteCarloSummary all = acc.finish(5, false), want = summarize(r.rows, 5, true, false);
  EXPECT_EQ(all.finished, 4);
  EXPECT_EQ(all.requested, 5);
  EXPECT_EQ(all.succeeded, want.succeeded);
  EXPECT_EQ(all.cut_through, want.cut_through);
  EXPECT_EQ(all.runs_with_contact, want.runs_with_contact);
  EXPECT_GT(want.cutting_roll_pitch_dev_deg.n, 0);
  for (const auto& [a, b] : {std::pair{all.cutting_roll_pitch_dev_deg, want.cutting_roll_pitch_dev_deg},
                             {all.recovery_time_s, want.recovery_time_s}, {all.free_flight_pos_rms_m, want.free_flight_pos_rms_m}}) {
    EXPECT_EQ(a.n, b.n);
    EXPECT_EQ(a.p5, b.p5);
    EXPECT_EQ(a.p50, b.p50);
    EXPECT_EQ(a.p95, b.p95);
    EXPECT_EQ(a.max, b.max);
  }
}

// A record line reads back to the identical row (its runs.csv text and the counts the summary
// needs); a torn or altered line ends the valid part of a file.
TEST(CampaignLibrary, RecordsRoundTripAndATornLineIsDropped) {
  SetupRequest req;
  req.scenario = "cut_ideal";
  amfce::Setup s;
  ASSERT_TRUE(resolveSetup(req, s).empty());
  const MonteCarloResult r = runMonteCarlo(s.config, s.scenario, "ndo_nftsm", makeController, {}, 3, 2, 5);
  std::string text;
  for (const RunRow& row : r.rows) text += runRecordLine(row);
  const RunRecords all = parseRunRecords(text);
  ASSERT_EQ(all.rows.size(), 3u);
  EXPECT_EQ(all.valid_bytes, text.size());
  EXPECT_EQ(all.dropped_lines, 0);
  EXPECT_EQ(runsCsv(all.rows), runsCsv(r.rows));
  const MonteCarloSummary a = summarize(all.rows, 3, true, false), b = summarize(r.rows, 3, true, false);
  EXPECT_EQ(a.runs_with_contact, b.runs_with_contact);
  EXPECT_EQ(a.free_flight_pos_rms_m.n, b.free_flight_pos_rms_m.n);
  EXPECT_EQ(a.free_flight_pos_rms_m.p50, b.free_flight_pos_rms_m.p50);
  // Torn: the last line cut anywhere (no line break), or one character of it changed.
  const std::size_t two = text.find('\n', text.find('\n') + 1) + 1;
  for (std::size_t cut : {two + 1, two + 100, text.size() - 1}) {
    const RunRecords t = parseRunRecords(text.substr(0, cut));
    EXPECT_EQ(t.rows.size(), 2u) << cut;
    EXPECT_EQ(t.valid_bytes, two) << cut;
    EXPECT_EQ(t.dropped_lines, 1) << cut;
  }
  std::string altered = text;
  altered[two + 40] = altered[two + 40] == '1' ? '2' : '1';
  EXPECT_EQ(parseRunRecords(altered).rows.size(), 2u);
  RunRow row;
  EXPECT_FALSE(parseRunRecord(altered.substr(two, altered.size() - two - 1), row).empty());
}

// Four shards merged give the single process's runs.csv, runs.records, config.yaml and
// ranges.yaml byte for byte, and its summary.json apart from the wall time.
TEST_F(Campaign, FourShardsMergedAreTheSingleProcessCampaign) {
  ASSERT_EQ(mc("single", 24).code, 0);
  for (int i = 0; i < 4; ++i) ASSERT_EQ(mc("s" + std::to_string(i), 24, {"--shard", std::to_string(i) + "/4"}).code, 0);
  // A shard holds its share only: runs i, i+4, ...
  const std::vector<std::string> s1 = lines(file("s1/runs.csv"));
  ASSERT_EQ(s1.size(), 7u);
  EXPECT_EQ(s1[1].substr(0, 2), "1,");
  EXPECT_EQ(s1[2].substr(0, 2), "5,");
  const RunResult m = amfce({"merge", "merged", "s2", "s0", "s3", "s1"});  // any order
  ASSERT_EQ(m.code, 0) << m.err;
  for (const char* f : {"runs.csv", "runs.records", "config.yaml", "ranges.yaml"})
    EXPECT_EQ(file(std::string("merged/") + f), file(std::string("single/") + f)) << f;
  const std::string a = file("single/summary.json"), b = file("merged/summary.json");
  EXPECT_NE(a.find("\"runs_finished\": 24"), std::string::npos);
  EXPECT_EQ(withoutWallTime(b), withoutWallTime(a));
  EXPECT_NE(a, "");
}

// Merging refuses what is not one complete campaign: one line naming the difference, exit 2,
// no output directory.
TEST_F(Campaign, MergeRefusesShardsOfDifferentCampaignsAndGapsOrOverlaps) {
  for (int i = 0; i < 2; ++i) ASSERT_EQ(mc("s" + std::to_string(i), 6, {"--shard", std::to_string(i) + "/2"}).code, 0);
  ASSERT_EQ(mc("seed", 6, {"--shard", "1/2", "--seed", "12"}).code, 0);
  ASSERT_EQ(mc("range", 6, {"--shard", "1/2", "--range", "wind_speed_max=1"}).code, 0);
  ASSERT_EQ(mc("param", 6, {"--shard", "1/2", "--set", "vehicle.mass=19.5"}).code, 0);
  ASSERT_EQ(mc("three", 6, {"--shard", "1/3"}).code, 0);
  // Another build: its commit in campaign.yaml.
  fs::copy(s_.work / "s1", s_.work / "build");
  {
    std::string y = file("build/campaign.yaml");
    const std::size_t at = y.find("commit: \"") + 9;
    y.insert(at, "0ther");
    std::ofstream(s_.work / "build" / "campaign.yaml", std::ios::binary) << y;
  }
  // An incomplete shard: one record line gone.
  fs::copy(s_.work / "s1", s_.work / "short");
  {
    const std::vector<std::string> rec = lines(file("short/runs.records"));
    std::ofstream f(s_.work / "short" / "runs.records", std::ios::binary);
    for (std::size_t k = 0; k + 1 < rec.size(); ++k) f << rec[k] << "\n";
  }
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases{
      {{"s0", "seed"}, "are not shards of one campaign: seed 11 vs 12"},
      {{"s0", "range"}, "are not shards of one campaign: ranges.yaml (sampling ranges)"},
      {{"s0", "param"}, "are not shards of one campaign: config.yaml (parameters) "},
      {{"s0", "three"}, "are not shards of one campaign: shards 2 vs 3"},
      {{"s0", "build"}, "are not shards of one campaign: commit"},
      {{"s0"}, "shard(s) 1 of 2 are missing"},
      {{"s0", "s1", "s1"}, "shard 1/2 is given twice"},
      {{"s0", "short"}, "(shard 1/2): incomplete, 2 of 3 runs"},
      {{"s0", "nowhere"}, "'nowhere' is not a campaign directory"}};
  expectMergeRefused(cases);
  // The parameter that differs is named.
  const RunResult p = amfce({"merge", "out", "s0", "param"});
  EXPECT_NE(p.err.find("mass: 19.5"), std::string::npos) << p.err;
  // A bad --shard: one line naming it.
  const RunResult bad = mc("bad", 6, {"--shard", "2/2"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("error: --shard: key 'shard' = 2/2: must be I/N"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(s_.work / "bad"));
}

namespace {

/// Starts `amfce ARGS` in the scratch directory in the background; its process id.
pid_t spawnAmfce(const Scratch& s, const std::vector<std::string>& args) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(s.work.c_str()) != 0) ::_exit(127);
    std::vector<char*> argv;
    std::string bin = AMFCE_BINARY;
    argv.push_back(bin.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::freopen("/dev/null", "r", stdin);
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execv(bin.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

/// Waits (at most 60 s) until `partial` holds at least `n` whole record lines.
void waitForRecords(const fs::path& partial, long n) {
  for (int k = 0; k < 60000; ++k) {
    const std::string t = readAll(partial);
    if (std::count(t.begin(), t.end(), '\n') >= n) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ADD_FAILURE() << partial << " did not reach " << n << " records";
}

long recordedRuns(const fs::path& partial) {
  const RunRecords r = parseRunRecords(readAll(partial));
  return static_cast<long>(r.rows.size());
}

}  // namespace

// kill -9 at a random instant of a campaign (a crash, a lost node, a job's hard limit): every
// finished run is in runs.partial; --resume flies only the others and the result is the
// uninterrupted campaign's, byte for byte apart from the wall time.
TEST_F(Campaign, KilledWithSigkillAndResumedIsTheUninterruptedCampaign) {
  const long runs = 40;
  ASSERT_EQ(mc("whole", runs).code, 0);
  // A random instant: once a random number of runs (1..20 of 40) is recorded, whatever the
  // machine's speed.
  std::mt19937 rng(std::random_device{}());
  const long target = std::uniform_int_distribution<long>(1, 20)(rng);
  const pid_t pid = spawnAmfce(s_, {"montecarlo", "cut", "--runs", std::to_string(runs), "--seed", "11", "--threads", "2",
                                    "--quiet", "--out", "killed"});
  ASSERT_GT(pid, 0);
  const fs::path partial = s_.work / ".killed.partial" / "runs.partial";
  waitForRecords(partial, target);
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "killed after " << target << " runs";
  ASSERT_TRUE(fs::exists(partial)) << target;
  const long recorded = recordedRuns(partial);
  EXPECT_LT(recorded, runs) << target;
  EXPECT_FALSE(fs::exists(s_.work / "killed" / "runs.csv"));  // nothing published by the killed one
  // Without --resume (and without --force) the unfinished campaign is not thrown away.
  const RunResult again = mc("killed", runs);
  EXPECT_EQ(again.code, 2);
  EXPECT_NE(again.err.find("has an unfinished campaign"), std::string::npos) << again.err;
  // A torn last line (a write cut short) is dropped and its run flown again.
  { std::ofstream(partial, std::ios::binary | std::ios::app) << "0123456789abcdef 1 2 3"; }
  const RunResult r = mc("killed", runs, {"--resume"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("resume: " + std::to_string(recorded) + " of 40 runs recorded, flying the " +
                       std::to_string(runs - recorded) + " missing"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("1 torn line(s) at the end dropped"), std::string::npos) << r.err;
  for (const char* f : {"runs.csv", "runs.records", "config.yaml", "ranges.yaml"})
    EXPECT_EQ(file(std::string("killed/") + f), file(std::string("whole/") + f)) << f << ", killed after " << target << " recorded runs";
  EXPECT_EQ(withoutWallTime(file("killed/summary.json")), withoutWallTime(file("whole/summary.json")));
  EXPECT_FALSE(fs::exists(s_.work / ".killed.partial"));  // complete: nothing left to resume
  // Resuming a complete campaign flies nothing.
  const RunResult done = mc("killed", runs, {"--resume"});
  EXPECT_EQ(done.code, 0);
  EXPECT_NE(done.err.find("is complete (40 runs): nothing to resume"), std::string::npos) << done.err;
}

// SIGTERM (a job's time limit): the interrupted set is published and --resume completes it; a
// resume with other parameters is refused with one line naming the difference.
TEST_F(Campaign, StoppedBySigtermResumesAndAResumeOfAnotherCampaignIsRefused) {
  const long runs = 40;
  ASSERT_EQ(mc("whole", runs, {"--shard", "1/2"}).code, 0);
  const pid_t pid = spawnAmfce(s_, {"montecarlo", "cut", "--runs", std::to_string(runs), "--seed", "11", "--threads", "2",
                                    "--quiet", "--out", "stopped", "--shard", "1/2"});
  waitForRecords(s_.work / ".stopped.partial" / "runs.partial", 3);  // 3 of its 20 runs
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 143);
  EXPECT_NE(file("stopped/summary.json").find("\"interrupted\": true"), std::string::npos);
  const RunResult other = mc("stopped", runs, {"--shard", "1/2", "--resume", "--seed", "12"});
  EXPECT_EQ(other.code, 2);
  ASSERT_EQ(other.err_lines.size(), 1u) << other.err;
  EXPECT_NE(other.err.find("is another campaign than this command's: seed 11 vs 12 (its value vs this command's)"), std::string::npos) << other.err;
  const RunResult r = mc("stopped", runs, {"--shard", "1/2", "--resume"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(file("stopped/runs.csv"), file("whole/runs.csv"));
  EXPECT_EQ(withoutWallTime(file("stopped/summary.json")), withoutWallTime(file("whole/summary.json")));
}

// run --from-campaign DIR --index K flies run K with its draw and writes the full log; its row
// (row.csv) is row K of the campaign's runs.csv, byte for byte, for 5 random K, from the
// directory of one process and from a shard's. A recorded row the flight does not reproduce is
// reported (exit 1).
TEST_F(Campaign, FromCampaignReproducesRowKExactly) {
  const long runs = 30;
  ASSERT_EQ(mc("c", runs).code, 0);
  ASSERT_EQ(mc("s1", runs, {"--shard", "1/3"}).code, 0);
  const std::vector<std::string> rows = lines(file("c/runs.csv"));
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(runs + 1));
  std::mt19937 rng(std::random_device{}());
  std::vector<long> ks;
  while (ks.size() < 5) {
    const long k = std::uniform_int_distribution<long>(0, runs - 1)(rng);
    if (std::find(ks.begin(), ks.end(), k) == ks.end()) ks.push_back(k);
  }
  for (long k : ks) {
    const std::string out = "r" + std::to_string(k);
    const RunResult r = amfce({"run", "--from-campaign", "c", "--index", std::to_string(k), "--out", out});
    ASSERT_EQ(r.code, 0) << k << "\n" << r.err;
    EXPECT_NE(r.out.find("reproduces row " + std::to_string(k) + " of the campaign's runs.csv exactly"), std::string::npos);
    const std::vector<std::string> row = lines(file(out + "/row.csv"));
    ASSERT_EQ(row.size(), 2u);
    EXPECT_EQ(row[0], rows[0]);
    EXPECT_EQ(row[1], rows[static_cast<std::size_t>(k + 1)]) << "run " << k;
    // The full log of the flight: 100 rows a second of its simulated time.
    const std::vector<std::string> log = lines(file(out + "/log.csv"));
    EXPECT_GT(log.size(), 4000u) << k;
    EXPECT_NE(file(out + "/metrics.json").find("\"status\": \"completed\""), std::string::npos) << k;
  }
  // From a shard's directory: its runs are rows of the whole campaign too.
  const RunResult sh = amfce({"run", "--from-campaign", "s1", "--index", "4", "--out", "sh4", "--quiet"});
  ASSERT_EQ(sh.code, 0) << sh.err;
  EXPECT_EQ(lines(file("sh4/row.csv"))[1], rows[5]);
  // A recorded row that the flight does not give.
  {
    RunRecords rec = parseRunRecords(file("c/runs.records"));
    ASSERT_EQ(rec.rows.size(), static_cast<std::size_t>(runs));
    rec.rows[3].metrics.effort_rms += 1e-9;
    std::ofstream f(s_.work / "c" / "runs.records", std::ios::binary);
    for (const RunRow& r : rec.rows) f << runRecordLine(r);
  }
  const RunResult bad = amfce({"run", "--from-campaign", "c", "--index", "3", "--out", "b3", "--quiet"});
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("error: run 3 does not reproduce the campaign's row"), std::string::npos) << bad.err;
  // Options the campaign fixes are refused.
  const RunResult fixed = amfce({"run", "--from-campaign", "c", "--index", "3", "--controller", "pid", "--out", "x"});
  EXPECT_EQ(fixed.code, 2);
  EXPECT_NE(fixed.err.find("error: --from-campaign: key 'controller' is given"), std::string::npos) << fixed.err;
  const RunResult range = amfce({"run", "--from-campaign", "c", "--index", "30", "--out", "x"});
  EXPECT_EQ(range.code, 2);
  EXPECT_NE(range.err.find("error: --index: key 'index' = 30: must be a run of the campaign, in [0, 29]"), std::string::npos);
  EXPECT_FALSE(fs::exists(s_.work / "x"));
}

// montecarlo --slurm writes the job array (one task per shard, each into its own directory and
// log, resuming) and the merge job; without sbatch on PATH it says how to submit them. Bad
// combinations are refused with one line.
TEST_F(Campaign, SlurmScriptsAreAJobArrayAndAMergeJob) {
  const RunResult r = runAmfce(s_, {"montecarlo", "cut", "--runs", "10", "--seed", "4", "--slurm", "--shards", "3",
                                    "--slurm-arg=--time=0:10:00", "--slurm-arg", "--partition=debug", "--out", "camp"},
                               "PATH=/nonexistent");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("sbatch is not on PATH, submit them with"), std::string::npos) << r.out;
  const std::string a = file("camp/campaign.sbatch"), m = file("camp/merge.sbatch");
  for (const char* want : {"#SBATCH --array=0-2\n", "#SBATCH --time=0:10:00\n", "#SBATCH --partition=debug\n",
                           "/logs/shard_%a.log\n", " --runs 10 --seed 4 --threads 1 ", " --resume --shard \"$i/3\" --out "})
    EXPECT_NE(a.find(want), std::string::npos) << want << "\n" << a;
  for (const char* want : {" merge --force ", "/merged ", "/shard_0 ", "/shard_2\n", "/logs/merge.log\n", "#SBATCH --time=0:10:00\n"})
    EXPECT_NE(m.find(want), std::string::npos) << want << "\n" << m;
  EXPECT_TRUE(fs::is_directory(s_.work / "camp" / "logs"));
  const RunResult st = amfce({"campaign", "status", "camp"});
  EXPECT_EQ(st.code, 1);
  EXPECT_NE(st.out.find("3 shards: 0 finished, 0 running, 0 failed, 3 pending; not merged"), std::string::npos) << st.out;
  const std::vector<std::pair<std::vector<std::string>, std::string>> bad{
      {{"--slurm"}, "error: --shards: key 'shards' is missing"},
      {{"--slurm", "--shards", "11"}, "error: --shards: key 'shards' = 11: must be a whole number in [1, min(runs, 10000)]"},
      {{"--slurm", "--shards", "2", "--shard", "0/2"}, "error: --shard: key 'shard' = 0/2: --slurm makes the shards itself"},
      {{"--shards", "2"}, "error: --shards: key 'shards' is given without --slurm"},
      {{"--slurm", "--shards", "2", "--slurm-arg", "time=1"}, "error: --slurm-arg: key 'slurm_arg' = \"time=1\": must be one sbatch option"}};
  for (const auto& [extra, want] : bad) {
    std::vector<std::string> args{"montecarlo", "cut", "--runs", "10", "--out", "x"};
    args.insert(args.end(), extra.begin(), extra.end());
    const RunResult b = runAmfce(s_, args, "PATH=/nonexistent");
    EXPECT_EQ(b.code, 2) << want;
    ASSERT_EQ(b.err_lines.size(), 1u) << b.err;
    EXPECT_NE(b.err.find(want), std::string::npos) << b.err;
    EXPECT_FALSE(fs::exists(s_.work / "x")) << want;
  }
}

// sweep: a campaign at every grid point (the product of the --grid axes, last fastest), each the
// campaign `montecarlo --set KEY=V...` gives, and the table with the success rate's 95 % interval.
TEST_F(Campaign, SweepIsACampaignAtEveryGridPoint) {
  const RunResult r = amfce({"sweep", "cut", "--grid", "controller.gamma=0.3,0.5", "--grid", "controller.feed_force=5,6",
                             "--runs", "3", "--seed", "11", "--threads", "2", "--quiet", "--out", "sw"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<std::string> table = lines(file("sw/sweep.csv"));
  ASSERT_EQ(table.size(), 5u);
  EXPECT_EQ(table[0].substr(0, 51), "point,controller.gamma,controller.feed_force,runs,s");
  EXPECT_EQ(table[2].substr(0, 14), "1,0.3,6,3,3,1,");
  EXPECT_EQ(table[3].substr(0, 8), "2,0.5,5,");
  ASSERT_EQ(mc("one", 3, {"--set", "controller.gamma=0.3", "--set", "controller.feed_force=6"}).code, 0);
  EXPECT_EQ(file("sw/point_1/runs.csv"), file("one/runs.csv"));
  EXPECT_NE(file("sw/point_1/runs.csv"), file("sw/point_0/runs.csv"));
  EXPECT_NE(file("sw/sweep.md").find("| 1 | 0.3 | 6 | 3 | 100.0 % (43.9-100.0) |"), std::string::npos) << file("sw/sweep.md");
  // A second run of the same sweep (--resume) flies nothing and gives the same table.
  const RunResult again = amfce({"sweep", "cut", "--grid", "controller.gamma=0.3,0.5", "--grid", "controller.feed_force=5,6",
                                 "--runs", "3", "--seed", "11", "--threads", "2", "--quiet", "--out", "sw", "--resume"});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(lines(file("sw/sweep.csv")), table);
  // The figures: a heatmap per metric of the sweep, histograms and outcomes of a point's campaign.
  auto plot = [&](const std::string& dir) {
    const std::string cmd = "cd " + quote(s_.work.string()) + " && /usr/bin/python3 " +
                            quote(std::string(AMFCE_SOURCE_DIR) + "/tools/plot_campaign.py") + " " + quote(dir) +
                            " < /dev/null > /dev/null 2> " + quote((s_.cap / "stderr").string());
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  ASSERT_EQ(plot("sw"), 0) << readAll(s_.cap / "stderr");
  ASSERT_EQ(plot("sw/point_1"), 0) << readAll(s_.cap / "stderr");
  for (const char* png : {"sw/sweep_success_rate.png", "sw/sweep_cut_roll_pitch_dev_p95_deg.png",
                          "sw/sweep_recovery_time_p95_s.png", "sw/point_1/campaign_metrics.png",
                          "sw/point_1/campaign_outcomes.png"})
    EXPECT_EQ(file(png).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << png;
  EXPECT_EQ(plot("."), 2);
  EXPECT_EQ(lines(readAll(s_.cap / "stderr")).size(), 1u) << readAll(s_.cap / "stderr");
  for (const auto& [grid, want] : std::vector<std::pair<std::string, std::string>>{
           {"controller.gamma", "error: --grid: key 'grid' = controller.gamma: must be KEY=V1,V2,..."},
           {"controller.gama=1,2", "controller.gama"},
           {"controller.gamma=0.3,abc", "controller.gamma"}}) {
    const RunResult b = amfce({"sweep", "cut", "--grid", grid, "--runs", "2", "--out", "bad", "--quiet"});
    EXPECT_EQ(b.code, 2) << grid;
    ASSERT_FALSE(b.err_lines.empty()) << grid;
    EXPECT_NE(b.err_lines[0].find(want), std::string::npos) << b.err;
    EXPECT_FALSE(fs::exists(s_.work / "bad")) << grid;
  }
}

// A 1000-run campaign of short flights: 3 shards merged (the rows streamed, run k the next record
// of shard k % 3) give the single process's files byte for byte; so does a merge of 300 shards cut
// from its records, more than the merge keeps open at once (the rest are reopened per row).
TEST_F(Campaign, StreamingMergeOfAThousandRunsIsTheSingleProcessCampaign) {
  std::ofstream(s_.work / "short.yaml") << kShortScenario;
  auto fly = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> a{"montecarlo", "short.yaml", "--runs", "1000", "--seed", "5", "--threads", "2", "--quiet", "--out", out};
    a.insert(a.end(), extra.begin(), extra.end());
    return amfce(a);
  };
  ASSERT_EQ(fly("single", {}).code, 0);
  for (int i = 0; i < 3; ++i) ASSERT_EQ(fly("s" + std::to_string(i), {"--shard", std::to_string(i) + "/3"}).code, 0);
  const RunResult m = amfce({"merge", "merged", "s1", "s2", "s0"});
  ASSERT_EQ(m.code, 0) << m.err;
  for (const char* f : {"runs.csv", "runs.records", "config.yaml", "ranges.yaml"})
    EXPECT_EQ(file(std::string("merged/") + f), file(std::string("single/") + f)) << f;
  EXPECT_EQ(lines(file("merged/runs.csv")).size(), 1001u);
  EXPECT_NE(file("single/summary.json").find("\"runs_finished\": 1000"), std::string::npos);
  EXPECT_EQ(withoutWallTime(file("merged/summary.json")), withoutWallTime(file("single/summary.json")));
  EXPECT_NE(file("merged/campaign.yaml").find("merged_shards: 3\n"), std::string::npos);

  // 300 shards made from the single campaign's records (shard i: the runs k % 300 == i).
  const std::vector<std::string> rec = lines(file("single/runs.records"));
  ASSERT_EQ(rec.size(), 1000u);
  std::string yaml = file("single/campaign.yaml");
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"\nshards: 1\n", "\nshards: 300\n"}, {"\nshard: 0\n", "\nshard: @\n"}}) {
    const std::size_t at = yaml.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    yaml.replace(at, from.size(), to);
  }
  std::vector<std::string> args{"merge", "many"};
  for (int i = 0; i < 300; ++i) {
    const fs::path d = s_.work / "parts" / std::to_string(i);
    fs::create_directories(d);
    for (const char* f : {"config.yaml", "ranges.yaml"}) fs::copy_file(s_.work / "single" / f, d / f);
    std::string y = yaml;
    y.replace(y.find('@'), 1, std::to_string(i));
    std::ofstream(d / "campaign.yaml", std::ios::binary) << y;
    std::ofstream r(d / "runs.records", std::ios::binary);
    for (std::size_t k = static_cast<std::size_t>(i); k < rec.size(); k += 300) r << rec[k] << "\n";
    args.push_back("parts/" + std::to_string(i));
  }
  std::reverse(args.begin() + 2, args.end());
  const RunResult many = amfce(args);
  ASSERT_EQ(many.code, 0) << many.err;
  for (const char* f : {"runs.csv", "runs.records", "config.yaml", "ranges.yaml"})
    EXPECT_EQ(file(std::string("many/") + f), file(std::string("single/") + f)) << f;
  EXPECT_EQ(withoutWallTime(file("many/summary.json")), withoutWallTime(file("single/summary.json")));
  // A record out of run-index order, and a damaged one: one line each, nothing written.
  {
    std::ofstream r(s_.work / "parts" / "7" / "runs.records", std::ios::binary);
    r << rec[307] << "\n" << rec[7] << "\n" << rec[607] << "\n" << rec[907] << "\n";
  }
  std::string torn = rec[8];
  torn[30] = torn[30] == '1' ? '2' : '1';
  {
    std::ofstream r(s_.work / "parts" / "8" / "runs.records", std::ios::binary);
    r << rec[8] << "\n" << torn << "\n";
  }
  for (const auto& [dir, want] : std::vector<std::pair<std::string, std::string>>{
           {"parts/7", "(shard 7/300): run 7 is recorded out of run-index order"},
           {"parts/8", "runs.records: line 2 is not a run record (damaged file)"}}) {
    std::vector<std::string> a = args;
    a[1] = "bad";
    const RunResult b = amfce(a);
    EXPECT_EQ(b.code, 2) << want;
    ASSERT_EQ(b.err_lines.size(), 1u) << b.err;
    EXPECT_NE(b.err.find(want), std::string::npos) << b.err;
    EXPECT_FALSE(fs::exists(s_.work / "bad"));
    fs::remove(s_.work / dir / "runs.records");  // (the next case: the other file)
    std::ofstream r(s_.work / dir / "runs.records", std::ios::binary);
    const std::size_t i = static_cast<std::size_t>(std::stoi(dir.substr(6)));
    for (std::size_t k = i; k < rec.size(); k += 300) r << rec[k] << "\n";
  }
}

// sweep --shard I/N: every point's campaign sharded I/N into the shard's directory; `merge` of the
// shards gives the single process's sweep (its table, every point's campaign) byte for byte apart
// from the wall times; shards of another sweep, a missing shard, bad options are refused.
TEST_F(Campaign, SweepShardsMergedAreTheSingleProcessSweep) {
  std::ofstream(s_.work / "short.yaml") << kShortScenario;
  auto sweep = [&](const std::string& out, const std::string& grid, std::vector<std::string> extra) {
    std::vector<std::string> a{"sweep", "short.yaml", "--grid", grid, "--runs", "8", "--seed", "3", "--threads", "1", "--quiet", "--out", out};
    a.insert(a.end(), extra.begin(), extra.end());
    return amfce(a);
  };
  const std::string grid = "controller.gamma=0.3,0.5";
  ASSERT_EQ(sweep("single", grid, {}).code, 0);
  for (int i = 0; i < 3; ++i) {
    const RunResult r = sweep("s" + std::to_string(i), grid, {"--shard", std::to_string(i) + "/3"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err, "");
  }
  EXPECT_FALSE(fs::exists(s_.work / "s1" / "sweep.csv"));  // a shard's share: the table is the merge's
  EXPECT_EQ(lines(file("s1/point_1/runs.csv")).size(), 4u);  // runs 1, 4, 7
  const RunResult m = amfce({"merge", "merged", "s2", "s0", "s1"});
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_NE(m.out.find("3 shards of a sweep of 2 points of 8 runs"), std::string::npos) << m.out;
  for (const char* f : {"sweep.csv", "sweep.md"}) EXPECT_EQ(file(std::string("merged/") + f), file(std::string("single/") + f)) << f;
  EXPECT_EQ(lines(file("merged/sweep.csv")).size(), 3u);
  for (const char* p : {"point_0/", "point_1/"}) {
    for (const char* f : {"runs.csv", "runs.records", "config.yaml", "ranges.yaml"})
      EXPECT_EQ(file(std::string("merged/") + p + f), file(std::string("single/") + p + f)) << p << f;
    EXPECT_EQ(withoutWallTime(file(std::string("merged/") + p + "summary.json")),
              withoutWallTime(file(std::string("single/") + p + "summary.json")))
        << p;
  }
  std::string y = file("single/sweep.yaml");
  y.replace(y.find("merged_shards: 0"), 16, "merged_shards: 3");
  EXPECT_EQ(file("merged/sweep.yaml"), y);

  ASSERT_EQ(sweep("other", "controller.gamma=0.3,0.6", {"--shard", "2/3"}).code, 0);
  ASSERT_EQ(amfce({"montecarlo", "short.yaml", "--runs", "8", "--seed", "3", "--threads", "1", "--quiet", "--out", "mc"}).code, 0);
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases{
      {{"s0", "s1", "other"}, "error: merge: 's0' and 'other' are not shards of one sweep: grid [\"controller.gamma=0.3,0.5\"] vs [\"controller.gamma=0.3,0.6\"]"},
      {{"s0", "s1"}, "error: merge: shard(s) 2 of 3 of the sweep are missing"},
      {{"s0", "s1", "s1"}, "error: merge: shard 1/3 of the sweep is given twice"},
      {{"s0", "mc"}, "error: merge: 'mc' is not a sweep directory (no readable sweep.yaml)"}};
  expectMergeRefused(cases);
  // A shard resumed with another grid is refused; a complete one resumes to itself.
  const auto before = snapshot(s_.work / "s0");
  const RunResult again = sweep("s0", "controller.gamma=0.3,0.6", {"--shard", "0/3", "--resume"});
  EXPECT_EQ(again.code, 2);
  EXPECT_NE(again.err.find("is another sweep than this command's: grid"), std::string::npos) << again.err;
  EXPECT_EQ(snapshot(s_.work / "s0"), before);
  ASSERT_EQ(sweep("s0", grid, {"--shard", "0/3", "--resume"}).code, 0);
  EXPECT_EQ(snapshot(s_.work / "s0"), before);

  // Bad options: one line naming the option, the value and the rule; nothing written.
  const std::vector<std::pair<std::vector<std::string>, std::string>> bad{
      {{"--shard", "3/3"}, "error: --shard: key 'shard' = 3/3: must be I/N, whole numbers with 0 <= I < N <= runs (8)"},
      {{"--shard", "1/9"}, "error: --shard: key 'shard' = 1/9: must be I/N"},
      {{"--shard", "a/2"}, "error: --shard: key 'shard' = a/2: must be I/N"},
      {{"--runs", "0"}, "error: --runs: key 'runs' = 0: must be a whole number in [1, 1000000]"},
      {{"--slurm", "--shards", "2", "--shard", "0/2"}, "error: --shard: key 'shard' = 0/2: --slurm makes the shards itself"},
      {{"--slurm", "--shards", "9"}, "error: --shards: key 'shards' = 9: must be a whole number in [1, min(runs, 10000)]"},
      {{"--slurm", "--shards", "2", "--resume"}, "error: --resume: key 'resume' is given with --slurm"},
      {{"--slurm"}, "error: --shards: key 'shards' is missing"},
      {{"--shards", "2"}, "error: --shards: key 'shards' is given without --slurm"},
      {{"--slurm-arg", "--time=1"}, "error: --slurm-arg: key 'slurm_arg' is given without --slurm"},
      {{"--slurm", "--shards", "2", "--slurm-arg", "time=1"}, "error: --slurm-arg: key 'slurm_arg' = \"time=1\": must be one sbatch option"},
      {{"--resume", "--force"}, "error: --resume: key 'resume' is given with --force"}};
  for (const auto& [extra, want] : bad) {
    std::vector<std::string> a{"sweep", "short.yaml", "--grid", grid, "--runs", "8", "--quiet", "--out", "x"};
    a.insert(a.end(), extra.begin(), extra.end());
    if (extra[0] == "--runs") a.erase(a.begin() + 4, a.begin() + 6);  // (its --runs instead of 8)
    const RunResult b = runAmfce(s_, a, "PATH=/nonexistent");
    EXPECT_EQ(b.code, 2) << want;
    ASSERT_EQ(b.err_lines.size(), 1u) << b.err;
    EXPECT_NE(b.err.find(want), std::string::npos) << b.err;
    EXPECT_FALSE(fs::exists(s_.work / "x")) << want;
  }

  // sweep --slurm: the array's tasks are sweep shards; campaign status reads a sweep's shards.
  const RunResult sl = runAmfce(s_, {"sweep", "short.yaml", "--grid", grid, "--runs", "8", "--seed", "3", "--threads", "1",
                                     "--slurm", "--shards", "3", "--slurm-arg=--time=0:10:00", "--out", "camp"},
                                "PATH=/nonexistent");
  ASSERT_EQ(sl.code, 0) << sl.err;
  const std::string a = file("camp/campaign.sbatch"), mj = file("camp/merge.sbatch");
  for (const char* want : {"#SBATCH --array=0-2\n", "#SBATCH --time=0:10:00\n", " sweep ", " --grid controller.gamma=0.3,0.5 --runs 8 --seed 3 --threads 1 ",
                           " --resume --shard \"$i/3\" --out ", "sweep of 2 grid points"})
    EXPECT_NE(a.find(want), std::string::npos) << want << "\n" << a;
  for (const char* want : {" merge --force ", "/merged ", "/shard_0 ", "/shard_2\n"}) EXPECT_NE(mj.find(want), std::string::npos) << want << "\n" << mj;
  EXPECT_NE(file("camp/array.yaml").find("kind: sweep\npoints: 2\n"), std::string::npos);
  RunResult st = amfce({"campaign", "status", "camp"});
  EXPECT_EQ(st.code, 1);
  EXPECT_NE(st.out.find("3 shards of a sweep of 2 points: 0 finished, 0 running, 0 failed, 3 pending; not merged"), std::string::npos) << st.out;
  // The shards flown above, where the array's tasks put them: shard_1 stopped in point 1.
  for (int i = 0; i < 3; ++i) fs::copy(s_.work / ("s" + std::to_string(i)), s_.work / "camp" / ("shard_" + std::to_string(i)), fs::copy_options::recursive);
  fs::remove_all(s_.work / "camp" / "shard_1" / "point_1");
  fs::create_directories(s_.work / "camp" / "shard_1" / ".point_1.partial");
  {
    const std::vector<std::string> r = lines(file("s1/point_1/runs.records"));
    std::ofstream(s_.work / "camp" / "shard_1" / ".point_1.partial" / "runs.partial", std::ios::binary) << r[0] << "\n";
  }
  st = amfce({"campaign", "status", "camp"});
  EXPECT_EQ(st.code, 1);
  EXPECT_NE(st.out.find("shard_1  failed        4/6     stopped before the end: resubmit with  sbatch --array=1 "), std::string::npos) << st.out;
  EXPECT_NE(st.out.find("shard_0  finished      6/6"), std::string::npos) << st.out;
  fs::remove_all(s_.work / "camp" / "shard_1");
  fs::copy(s_.work / "s1", s_.work / "camp" / "shard_1", fs::copy_options::recursive);
  ASSERT_EQ(amfce({"merge", "--quiet", "camp/merged", "camp/shard_0", "camp/shard_1", "camp/shard_2"}).code, 0);
  st = amfce({"campaign", "status", "camp"});
  EXPECT_EQ(st.code, 0) << st.out;
  EXPECT_NE(st.out.find("3 shards of a sweep of 2 points: 3 finished, 0 running, 0 failed, 0 pending; merged into camp/merged"), std::string::npos) << st.out;
  EXPECT_EQ(file("camp/merged/sweep.csv"), file("single/sweep.csv"));
}
