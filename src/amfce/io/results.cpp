#include "amfce/io/results.hpp"
#include "amfce/core/text.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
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

std::string CsvLog::text() const {
  std::string s;
  s.reserve(rows_.size() * kLogColumns * 10 + 1024);
  const auto& cols = logColumns();
  for (int i = 0; i < kLogColumns; ++i) {
    if (i) s += ',';
    s += cols[i];
  }
  s += '\n';
  for (const LogRow& r : rows_) {
    for (int i = 0; i < kLogColumns; ++i) {
      if (i) s += ',';
      appendNumber(s, r[i], kDigits);
    }
    s += '\n';
  }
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

std::string writeFileAtomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return "cannot create " + tmp + ": " + std::strerror(errno);
    f.write(text.data(), static_cast<std::streamsize>(text.size()));
    f.flush();
    if (!f) {
      std::remove(tmp.c_str());
      return "cannot write " + tmp;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    return "cannot rename into " + path + ": " + ec.message();
  }
  return "";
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

std::string writeResultSet(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files,
                           const std::string& created) {
  namespace fs = std::filesystem;
  std::vector<fs::path> written;
  for (const auto& [name, text] : files) {
    const fs::path path = fs::path(dir) / name;
    if (std::string e = writeFileAtomic(path.string(), text); !e.empty()) {
      std::error_code ec;
      for (const auto& f : written) fs::remove(f, ec);
      if (!created.empty()) fs::remove_all(created, ec);
      return e;
    }
    written.push_back(path);
  }
  return "";
}

OutputLock::~OutputLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the descriptor releases the flock
}

std::string OutputLock::acquire(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return "cannot open output directory '" + dir + "': " + std::strerror(errno);
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd);
    if (err == EWOULDBLOCK)
      return "output directory '" + dir + "' is being written by another amfce process (wait for it, or choose another --out)";
    return "cannot lock output directory '" + dir + "': " + std::strerror(err);
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
  return "";
}

std::string prepareOutputDir(const std::string& dir, bool force, OutputLock* lock) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path created;  // the top-most directory this call creates (removed again on failure)
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) return "output path '" + dir + "' exists and is not a directory";
    // Locked before the emptiness check: two writers starting together see it empty at once.
    if (lock != nullptr)
      if (std::string e = lock->acquire(dir); !e.empty()) return e;
    if (!force && !fs::is_empty(dir, ec))
      return "output directory '" + dir + "' is not empty (use --force to overwrite)";
  } else {
    // Only paths known not to exist (not those we cannot look at) count as ours to remove.
    for (fs::path p = fs::path(dir).lexically_normal();
         !p.empty() && fs::symlink_status(p, ec).type() == fs::file_type::not_found; p = p.parent_path()) {
      created = p;
      if (p == p.parent_path()) break;
    }
    fs::create_directories(dir, ec);
    if (ec) {
      const std::string reason = ec.message();
      if (!created.empty()) fs::remove_all(created, ec);  // a partly created chain
      return "cannot create output directory '" + dir + "': " + reason;
    }
    // Not removed on a refusal here: a writer that started at the same time may have made it.
    if (lock != nullptr)
      if (std::string e = lock->acquire(dir); !e.empty()) return e;
  }
  // Writable?
  const std::string probe = (fs::path(dir) / (".write-test." + std::to_string(::getpid()))).string();
  std::ofstream f(probe);
  if (!f) {
    if (!created.empty()) fs::remove_all(created, ec);  // leave nothing behind on a refusal
    return "output directory '" + dir + "' is not writable";
  }
  f.close();
  fs::remove(probe, ec);
  return "";
}

}  // namespace amfce
