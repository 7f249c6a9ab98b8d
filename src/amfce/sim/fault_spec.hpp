// Faults in flight: what a scenario's `faults:` section schedules (docs/scenarios.md). Each fault
// has a type, a trigger (an absolute time, or a time after the saw's first contact: the cut's
// time depends on the controller), a duration where it makes sense and its severity fields.
// The schedule is run by FaultInjector (sim/faults.hpp) in each Simulation::step.
//
// A fault type is one FaultKind registered by name: its fields with their rules (read by the
// scenario loader), its severity text, what it does when it starts and at each step while it is
// in force, and its rows of the survival table (`amfce faults`). The built-in types
// (sim/fault_kinds/*.cpp) register through the same call as a user's, registerFaultKind (or
// AMFCE_REGISTER_FAULT from a file of its own at start-up). Registration
// is meant for start-up; lookups are safe from any thread. No I/O.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "amfce/core/math.hpp"
#include "amfce/model/plant_types.hpp"
#include "amfce/sim/spec_field.hpp"

namespace amfce {

/// Longest estimate delay (s) and most faults in one scenario.
inline constexpr double kMaxEstimateDelay = 0.5;
inline constexpr int kMaxFaults = 64;

/// One scheduled fault: its type's name, its trigger and the severity fields of every built-in
/// type (each type reads only its own, listed by its FaultKind); a type of one's own whose numbers
/// none of these carry declares them in `extra` (SpecSlot, sim/spec_field.hpp).
struct FaultSpec {
  std::string type = "rotor_loss";  // a registered FaultKind's name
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
  std::array<double, kSpecSlots> extra{};  // a registered type's own numbers (SpecSlot), in its fields' units
};

/// One fault while a run flies it (FaultInjector).
struct FaultRun {
  bool started = false;
  double t0 = -1.0;             // s, when it started
  int count = 0;                // a countdown the type may keep (dropped_step: steps left to drop)
  /// Its stream in FaultEffects::noise_on (FaultKind::noise), kNoStream for a type without one.
  std::size_t noise_index = kNoStream;
  static constexpr std::size_t kNoStream = static_cast<std::size_t>(-1);
};

/// What a fault does the moment it starts.
struct FaultStart {
  bool break_branch = false;  // the branch breaks off now
  bool gust = false;          // a 1-cos gust starts now on the vehicle (the Monte Carlo gust model):
  double gust_speed = 0.0;      // m/s, its peak air speed
  double gust_direction = 0.0;  // rad, the direction it blows towards, from North (x) to East (y)
  double gust_duration = 1.0;   // s
};

/// What the faults in force do at one control step, gathered over the schedule.
struct FaultEffects {
  PlantFaults plant{};          // on the engine (rotors, cutting force, contact)
  bool bias_on = false;         // the estimate is offset by the sums below
  Vec3 bias_position_E = Vec3::Zero();  // m
  Vec3 bias_attitude = Vec3::Zero();    // rad, a small body-axis rotation (roll, pitch, yaw)
  Vec3 bias_rate_B = Vec3::Zero();      // rad/s
  int delay_steps = 0;          // control steps the estimate lags (the longest in force)
  bool drop_step = false;       // this control step is skipped: the previous command is held
  /// Per noise stream (FaultRun::noise_index): in force (1) or not; the injector owns the storage.
  std::span<char> noise_on{};

  /// Switches the fault's own noise stream; nothing for a fault whose type has none.
  void setNoise(const FaultRun& run, bool on) {
    if (run.noise_index < noise_on.size()) noise_on[run.noise_index] = on ? 1 : 0;
  }
};

/// The white noise a fault adds to the estimate while in force (its own generator).
struct NoiseStream {
  double position = 0.0;  // m, standard deviation per axis
  double attitude = 0.0;  // rad, per body axis
  double rate = 0.0;      // rad/s, per axis
  std::uint64_t seed = 0;
};

/// One row of the survival table (`amfce faults`): a label and the fault at one severity.
struct FaultVariant {
  std::string label;  // e.g. "rotor_loss", "sensor_bias (attitude)"
  FaultSpec spec;
  double from = -1.0;  // s: when its errors start to count (-1: at the fault's start)
};

struct FaultKind {
  std::string name;     // the `type` in a scenario file, [a-z0-9_]+
  std::string summary;  // one line
  /// Its keys besides type, at and after_contact, in the order they are read.
  std::vector<SpecField<FaultSpec>> fields;
  /// Its own defaults, applied to a FaultSpec before a file's keys are read (may be empty).
  std::function<void(FaultSpec&)> defaults;
  /// It acts on the cut: it needs a cut segment in the mission (and its table rows are left out
  /// without one).
  bool acts_on_cut = false;
  /// It may blow a gust at its start (FaultStart::gust): the injector's wrench goes onto the vehicle.
  bool blows_gust = false;
  /// One line of its severity, e.g. "rotor 1 loses 30 % for 1 s" (faultDurationText gives the tail).
  std::function<std::string(const FaultSpec&)> severity;
  /// What it does when it starts (may be empty).
  std::function<void(const FaultSpec&, FaultRun&, FaultStart&)> start;
  /// Once per control step after its start: `on` while its duration lasts; adds its effect
  /// (may be empty). `dt_ctrl` (s): the control period. Allocates nothing.
  std::function<void(const FaultSpec&, FaultRun&, bool on, double dt_ctrl, FaultEffects&)> apply;
  /// The noise stream it adds to the estimate, from its spec and the run's seed (empty: none).
  std::function<NoiseStream(const FaultSpec&, std::uint64_t run_seed)> noise;
  /// Its rows of the survival table, each from `base` (its type, trigger and defaults set).
  std::function<void(const FaultSpec& base, std::vector<FaultVariant>&)> catalogue;
};

/// Adds a fault type. Throws std::invalid_argument (naming the type and the rule) when the name
/// is taken or not [a-z0-9_]+, a field key is one of type, at, after_contact or given twice, or
/// the severity text is missing.
void registerFaultKind(FaultKind kind);
/// The type named `name`, or nullptr. The pointer stays valid for the life of the program.
const FaultKind* findFaultKind(std::string_view name);
/// Names in registration order: the built-ins (rotor_loss, rotor_stuck, saw_jam, branch_break,
/// contact_loss, gust, sensor_noise, sensor_bias, estimate_delay, dropped_step), then the others.
std::vector<std::string> faultTypeNames();
/// Registers at static initialisation (AMFCE_REGISTER_FAULT).
struct FaultRegistrar {
  explicit FaultRegistrar(FaultKind kind) { registerFaultKind(std::move(kind)); }
};

/// A fault of `type` with its type's defaults (throws std::invalid_argument on an unknown type).
FaultSpec makeFault(const std::string& type);
/// True for the faults that act on the cut (they need a cut segment in the mission); false for
/// an unknown type.
bool faultActsOnCut(const std::string& type);

/// One line describing a fault's severity, e.g. "rotor 1 loses 30 %".
std::string faultSeverityText(const FaultSpec& f);
/// " for 0.2 s", or "" for a fault without a duration (in force to the end of the run).
std::string faultDurationText(const FaultSpec& f);
/// The trigger as text: "t = 12 s" or "contact + 1 s".
std::string faultTriggerText(const FaultSpec& f);

}  // namespace amfce

/// Registers a fault type when the translation unit is loaded (as AMFCE_REGISTER_SEGMENT).
#define AMFCE_REGISTER_FAULT(id, kind) \
  static const ::amfce::FaultRegistrar amfce_fault_registrar_##id { kind }
