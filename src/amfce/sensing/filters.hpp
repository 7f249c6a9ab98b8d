// Second-order digital filters of the inner-loop rate path (docs/sensing.md, "Rate filters").
// Direct form II transposed; coefficients from the bilinear transform with pre-warping
// (RBJ audio-EQ cookbook forms, as PX4's and Betaflight's biquads).
#pragma once

#include <cmath>

#include "amfce/core/math.hpp"

namespace amfce {

struct BiquadCoeffs {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;  // a0 normalised to 1

  /// Butterworth low-pass (Q = 1/sqrt 2) at `cutoff` Hz, sampled at `fs` Hz. Pass-through when
  /// the cutoff is 0 or not below the Nyquist frequency.
  static BiquadCoeffs lowPass(double cutoff, double fs) {
    BiquadCoeffs c;
    if (!(cutoff > 0.0) || cutoff >= 0.5 * fs) return c;
    const double w0 = 2.0 * kPi * cutoff / fs, cw = std::cos(w0), alpha = std::sin(w0) / (2.0 * std::sqrt(0.5));
    const double a0 = 1.0 + alpha;
    c.b0 = 0.5 * (1.0 - cw) / a0;
    c.b1 = (1.0 - cw) / a0;
    c.b2 = c.b0;
    c.a1 = -2.0 * cw / a0;
    c.a2 = (1.0 - alpha) / a0;
    return c;
  }
  /// Notch at `centre` Hz with -3 dB width `bandwidth` Hz. Pass-through outside (0, fs/2).
  static BiquadCoeffs notch(double centre, double bandwidth, double fs) {
    BiquadCoeffs c;
    if (!(centre > 0.0) || centre >= 0.5 * fs || !(bandwidth > 0.0)) return c;
    const double w0 = 2.0 * kPi * centre / fs, cw = std::cos(w0);
    const double alpha = std::sin(w0) / (2.0 * (centre / bandwidth));
    const double a0 = 1.0 + alpha;
    c.b0 = 1.0 / a0;
    c.b1 = -2.0 * cw / a0;
    c.b2 = c.b0;
    c.a1 = c.b1;
    c.a2 = (1.0 - alpha) / a0;
    return c;
  }
};

/// A biquad on each of the three axes of a vector.
class Biquad3 {
 public:
  void setCoeffs(const BiquadCoeffs& c) { c_ = c; }
  /// Starts in steady state at input x (no transient for a constant input).
  void reset(const Vec3& x) {
    const double dc = (c_.b0 + c_.b1 + c_.b2) / (1.0 + c_.a1 + c_.a2);  // DC gain
    const Vec3 y = dc * x;
    z2_ = c_.b2 * x - c_.a2 * y;
    z1_ = y - c_.b0 * x;
  }
  Vec3 apply(const Vec3& x) {
    const Vec3 y = c_.b0 * x + z1_;
    z1_ = c_.b1 * x - c_.a1 * y + z2_;
    z2_ = c_.b2 * x - c_.a2 * y;
    return y;
  }

 private:
  BiquadCoeffs c_{};
  Vec3 z1_ = Vec3::Zero(), z2_ = Vec3::Zero();
};

/// Frequency at which a line at f Hz appears when sampled at fs Hz (folded into [0, fs/2]).
inline double aliasedFrequency(double f, double fs) {
  const double r = std::fmod(std::fabs(f), fs);
  return r > 0.5 * fs ? fs - r : r;
}

}  // namespace amfce
