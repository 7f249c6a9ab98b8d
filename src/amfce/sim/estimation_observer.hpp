// The estimation error per mission phase: the estimate the controller read against the truth
// at the same instant (before the period), as an observer of the control steps.
#pragma once

#include "amfce/sim/run_metrics.hpp"
#include "amfce/sim/step_observer.hpp"

namespace amfce {

class EstimationObserver final : public StepObserver {
 public:
  void begin(const Engine& engine) override;
  /// Never ends the run.
  bool observe(const StepRecord& s, RunEnd& end) override;
  /// The rms errors so far.
  EstimationMetrics result() const;

 private:
  struct Acc {
    long n = 0;
    double p2 = 0.0, v2 = 0.0, a2 = 0.0, w2 = 0.0;  // m^2, (m/s)^2, rad^2, (rad/s)^2
    void add(double p, double v, double a, double w);
    EstimationPhase result() const;
  };
  Acc overall_, free_flight_, cutting_, recovery_;
};

}  // namespace amfce
