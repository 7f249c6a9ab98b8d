// Sub-commands of the amfce front end, as plain functions taking already-parsed options
// (main.cpp parses the command line and fills the structs below).
//
// Option sets to wire (besides the setup options of `run`: --preset, --config (repeatable),
// --set (repeatable), --allow-unsafe-gains, which fill the SetupRequest):
//
//   amfce montecarlo [SCENARIO] --runs N [--threads T] [--seed S] [--controller NAME] [--out DIR]
//                    [--force] [--quiet] [--ranges FILE]... [--range KEY=VALUE]...
//     positional SCENARIO    -> req.scenario (default "cut")
//     --runs N               -> opt.runs (long long; required: 1..1000000)
//     --threads T            -> opt.threads (long long, 1..256); set opt.threads_given = count() > 0
//                               (default: the hardware thread count)
//     --seed S               -> opt.seed_text (std::string, validated here, default "0")
//     --controller NAME      -> opt.controller (default "ndo_nftsm")
//     --out DIR              -> opt.out; set opt.out_given = count() > 0
//                               (default results/montecarlo_SCENARIO_CONTROLLER)
//     --force                -> opt.force (flag)
//     --quiet                -> opt.quiet (flag: no progress line, no summary table)
//     --ranges FILE          -> opt.range_files (repeatable): YAML overriding the sampling ranges
//     --range KEY=VALUE      -> opt.range_sets (repeatable): one sampling range, e.g. wind_speed_max=0
//     --shard I/N            -> opt.shard: fly only the runs k with k % N == I (docs/campaigns.md)
//     --resume               -> opt.resume (flag): fly only the runs the campaign at --out lacks
//     --slurm, --shards N, --slurm-arg ARG -> opt.slurm, opt.shards (opt.shards_given), opt.slurm_args:
//                               write and submit a job array and its merge job instead of flying
//     Exit: 0 done, 130 interrupted by Ctrl-C (finished runs written), 2 bad input (nothing written).
//
//   amfce compare [SCENARIO] [--controllers a,b,...] [--seed S] [--out DIR] [--force] [--nominal]
//                 [--quiet] [--ranges FILE]... [--range KEY=VALUE]...
//     positional SCENARIO    -> req.scenario (default "cut")
//     --controllers LIST     -> opt.controllers (std::vector<std::string>; ->delimiter(',') or not:
//                               entries are split at commas here too; default: every controllerNames())
//     --seed S               -> opt.seed_text (default "0"): the truth, gust and noise are the draw of
//                               run 0 of `amfce montecarlo --seed S`, identical for every controller
//     --out DIR              -> opt.out; set opt.out_given = count() > 0 (default results/compare_SCENARIO)
//     --force                -> opt.force (flag)
//     --nominal              -> opt.nominal (flag: no sampled perturbation, wind or noise)
//     --quiet                -> opt.quiet (flag: no table on stdout)
//     --ranges / --range     -> as for montecarlo
//     Exit: 0 every controller completed, 1 one did not, 2 bad input (nothing written).
//
//   amfce render [SCENARIO] --out DIR [--engine native|mujoco] [--controller NAME] [--fps F]
//                [--width W] [--height H] [--from T0] [--to T1] [--no-video] [--strip FILE]
//                [--force] [--quiet]
//     positional SCENARIO    -> req.scenario (default "cut")
//     --out DIR              -> opt.out (required); set opt.out_given = count() > 0
//     --engine NAME          -> opt.engine ("native" default, "mujoco")
//     --fps, --width, --height, --from, --to (set opt.to_given), --no-video, --strip, --force, --quiet
//     Exit: 0 rendered, 1 the mission did not complete (its frames are written), 2 bad input
//     (nothing written), 3 rendering unavailable on this machine (one line naming what is missing).
//
//   amfce view DIR [--out FILE.html] [--max-rate HZ] [--quiet]
//     positional DIR         -> opt.dir (required): a run's directory, or one holding run directories
//     --out FILE             -> opt.out (default DIR/replay.html)
//     --max-rate HZ          -> opt.max_rate (log rows per second kept, default 100)
//     Exit: 0 written, 2 bad input (nothing written), 3 no MuJoCo in this build, 4 write failed.
//
//   amfce faults [SCENARIO] [--controller a,b,...] [--threads T] [--out DIR] [--force] [--quiet]
//     positional SCENARIO    -> req.scenario (default "cut")
//     --controller LIST      -> opt.controllers (also --controllers; comma-separated, repeatable;
//                               default: every controllerNames())
//     --threads T            -> opt.threads; opt.threads_given (default: the hardware thread count)
//     --out DIR              -> opt.out; opt.out_given (default results/faults_SCENARIO)
//     --force, --quiet       -> as for compare
//     Exit: 0 table written (whatever the runs' outcomes), 2 bad input (nothing written).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "amfce/io/campaign_io.hpp"
#include "amfce/io/results.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/montecarlo.hpp"

