#include "amfce/io/results.hpp"
#include "amfce/core/text.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace amfce {
namespace {

// metrics.json and log.csv: the shortest form with at most 9 significant digits (small, stable
// files; a float's worth of precision is all a logged quantity carries).
constexpr int kDigits = 9;
std::string jnum(double x) { return jsonNumber(x, kDigits); }
// A number for what happened, `null` for what did not.
std::string jnumIf(bool happened, double x) { return happened ? jnum(x) : std::string("null"); }

// A phase, an event or a time that did not happen is `null`, never a number (docs/log.md).
std::string phaseJson(const PhaseMetrics& p, const std::string& ind) {
  if (p.samples == 0) return "null";
  return "{\n" + ind + "  \"pos_rms_m\": " + jnum(p.pos_rms_m) + ",\n" + ind + "  \"pos_max_m\": " + jnum(p.pos_max_m) +
         ",\n" + ind + "  \"att_rms_deg\": " + jnum(p.att_rms_deg) + ",\n" + ind + "  \"att_max_deg\": " +
         jnum(p.att_max_deg) + ",\n" + ind + "  \"samples\": " + std::to_string(p.samples) + "\n" + ind + "}";
}

std::string estimationJson(const EstimationPhase& p, const std::string& ind) {
  if (p.samples == 0) return "null";
  return "{\n" + ind + "  \"pos_rms_m\": " + jnum(p.pos_rms_m) + ",\n" + ind + "  \"vel_rms_mps\": " +
         jnum(p.vel_rms_mps) + ",\n" + ind + "  \"att_rms_deg\": " + jnum(p.att_rms_deg) + ",\n" + ind +
         "  \"rate_rms_dps\": " + jnum(p.rate_rms_dps) + ",\n" + ind + "  \"samples\": " +
         std::to_string(p.samples) + "\n" + ind + "}";
}

}  // namespace

namespace {

void appendLogHeader(std::string& s) {
  const auto& cols = logColumns();
  for (int i = 0; i < kLogColumns; ++i) {
    if (i) s += ',';
    s += cols[i];
  }
  s += '\n';
}

void appendLogRow(std::string& s, const LogRow& r) {
  for (int i = 0; i < kLogColumns; ++i) {
    if (i) s += ',';
    appendNumber(s, r[i], kDigits);
  }
  s += '\n';
}

}  // namespace

std::string CsvLog::text() const {
  std::string s;
  s.reserve(rows_.size() * kLogColumns * 10 + 1024);
  appendLogHeader(s);
  for (const LogRow& r : rows_) appendLogRow(s, r);
  return s;
}

std::string provenanceJson(const Provenance& p) {
  return "{\"version\": " + jsonString(p.version) + ", \"commit\": " + jsonString(p.commit) +
         ", \"build_type\": " + jsonString(p.build_type) + "}";
}

