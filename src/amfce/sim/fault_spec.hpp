// Faults in flight: what a scenario's `faults:` section schedules (docs/scenarios.md). Each fault
// has a type, a trigger (an absolute time, or a time after the saw's first contact: the cut's
// time depends on the controller), a duration where it makes sense and its severity fields.
// The schedule is run by FaultInjector (sim/faults.hpp) in each Simulation::step.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "amfce/core/math.hpp"

namespace amfce {

enum class FaultType : std::uint8_t {
  RotorLoss,      // loss of effectiveness of one rotor (thrust and drag torque x (1 - loss))
  RotorStuck,     // one rotor's speed forced to 0
  SawJam,         // cutting force x scale for a short time
  BranchBreak,    // the branch breaks off before the cut is through
  ContactLoss,    // the blade is out of the kerf for a while (the branch swings away)
  Gust,           // 1-cos gust (the Monte Carlo gust model)
  SensorNoise,    // white noise on the estimate of position, attitude, rates
  SensorBias,     // constant offsets on the estimate
  EstimateDelay,  // the estimate lags the truth by a fixed time
  DroppedStep,    // control steps skipped: the previous command is held
};

inline constexpr int kFaultTypes = 10;
/// Longest estimate delay (s) and most faults in one scenario.
inline constexpr double kMaxEstimateDelay = 0.5;
inline constexpr int kMaxFaults = 64;

const char* faultTypeName(FaultType t);
/// False if `name` is not a fault type name.
bool faultTypeFromName(const std::string& name, FaultType& t);
std::vector<std::string> faultTypeNames();
/// True for the faults that act on the cut (they need a cut segment in the mission).
bool faultActsOnCut(FaultType t);

struct FaultSpec {
  FaultType type = FaultType::RotorLoss;
  bool after_contact = false;  // trigger: `start` counts from the saw's first contact, else from t = 0
  double start = 0.0;          // s
  double duration = 0.0;       // s; 0: until the end of the run (rotor_loss, rotor_stuck, sensor_*, estimate_delay)
  int rotor = 1;               // rotor_loss, rotor_stuck: 1..4 main rotors, 5..6 front ducts
  double loss = 0.3;           // -, rotor_loss: share of thrust and drag torque lost, (0, 1]
  double scale = 5.0;          // -, saw_jam: cutting force multiplier
  double speed = 3.0;          // m/s, gust: peak air speed of the 1-cos gust
  double direction = 0.5 * kPi;  // rad, gust: direction the gust blows towards, from North (x) to East (y)
  double noise_position = 0.0;   // m, sensor_noise: standard deviation per axis
  double noise_attitude = 0.0;   // rad, sensor_noise: standard deviation per body axis
  double noise_rate = 0.0;       // rad/s, sensor_noise: standard deviation per axis
  std::uint64_t seed = 1;        // sensor_noise: the noise generator's seed
  Vec3 bias_position = Vec3::Zero();  // m, E, sensor_bias
  Vec3 bias_attitude = Vec3::Zero();  // rad, sensor_bias: a small body-axis rotation (roll, pitch, yaw)
  Vec3 bias_rate = Vec3::Zero();      // rad/s, B, sensor_bias
  double delay = 0.02;                // s, estimate_delay
  int steps = 1;                      // dropped_step: consecutive control steps skipped
};

/// One line describing a fault's severity, e.g. "rotor 1 loses 30 %".
std::string faultSeverityText(const FaultSpec& f);
/// The trigger as text: "t = 12 s" or "contact + 1 s".
std::string faultTriggerText(const FaultSpec& f);

}  // namespace amfce
