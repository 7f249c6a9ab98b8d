// The log as an observer of the control steps: a row (sim/log_columns.hpp) to the sink every
// 1 / simulation.log_rate seconds, with the true lumped disturbance of the period.
#pragma once

#include "amfce/sim/log_columns.hpp"
#include "amfce/sim/step_observer.hpp"

namespace amfce {

class LogSink {
 public:
  virtual ~LogSink() = default;
  virtual void row(const LogRow& r) = 0;
};

/// The true lumped disturbance d of each channel over one control period (errata N4), in the
/// observers' units: M x_ddot = -G + T + d with x_ddot the finite difference of the Euler rates
/// (attitude channels, N m) or of the velocity in E (position channels, N) across the period, and
/// M, G, T of the controller's channel models.
void trueDisturbance(const StepRecord& s, ChannelVec& d);

class LogObserver final : public StepObserver {
 public:
  /// `log_rate` (Hz): rows per second of simulated time.
  explicit LogObserver(double log_rate) : period_(1.0 / log_rate) {}
  /// Rows from now on go to `sink` (null: no rows, and nothing computed for them).
  void setSink(LogSink* sink) { sink_ = sink; }
  LogSink* sink() const { return sink_; }

  void begin(const Engine& engine) override;
  /// Writes a row when one is due; never ends the run.
  bool observe(const StepRecord& s, RunEnd&) override {
    if (sink_ != nullptr && s.engine.time() + 1e-9 >= next_) writeRow(s);
    return false;
  }

 private:
  void writeRow(const StepRecord& s);

  LogSink* sink_ = nullptr;
  double period_;             // s
  double next_ = 0.0;         // s, time of the next row
  double branch_area_ = 0.0;  // m^2
  ChannelVec d_true_{};
  LogRow row_{};
};

}  // namespace amfce