std::string metricsJson(const RunInfo& info, const RunMetrics& m) {
  std::string s = "{\n";
  s += "  \"amfce\": " + provenanceJson(info.made_by) + ",\n";
  s += "  \"scenario\": " + jsonString(info.scenario) + ",\n";
  s += "  \"controller\": " + jsonString(info.controller) + ",\n";
  s += "  \"preset\": " + jsonString(info.preset) + ",\n";
  s += "  \"engine\": " + jsonString(info.engine) + ",\n";
  s += "  \"seed\": " + std::to_string(info.seed) + ",\n";
  s += "  \"sensing\": " + jsonString(info.sensing) + ",\n";
  s += "  \"status\": " + jsonString(runStatusName(m.status)) + ",\n";
  s += "  \"reason\": " + jsonString(m.reason) + ",\n";
  s += "  \"sim_time_s\": " + jnum(m.sim_time_s) + ",\n";
  s += "  \"wall_time_s\": " + jnum(m.wall_time_s) + ",\n";
  s += "  \"pos_rms_m\": " + jnum(m.overall.pos_rms_m) + ",\n";
  s += "  \"pos_max_m\": " + jnum(m.overall.pos_max_m) + ",\n";
  s += "  \"att_rms_deg\": " + jnum(m.overall.att_rms_deg) + ",\n";
  s += "  \"att_max_deg\": " + jnum(m.overall.att_max_deg) + ",\n";
  s += "  \"phases\": {\n";
  s += "    \"free_flight\": " + phaseJson(m.free_flight, "    ") + ",\n";
  s += "    \"cutting\": " + phaseJson(m.cutting, "    ") + ",\n";
  s += "    \"recovery\": " + phaseJson(m.recovery, "    ") + "\n";
  s += "  },\n";
  // The cut: its times and deviations only when the saw met the branch, the release and duration
  // only when it was cut through.
  const bool met = m.cut.t_contact_s >= 0.0, through = m.cut.completed && m.cut.t_release_s >= 0.0;
  s += "  \"cut\": {\n";
  s += "    \"completed\": " + std::string(m.cut.completed ? "true" : "false") + ",\n";
  s += "    \"t_contact_s\": " + jnumIf(met, m.cut.t_contact_s) + ",\n";
  s += "    \"t_release_s\": " + jnumIf(through, m.cut.t_release_s) + ",\n";
  s += "    \"duration_s\": " + jnumIf(through, m.cut.duration_s) + ",\n";
  s += "    \"max_roll_pitch_dev_deg\": " + jnumIf(met, m.cut.max_roll_pitch_dev_deg) + ",\n";
  s += "    \"max_yaw_dev_deg\": " + jnumIf(met, m.cut.max_yaw_dev_deg) + ",\n";
  s += "    \"max_pos_dev_m\": " + jnumIf(met, m.cut.max_pos_dev_m) + ",\n";
  s += "    \"max_rotor_speed_ratio\": " + jnumIf(met, m.cut.max_rotor_speed_ratio) + "\n";
  s += "  },\n";
  // The estimate the controller read against the truth (all zero with ideal sensing).
  s += "  \"estimation\": {\n";
  s += "    \"overall\": " + estimationJson(m.estimation.overall, "    ") + ",\n";
  s += "    \"free_flight\": " + estimationJson(m.estimation.free_flight, "    ") + ",\n";
  s += "    \"cutting\": " + estimationJson(m.estimation.cutting, "    ") + ",\n";
  s += "    \"recovery\": " + estimationJson(m.estimation.recovery, "    ") + "\n";
  s += "  },\n";
  // The contact detector against the truth (delays null when the event did not happen).
  const DetectionMetrics& d = m.detection;
  s += "  \"detection\": {\n";
  s += "    \"contact_delay_s\": " + jnumIf(d.contact_delay_s >= 0.0, d.contact_delay_s) + ",\n";
  s += "    \"release_delay_s\": " + jnumIf(d.release_delay_s >= 0.0, d.release_delay_s) + ",\n";
  s += "    \"false_contacts\": " + std::to_string(d.false_contacts) + ",\n";
  s += "    \"false_releases\": " + std::to_string(d.false_releases) + ",\n";
  s += "    \"contacts\": " + std::to_string(d.contacts) + ",\n";
  s += "    \"true_contacts\": " + std::to_string(d.true_contacts) + ",\n";
  s += "    \"missed_contact\": " + std::string(d.missed_contact ? "true" : "false") + "\n";
  s += "  },\n";
  // Recovery: a time only when the vehicle was back within the band when the window closed.
  const char* why = m.recovered ? "" : !through ? "no cut through" : "not within the band when the recovery window closed";
  s += "  \"recovery_time_s\": " + jnumIf(m.recovered, m.recovery_time_s) + ",\n";
  s += "  \"recovery_note\": " + jsonString(why) + ",\n";
  s += "  \"recovery_band_m\": " + jnumIf(through, m.recovery_band_m) + ",\n";
  s += "  \"saturation_fraction\": " + jnum(m.saturation_fraction) + ",\n";
  s += "  \"effort_rms\": " + jnum(m.effort_rms) + ",\n";
  s += "  \"max_rotor_speed\": " + jnum(m.max_rotor_speed) + ",\n";
  s += "  \"control_steps\": " + std::to_string(m.control_steps) + "\n";
  s += "}\n";
  return s;
}

std::string firstMissingDir(const std::string& dir) {
  namespace fs = std::filesystem;
  fs::path created;
  std::error_code ec;
  for (fs::path p = fs::path(dir).lexically_normal();
       !p.empty() && fs::symlink_status(p, ec).type() == fs::file_type::not_found; p = p.parent_path()) {
    created = p;
    if (p == p.parent_path()) break;
  }
  return created.string();
}

