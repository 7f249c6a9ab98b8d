// The contact detector's decisions against the plant's true contact state, as an observer of the
// control steps: the delays of the first contact and of the release, and the false decisions.
// Only this evaluation reads the truth; the mission and the controller read the detector.
#pragma once

#include "amfce/sim/run_metrics.hpp"
#include "amfce/sim/step_observer.hpp"

namespace amfce {

class DetectionObserver final : public StepObserver {
 public:
  void begin(const Engine& engine) override;
  /// Never ends the run.
  bool observe(const StepRecord& s, RunEnd& end) override;
  DetectionMetrics result() const { return m_; }

 private:
  DetectionMetrics m_{};
  bool truth_in_ = false, detected_ = false;
  double t_true_contact_ = -1.0;  // s, the first true kerf entry
};

}  // namespace amfce