namespace amfce {

struct MonteCarloOptions {
  long long runs = 0;
  long long threads = 0;
  bool threads_given = false;
  std::string seed_text = "0";
  std::string controller = "ndo_nftsm";
  std::string engine = "native";
  std::string out;
  bool out_given = false;
  bool force = false;
  bool quiet = false;
  std::vector<std::string> range_files;
  std::vector<std::string> range_sets;
  std::string shard;    // --shard I/N: run only the indices k with k % N == I
  bool resume = false;  // --resume: fly only the runs the campaign at --out lacks
  bool slurm = false;   // --slurm: write (and submit) a Slurm job array instead of flying
  long long shards = 0;  // --shards N of --slurm
  bool shards_given = false;
  std::vector<std::string> slurm_args;  // --slurm-arg ARG: #SBATCH lines of both jobs
};

/// `amfce montecarlo --slurm --shards N`: writes campaign.sbatch (a job array, one task per shard
/// into DIR/shard_I, its log DIR/logs/shard_I.log) and merge.sbatch (into DIR/merged), and
/// submits them with sbatch when it is on PATH (the merge afterok the array); prints the job ids.
/// `s` is the resolved setup, `ranges` the resolved ranges (checked by the caller).
/// `sweep` (when given): a sweep's shards instead, each array task `amfce sweep ... --shard I/N`.
struct SlurmSweep {
  std::vector<std::string> grid;  // the --grid options
  long points = 0;
};
int submitSlurmCampaign(const SetupRequest& req, const MonteCarloOptions& opt, const Setup& s,
                        const SlurmSweep* sweep = nullptr);

/// `amfce montecarlo`: writes runs.csv (one row per run, run-index order), summary.json,
/// config.yaml (the nominal configuration) and ranges.yaml; prints a summary table.
int cmdMonteCarlo(SetupRequest& req, MonteCarloOptions& opt);

/// A campaign directory as read back: campaign.yaml, config.yaml, ranges.yaml and runs.records.
struct CampaignDir {
  std::string dir;
  CampaignInfo info;
  std::string config_text, ranges_text;
  std::vector<RunRow> rows;  // in file order
};
/// Reads `dir` (what `option` gave); empty on success, else the one-line error naming the file
/// and what is wrong. `need_records`: runs.records must be there and read back whole.
std::string readCampaignDir(const std::string& dir, const std::string& option, bool need_records, CampaignDir& out);
/// This machine's host name (campaign.yaml's informational `host`).
std::string hostName();

/// `amfce sweep SCENARIO --grid KEY=V1,V2,... [--grid ...] --runs N`: a campaign at every grid
/// point (the cartesian product, last key fastest) into DIR/point_J, then DIR/sweep.csv and
/// sweep.md: per point its values, success rate with its 95 % Wilson interval, p50/p95 of the
/// cut's roll/pitch deviation and of the recovery time; DIR/sweep.yaml says which sweep it is.
/// --shard I/N: every point's campaign sharded I/N (no table: `amfce merge` of the N shards
/// writes it); --slurm --shards N: a job array of the N shards and their merge job.
int cmdSweep(SetupRequest& req, MonteCarloOptions& opt, const std::vector<std::string>& grid);

/// `amfce merge OUT DIR...`: the shards of one campaign (or of one sweep) into the result one
/// process gives.
struct MergeOptions {
  std::string out;
  std::vector<std::string> dirs;
  bool force = false;
  bool quiet = false;
};
int cmdMerge(MergeOptions& opt);

/// The shards of one campaign checked for a merge (its first pass): every shard once, of one
/// campaign, each with exactly its own runs in run-index order (each record's checksum and run
/// index read one line at a time; the rows are not kept).
struct MergePlan {
  CampaignInfo info;                // the campaign's (its first directory's)
  std::vector<CampaignDir> shards;  // shard I at [I], without rows
  int threads = 1;                  // the shards' largest
  double wall_time_s = 0.0;         // the shards' added
};
/// Empty on success, else the one-line error.
std::string planMerge(const std::vector<std::string>& dirs, MergePlan& plan);
/// The merged campaign into `out` (its second pass): run k is the next record of shard k % N, so
/// the rows are written as they are read and only the summary's few columns are kept. Prints the
/// error and returns the exit code (0, 2 bad input, kExitWriteFailed); nothing is published on a
/// failure. `summary` (when given) receives the merged campaign's summary.
int writeMerge(const MergePlan& plan, const std::string& out, bool force, MonteCarloSummary* summary = nullptr);
/// `amfce merge OUT DIR...` of the shards of a sweep (DIR holds sweep.yaml): every point's
/// campaign merged into OUT/point_J, then OUT/sweep.csv and sweep.md as one process writes them.
int mergeSweep(MergeOptions& opt);

/// `amfce campaign status DIR`: the shards under DIR (or DIR itself), finished, running, failed.
int cmdCampaignStatus(const std::string& dir);

/// `amfce run --from-campaign DIR --index K`: flies run K of the campaign with its draw and
/// writes the full log; row.csv holds the run's runs.csv line, checked against DIR's.
struct FromCampaignOptions {
  std::string dir;
  long long index = -1;
  bool index_given = false;
  std::string out;
  bool out_given = false;
  bool force = false;
  bool quiet = false;
  std::vector<std::string> conflicting;  // options given that the campaign fixes
};
int cmdRunFromCampaign(FromCampaignOptions& opt);

struct CompareOptions {
  std::vector<std::string> controllers;
  std::string engine = "native";
  std::string seed_text = "0";
  std::string out;
  bool out_given = false;
  bool force = false;
  bool nominal = false;
  bool quiet = false;
  bool logs = false;  // also each controller's log.csv and metrics.json, for `amfce view`
  std::vector<std::string> range_files;
  std::vector<std::string> range_sets;
};

/// `amfce compare`: every controller on the identical truth, gust and noise; writes
/// compare.csv, compare.md and config.yaml; prints the table.
int cmdCompare(SetupRequest& req, CompareOptions& opt);

struct RenderOptions {
  std::string engine = "native";
  std::string controller = "ndo_nftsm";
  std::string out;
  bool out_given = false;
  double fps = 30.0;
  int width = 960, height = 540;  // px: 1280x720 costs 1.6 times the CPU per frame (docs/engines.md)
  double from = 0.0, to = 0.0;
  bool to_given = false;
  bool no_video = false;
  std::string strip;  // PNG of four frames: approach, contact (saw close-up), cutting (close-up), release
  std::string camera = "vehicle";  // the frames' view: vehicle | saw (a close-up of the saw)
  bool force = false;
  bool quiet = false;
};

struct FaultsOptions {
  std::vector<std::string> controllers;
  std::string engine = "native";
  long long threads = 0;
  bool threads_given = false;
  std::string out;
  bool out_given = false;
  bool force = false;
  bool quiet = false;
};

/// `amfce render`: flies the mission with the chosen engine and renders it offscreen into
/// DIR/frames/frame_NNNNN.png, DIR/frames.csv (frame index, time, phase) and DIR/video.mp4.
int cmdRender(SetupRequest& req, RenderOptions& opt);

struct ViewOptions {
  std::string dir;          // a run's directory, or a directory of run directories
  std::string out;          // the page; empty: DIR/replay.html
  double max_rate = 100.0;  // Hz, log rows per second kept in the page
  bool quiet = false;
};

/// `amfce view DIR`: DIR/replay.html, the interactive replay of the run in DIR or of the runs in
/// its directories (docs/replay.md). Exit 0 written, 2 bad input (nothing written), 3 no MuJoCo
/// in this build, 4 the page could not be written.
int cmdView(const ViewOptions& opt);

/// `amfce faults`: each fault of the catalogue (sim/fault_table.hpp) at a few severities for
/// each controller; writes faults.csv, faults.md and config.yaml; prints the table.
int cmdFaults(SetupRequest& req, FaultsOptions& opt);

// Shared by the two commands (defined in cmd_montecarlo.cpp).
namespace cmd_detail {
/// The whole of the regular file `p` into `text`; false if it is missing, not a regular file or
/// cannot be read (then `text` is unspecified).
bool readTextFile(const std::filesystem::path& p, std::string& text);
/// --seed: a whole number in [0, 2^64 - 1]; returns the one-line error, empty on success.
std::string parseSeed(const std::string& text, std::uint64_t& seed);
/// A list of controllers given with `option` (entries may themselves hold comma-separated
/// names; spaces trimmed) into `names`, every controller when none is given; each must be
/// known (for `cfg`) and named once. Returns the one-line error, empty on success.
std::string parseControllerList(const std::vector<std::string>& given, const std::string& option, const Config& cfg,
                                std::vector<std::string>& names);
/// --controller of a command that flies one (`command`: run, montecarlo, render): the one-line
/// error for a list or an unknown name, empty when `name` is a controller.
std::string checkOneController(const std::string& name, const std::string& command);
}  // namespace cmd_detail

namespace cmd_detail {
/// The options of a campaign (montecarlo, and sweep for each of its points) that need no setup:
/// --runs, --shard (into `shard`/`shards`), --threads (the hardware's count when not given),
/// --seed, --ranges/--range, --engine, --controller (for `command`) and the combinations of
/// --slurm, --shards, --slurm-arg, --shard and --resume. The one-line errors, empty when fine.
std::vector<std::string> checkCampaignOptions(const MonteCarloOptions& opt, const std::string& command, long& shard,
                                              long& shards, long long& threads, std::uint64_t& seed,
                                              MonteCarloRanges& ranges);
}  // namespace cmd_detail

/// Prints the one-line errors to stderr (the first 50, then how many more) and returns the exit
/// code of bad input, 2.
int printErrors(const std::vector<std::string>& errors);

/// A progress line on stderr with the time left, for commands that fly many missions or draw many
/// frames: rewritten in place ('\r') on a terminal, one line per tenth of the work otherwise (a
/// log file or a batch job). Nothing when `quiet`. Not thread-safe: call from one thread at a time.
///   cut/ndo_nftsm: 120/1000 runs (12.0 %), 118 succeeded, 6.1 s, ETA 45 s
class ProgressLine {
 public:
  ProgressLine(std::string label, std::string unit, bool quiet);
  /// `done` of `total` finished; `extra` follows the percentage (e.g. ", 118 succeeded");
  /// `elapsed_s` < 0: the time since construction.
  void update(long done, long total, const std::string& extra = "", double elapsed_s = -1.0);
  /// Ends a terminal's line (a newline after the last '\r' update).
  void finish();

 private:
  std::string label_, unit_;
  bool quiet_ = false, tty_ = false, open_ = false;
  long last_decile_ = -1;
  double t0_ = 0.0;  // s, steady clock at construction
};

/// Exit code of a command whose results could not be written (disk full, permissions, a removed
/// directory): the OS error is in its one line; nothing of the new set was published.
inline constexpr int kExitWriteFailed = 4;
/// Prints "error: --out: REASON" and returns kExitWriteFailed for an I/O failure, 2 for an entry
/// in the way of the result set.
int printWriteError(const std::string& reason, bool io_error);


}  // namespace amfce