namespace {

namespace fs = std::filesystem;

std::string osError(const std::string& what, const std::string& path, int err) {
  return what + " " + path + ": " + std::strerror(err);
}

/// Writes all `size` bytes (retrying short writes and EINTR); 0, or the errno of the failure.
int writeAll(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return 0;
}

/// Writes and fsyncs one file (POSIX calls, so that a full disk reports its errno).
std::string writeSynced(const fs::path& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return osError("cannot create", path.string(), errno);
  if (const int err = writeAll(fd, text.data(), text.size()); err != 0) {
    ::close(fd);
    return osError("cannot write", path.string(), err);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    return osError("cannot write", path.string(), err);
  }
  if (::close(fd) != 0) return osError("cannot write", path.string(), errno);
  return "";
}

std::string syncDir(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return osError("cannot open", dir.string(), errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  return rc == 0 ? "" : osError("cannot sync", dir.string(), err);
}

/// lstat() of both names gives one file (device and inode): a hard link of it.
bool sameFile(const fs::path& a, const fs::path& b) {
  struct stat x {}, y {};
  return ::lstat(a.c_str(), &x) == 0 && ::lstat(b.c_str(), &y) == 0 && x.st_ino == y.st_ino && x.st_dev == y.st_dev;
}

/// Clears a set's staging directory. Entries provably the program's own go: regular files named
/// in `names` (the new set's, or the earlier set's after an exchange) and hard links of files
/// that are also in `dir` under the same name (carried there). With `carry` (the live writer,
/// after its exchange), every other entry (a directory of the earlier set, a file made in it after
/// the links were taken) moves into `dir` when its name is free there. Whatever is left, nothing
/// being deleted that is not provably ours, keeps the staging directory, renamed to
/// NAME.leftover.SUFFIX beside `dir`.
void clearStaging(const fs::path& staging, const fs::path& dir, const std::vector<std::string>& names, bool carry) {
  std::error_code ec;
  bool kept = false;
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(staging, ec)) entries.push_back(e.path());
  if (ec) kept = true;  // could not list it all: do not remove it
  for (const fs::path& e : entries) {
    const std::string n = e.filename().string();
    const auto type = fs::symlink_status(e, ec).type();
    const bool named = type == fs::file_type::regular && std::find(names.begin(), names.end(), n) != names.end();
    if (named || (type == fs::file_type::regular && sameFile(e, dir / n))) {
      if (::unlink(e.c_str()) != 0) kept = true;
      continue;
    }
    if (carry && ::renameat2(AT_FDCWD, e.c_str(), AT_FDCWD, (dir / n).c_str(), RENAME_NOREPLACE) == 0) continue;
    kept = true;
  }
  if (!kept && ::rmdir(staging.c_str()) == 0) return;
  const std::string suffix = staging.filename().string().substr(staging.filename().string().rfind('.') + 1);
  const fs::path to = dir.parent_path() / (dir.filename().string() + ".leftover." + suffix);
  ::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE);
}

/// A staging directory of `dir`'s sets: .NAME.new.XXXXXX (mkdtemp's six characters).
bool isStaging(const fs::directory_entry& e, const std::string& prefix) {
  const std::string n = e.path().filename().string();
  std::error_code ec;
  return n.size() == prefix.size() + 6 && n.rfind(prefix, 0) == 0 &&
         e.symlink_status(ec).type() == fs::file_type::directory;
}

/// Makes a fresh staging directory beside `dir`; its path, or empty with errno set.
fs::path makeStaging(const fs::path& dir) {
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  std::string tmpl = (parent / ("." + dir.filename().string() + ".new.XXXXXX")).string();
  if (::mkdtemp(tmpl.data()) == nullptr) return {};
  return tmpl;
}

/// `dir` as a path with a file name (no trailing slash, "." resolved against the parent).
fs::path normalised(const std::string& dir) {
  fs::path p = fs::path(dir).lexically_normal();
  if (p.has_filename()) return p;
  return p.parent_path();
}

}  // namespace

void removeCreatedIfEmpty(const std::string& dir, const std::string& created) {
  if (created.empty()) return;
  std::error_code ec;
  const fs::path top = fs::path(created).lexically_normal();
  const fs::path d = normalised(dir);
  for (fs::path p = d; !p.empty(); p = p.parent_path()) {
    const auto type = fs::symlink_status(p, ec).type();
    if (type != fs::file_type::not_found) {
      if (type != fs::file_type::directory || !fs::is_empty(p, ec)) return;
      fs::remove(p, ec);  // an empty directory only
    }
    if (p == top || p == p.parent_path()) return;
  }
}

