#include "amfce/sim/detection_observer.hpp"

namespace amfce {

void DetectionObserver::begin(const Engine&) {
  m_ = DetectionMetrics{};
  truth_in_ = detected_ = false;
  t_true_contact_ = -1.0;
}

bool DetectionObserver::observe(const StepRecord& s, RunEnd&) {
  const CutState& cs = s.truth.cut;
  const double t = s.engine.time();
  const bool in = cs.phase == ContactPhase::InKerf;
  const bool det = s.detector.inContact();
  if (in && !truth_in_) {
    ++m_.true_contacts;
    // The entry happened within this period; the engine records its time.
    if (t_true_contact_ < 0.0) t_true_contact_ = cs.t_contact >= 0.0 ? cs.t_contact : t;
  }
  if (det && !detected_) {
    ++m_.contacts;
    const double t_det = s.detector.contactTime();
    if (!in) {
      ++m_.false_contacts;
    } else if (m_.contact_delay_s < 0.0 && t_true_contact_ >= 0.0) {
      m_.contact_delay_s = t_det - t_true_contact_;
    }
  }
  if (!det && detected_) {
    const double t_det = s.detector.releaseTime();
    if (in) {
      ++m_.false_releases;
    } else if (cs.branch_cut && m_.release_delay_s < 0.0 && cs.t_release >= 0.0) {
      m_.release_delay_s = t_det - cs.t_release;
    }
  }
  m_.missed_contact = m_.true_contacts > 0 && m_.contacts == 0;
  truth_in_ = in;
  detected_ = det;
  return false;
}

}  // namespace amfce
