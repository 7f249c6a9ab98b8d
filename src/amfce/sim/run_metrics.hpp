// What a closed-loop run reports: how it ended and its tracking, cut and effort metrics.
#pragma once

#include <string>

namespace amfce {

enum class RunStatus { Completed, Crashed, Diverged, Failed };
const char* runStatusName(RunStatus s);

struct PhaseMetrics {
  double pos_rms_m = 0.0, pos_max_m = 0.0, att_rms_deg = 0.0, att_max_deg = 0.0;
  long samples = 0;
};

struct CutMetrics {
  bool completed = false;
  double t_contact_s = -1.0, t_release_s = -1.0, duration_s = 0.0;
  double max_roll_pitch_dev_deg = 0.0;  // from the attitude held just before contact
  double max_yaw_dev_deg = 0.0;         // from the yaw reference
  double max_pos_dev_m = 0.0;           // from the position reference
  double max_rotor_speed_ratio = 0.0;   // -, largest rotor speed over its own limit while cutting
};

/// Rms error of the estimate the controller read against the truth, over one phase.
struct EstimationPhase {
  double pos_rms_m = 0.0, vel_rms_mps = 0.0, att_rms_deg = 0.0, rate_rms_dps = 0.0;
  long samples = 0;
};
struct EstimationMetrics {
  EstimationPhase overall, free_flight, cutting, recovery;  // airborne phases, as PhaseMetrics
};

/// The contact detector against the truth (sim/detection_observer.hpp). Delays are -1 when the
/// event did not happen (written as null).
struct DetectionMetrics {
  double contact_delay_s = -1.0;  // the first detected contact after the first true kerf entry
  double release_delay_s = -1.0;  // the detected release after the true cut through (or break-off)
  int false_contacts = 0;         // contact decisions with the saw not in the kerf
  int false_releases = 0;         // release decisions with the saw still in the kerf
  int contacts = 0;               // contact decisions in all
  int true_contacts = 0;          // true kerf entries
  bool missed_contact = false;    // the saw entered a kerf and no contact was ever detected
};

struct RunMetrics {
  RunStatus status = RunStatus::Completed;
  std::string reason;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  PhaseMetrics overall, free_flight, cutting, recovery;
  CutMetrics cut;
  EstimationMetrics estimation;
  DetectionMetrics detection;
  double recovery_time_s = 0.0;      // after release, until |p - p_ref| stays within recovery_band_m
  bool recovered = false;            // cut through, and within the band when the recovery window closed
  double recovery_band_m = 0.0;      // max(2 cm, p99 of the free-flight |p - p_ref|); 0 before a recovery
  double saturation_fraction = 0.0;  // share of airborne control steps with allocation saturated
  double effort_rms = 0.0;           // rms of sum_k (w_k / w_max,k)^2 / 6 over the airborne steps
  double max_rotor_speed = 0.0;      // rad/s
  long control_steps = 0;
};

}  // namespace amfce