std::string StagedResultSet::begin(const std::string& dir_text, const std::string& created,
                                   const std::vector<std::string>& names, bool* io_error, OutputLock* lock) {
  abort();
  std::error_code ec;
  if (io_error != nullptr) *io_error = false;
  const fs::path dir = normalised(dir_text);
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  // An entry of the earlier set in the way (a directory where the set has a file) is not removed.
  if (fs::is_directory(dir, ec)) {
    for (const auto& n : names) {
      const auto t = fs::symlink_status(dir / n, ec).type();
      if (t != fs::file_type::not_found && t != fs::file_type::regular)
        return (dir / n).string() + " is in the way of the result file of that name (not a file); remove it or choose another --out";
    }
  }
  // Staging directories of writers killed before they finished (the caller holds the lock).
  const std::string prefix = "." + dir.filename().string() + ".new.";
  for (const auto& e : fs::directory_iterator(parent, ec))
    if (isStaging(e, prefix)) clearStaging(e.path(), dir, names, false);
  const fs::path staging = makeStaging(dir);
  if (staging.empty()) {
    if (io_error != nullptr) *io_error = true;
    const std::string e = osError("cannot create", (parent / (prefix + "XXXXXX")).string(), errno);
    if (lock != nullptr) lock->release();
    removeCreatedIfEmpty(dir_text, created);
    return e;
  }
  dir_ = dir_text;
  created_ = created;
  staging_ = staging.string();
  names_ = names;
  lock_ = lock;
  return "";
}

std::string StagedResultSet::path(const std::string& name) const { return (fs::path(staging_) / name).string(); }

void StagedResultSet::abort() {
  if (staging_.empty()) return;
  const fs::path dir = normalised(dir_);
  clearStaging(staging_, dir, names_, false);  // the new files and the links to kept ones
  if (lock_ != nullptr) lock_->release();    // its file, so that the chain we made can go
  removeCreatedIfEmpty(dir_, created_);
  staging_.clear();
}

std::string StagedResultSet::publish(const std::vector<std::pair<std::string, std::string>>& files, bool* io_error) {
  std::error_code ec;
  if (io_error != nullptr) *io_error = false;
  if (staging_.empty()) return "no result set begun";
  auto fail = [&](const std::string& e) {
    if (io_error != nullptr) *io_error = true;
    abort();
    return e;
  };
  const fs::path dir = normalised(dir_), staging = staging_;
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  for (const auto& [file, text] : files)
    if (std::string e = writeSynced(staging / file, text); !e.empty()) return fail(e);
  // Carried over: the earlier directory's other files, as hard links (their data stays put).
  const bool have_dir = fs::is_directory(dir, ec);
  if (have_dir) {
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string n = e.path().filename().string();
      if (std::find(names_.begin(), names_.end(), n) != names_.end()) continue;
      if (e.symlink_status(ec).type() == fs::file_type::directory) continue;  // moved after the exchange
      if (::link(e.path().c_str(), (staging / n).c_str()) != 0) return fail(osError("cannot keep", e.path().string(), errno));
    }
    if (ec) return fail("cannot list " + dir.string() + ": " + ec.message());
  }
  if (std::string e = syncDir(staging); !e.empty()) return fail(e);

  // Into place: one rename. Over a missing or empty directory plainly; over an earlier set by
  // exchanging the two, after which the staging name holds the earlier set.
  const bool exchange = have_dir && !fs::is_empty(dir, ec);
  if (!exchange) {
    if (::rename(staging.c_str(), dir.c_str()) != 0) return fail(osError("cannot publish into", dir.string(), errno));
  } else {
    if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) != 0)
      return fail(osError("cannot publish into", dir.string(), errno));
    // The earlier set (now at the staging name): its result files away, its directories and any
    // file made in it after the links were taken into the new set.
    clearStaging(staging, dir, names_, true);
  }
  staging_.clear();
  (void)syncDir(parent);  // the rename made durable; the set is complete either way
  return "";
}

std::string writeResultSet(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files,
                           const std::string& created, bool* io_error, OutputLock* lock) {
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(f.first);
  StagedResultSet set;
  if (std::string e = set.begin(dir, created, names, io_error, lock); !e.empty()) return e;
  return set.publish(files, io_error);
}

CsvFileLog::~CsvFileLog() {
  if (fd_ >= 0) ::close(fd_);
}

std::string CsvFileLog::open(const std::string& path) {
  path_ = path;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) return osError("cannot create", path, errno);
  constexpr std::size_t kBuffer = std::size_t{1} << 20;  // bytes
  buf_.reserve(kBuffer + 64 * 1024);  // a row is under 2 kB: no reallocation while rows come
  appendLogHeader(buf_);
  return "";
}

void CsvFileLog::flush() {
  if (error_ == 0) error_ = writeAll(fd_, buf_.data(), buf_.size());
  buf_.clear();
}

void CsvFileLog::row(const LogRow& r) {
  if (fd_ < 0 || error_ != 0) return;
  appendLogRow(buf_, r);
  ++rows_;
  if (buf_.size() >= (std::size_t{1} << 20)) flush();
}

