// Faults of the state estimate: white noise (its own generator), constant offsets, and a lag.
#include <algorithm>
#include <cmath>

#include "amfce/core/reflect.hpp"
#include "amfce/sim/fault_kinds/builtin.hpp"

namespace amfce::fault_kinds {
namespace {

// Built when a kind is (not at static initialisation: a registration from another file's static
// initialiser may come first).
SpecField<FaultSpec> durationField() { return {"duration", &FaultSpec::duration, closed(0.0, kMaxScenarioTime), "s"}; }

/// A number with 4 decimals at most.
std::string fourDecimals(double x) { return formatNumber(std::round(1e4 * x) / 1e4); }

}  // namespace

FaultKind sensorNoise() {
  FaultKind k;
  k.name = "sensor_noise";
  k.summary = "white noise on the estimate of position, attitude and rates";
  k.fields = {{"position", &FaultSpec::noise_position, closed(0.0, 1.0), "m"},
              {"attitude_deg", &FaultSpec::noise_attitude, closed(0.0, 10.0), "deg", true},
              {"rate", &FaultSpec::noise_rate, closed(0.0, 10.0), "rad/s"},
              {"seed", &FaultSpec::seed, closed(0.0, 2147483647.0), "-"},
              durationField()};
  k.severity = [](const FaultSpec& f) {
    return "std " + formatNumber(1000.0 * f.noise_position) + " mm, " +
           formatNumber(std::round(1e4 * f.noise_attitude * kDegPerRad) / 1e4) + " deg, " + formatNumber(f.noise_rate) +
           " rad/s" + faultDurationText(f);
  };
  // Each fault's own seed plus the run's (so `--seed` varies the noise and seed 0 keeps the
  // fault's own stream).
  k.noise = [](const FaultSpec& f, std::uint64_t run_seed) {
    return NoiseStream{f.noise_position, f.noise_attitude, f.noise_rate, f.seed + run_seed};
  };
  k.apply = [](const FaultSpec&, FaultRun& run, bool on, double, FaultEffects& fx) { fx.setNoise(run, on); };
  k.catalogue = [](const FaultSpec& base, std::vector<FaultVariant>& rows) {
    for (double s : {1.0, 2.0, 4.0}) {
      FaultSpec f = base;
      f.noise_position = 0.0025 * s;
      f.noise_attitude = s * 0.1 / kDegPerRad;
      f.noise_rate = 0.005 * s;
      rows.push_back({base.type, f});
    }
  };
  return k;
}

FaultKind sensorBias() {
  FaultKind k;
  k.name = "sensor_bias";
  k.summary = "constant offsets on the estimate of position, attitude and rates";
  k.fields = {{"position", &FaultSpec::bias_position, closed(-10.0, 10.0), "m"},
              {"attitude_deg", &FaultSpec::bias_attitude, closed(-30.0, 30.0), "deg", true},
              {"rate", &FaultSpec::bias_rate, closed(-10.0, 10.0), "rad/s"},
              durationField()};
  k.severity = [](const FaultSpec& f) {
    const Vec3 a = f.bias_attitude * kDegPerRad;
    return "position (" + formatNumber(f.bias_position.x()) + ", " + formatNumber(f.bias_position.y()) + ", " +
           formatNumber(f.bias_position.z()) + ") m, attitude (" + fourDecimals(a.x()) + ", " + fourDecimals(a.y()) +
           ", " + fourDecimals(a.z()) + ") deg" + faultDurationText(f);
  };
  k.apply = [](const FaultSpec& f, FaultRun&, bool on, double, FaultEffects& fx) {
    if (!on) return;
    fx.bias_on = true;
    fx.bias_position_E += f.bias_position;
    fx.bias_attitude += f.bias_attitude;
    fx.bias_rate_B += f.bias_rate;
  };
  k.catalogue = [](const FaultSpec& base, std::vector<FaultVariant>& rows) {
    for (double y : {0.005, 0.01, 0.02}) {
      FaultSpec f = base;
      f.bias_position = Vec3(0.0, y, 0.0);
      rows.push_back({base.type + " (position)", f});
    }
    for (double deg : {0.5, 1.0, 2.0}) {
      FaultSpec f = base;
      f.bias_attitude = Vec3(deg / kDegPerRad, 0.0, 0.0);
      rows.push_back({base.type + " (attitude)", f});
    }
  };
  return k;
}

FaultKind estimateDelay() {
  FaultKind k;
  k.name = "estimate_delay";
  k.summary = "the estimate lags the truth by `delay`";
  k.fields = {{"delay", &FaultSpec::delay, {0.0, kMaxEstimateDelay, true, false}, "s", false,
               "required; the estimate's lag in s, in (0, 0.5]"},
              durationField()};
  k.severity = [](const FaultSpec& f) { return formatNumber(1000.0 * f.delay) + " ms" + faultDurationText(f); };
  k.apply = [](const FaultSpec& f, FaultRun&, bool on, double dt_ctrl, FaultEffects& fx) {
    if (on) fx.delay_steps = std::max(fx.delay_steps, static_cast<int>(std::lround(f.delay / dt_ctrl)));
  };
  k.catalogue = [](const FaultSpec& base, std::vector<FaultVariant>& rows) {
    for (double d : {0.002, 0.005, 0.010}) {
      FaultSpec f = base;
      f.delay = d;
      rows.push_back({base.type, f});
    }
  };
  return k;
}

}  // namespace amfce::fault_kinds