std::string CsvFileLog::close() {
  if (fd_ < 0) return error_ != 0 ? osError("cannot write", path_, error_) : "";
  flush();
  if (error_ == 0 && ::fsync(fd_) != 0) error_ = errno;
  if (::close(fd_) != 0 && error_ == 0) error_ = errno;
  fd_ = -1;
  return error_ != 0 ? osError("cannot write", path_, error_) : "";
}

OutputLock::~OutputLock() { release(); }

void OutputLock::release() {
  if (fd_ < 0) return;
  // Unlinked while still held, so the next writer creates a fresh one (acquire checks that the
  // file it locked is still the one at the path). Only the holder unlinks.
  ::unlink(path_.c_str());
  ::close(fd_);  // closing the descriptor releases the flock
  fd_ = -1;
  path_.clear();
}

std::string OutputLock::acquire(const std::string& dir) {
  const fs::path d = normalised(dir);
  const fs::path lock_path = (d.has_parent_path() ? d.parent_path() : fs::path(".")) / ("." + d.filename().string() + ".lock");
  release();
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) return "cannot lock output directory '" + dir + "': " + osError("cannot open", lock_path.string(), errno);
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      ::close(fd);
      if (err == EWOULDBLOCK)
        return "output directory '" + dir + "' is being written by another amfce process (wait for it, or choose another --out)";
      return "cannot lock output directory '" + dir + "': " + std::strerror(err);
    }
    // The holder before us may have unlinked the file between our open and our flock: then the
    // lock is on a file nobody else will see; try again with the one at the path.
    struct stat held {}, at_path {};
    if (::fstat(fd, &held) == 0 && ::stat(lock_path.c_str(), &at_path) == 0 && held.st_ino == at_path.st_ino &&
        held.st_dev == at_path.st_dev) {
      fd_ = fd;
      path_ = lock_path.string();
      return "";
    }
    ::close(fd);
  }
  return "cannot lock output directory '" + dir + "': its lock file keeps being replaced";
}

std::string prepareOutputDir(const std::string& dir, bool force, OutputLock* lock) {
  std::error_code ec;
  const fs::path d = normalised(dir);
  const std::string leaf = d.filename().string();
  if (leaf.empty() || leaf == "." || leaf == "..")
    return "output path '" + dir + "' must name a directory of its own (not '.' or '..')";
  if (fs::symlink_status(d, ec).type() == fs::file_type::symlink)
    return "output path '" + dir + "' is a symbolic link: give the directory it points to (a set replaces its directory)";
  const fs::path parent = d.has_parent_path() ? d.parent_path() : fs::path(".");
  if (fs::exists(d, ec) && !fs::is_directory(d, ec)) return "output path '" + dir + "' exists and is not a directory";
  // The parents only: the directory itself appears when its set is published (writeResultSet).
  // The top-most one this call creates is removed again on a refusal.
  const fs::path created = firstMissingDir(parent.string());
  fs::create_directories(parent, ec);
  if (ec) {
    const std::string reason = ec.message();
    if (!created.empty()) removeCreatedIfEmpty(parent.string(), created.string());  // a partly created chain
    return "cannot create output directory '" + dir + "': " + reason;
  }
  // Locked before the emptiness check: two writers starting together see it empty at once.
  if (lock != nullptr)
    if (std::string e = lock->acquire(dir); !e.empty()) return e;
  auto refuse = [&](const std::string& e) {
    if (lock != nullptr) lock->release();
    if (!created.empty()) removeCreatedIfEmpty(parent.string(), created.string());  // nothing left on a refusal
    return e;
  };
  if (!force && fs::is_directory(d, ec) && !fs::is_empty(d, ec))
    return refuse("output directory '" + dir + "' is not empty (use --force to overwrite)");
  // Writable? (where the set is staged, beside the directory; a probe left by a kill is a stale
  // staging directory, which the next writer clears)
  const fs::path probe = makeStaging(d);
  if (probe.empty())
    return refuse("output directory '" + dir + "' is not writable: " +
                  osError("cannot create", (parent / ("." + leaf + ".new.XXXXXX")).string(), errno));
  ::rmdir(probe.c_str());
  return "";
}

std::string writeFileAtomic(const std::string& path, const std::string& text) {
  // Written and synced under a temporary name, renamed, and the directory synced: after a crash
  // (or a power loss) the path holds the old text or the whole new one.
  const fs::path target(path);
  const fs::path tmp = path + ".tmp." + std::to_string(::getpid());
  std::remove(tmp.c_str());  // a leftover of a crashed process that had this pid
  if (std::string e = writeSynced(tmp, text); !e.empty()) {
    std::remove(tmp.c_str());
    return e;
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    return "cannot rename into " + path + ": " + ec.message();
  }
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  return syncDir(dir);
}

}  // namespace amfce
