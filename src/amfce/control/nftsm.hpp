// Nonsingular fast terminal sliding mode law of one channel (errata N3, eq 38/44/51).
//
// For e1 = q - q_ref, e2 = e1_dot it gives the error acceleration the channel must follow,
// e2_dot = -N - R; the vehicle layer adds q_ddot_ref, the coupling G, the observer's
// d_hat and the inertia M. No vehicle-specific code here.
#pragma once

#include "amfce/control/gains.hpp"

namespace amfce {

/// msat of errata N5 (a reconstruction: the paper names Delta, delta, alpha but never
/// defines msat): Han's fal normalised by Delta^alpha,
///   msat(s) = sign(s)                        for |s| >= Delta
///           = sign(s) (|s| / Delta)^alpha    for delta < |s| < Delta
///           = (s / delta) (delta / Delta)^alpha  for |s| <= delta.
/// Odd, continuous, monotone, |msat| <= 1, linear near 0. Safe for every input: NaN s
/// gives 0; delta >= Delta or delta <= 0 drop the linear zone; alpha is clamped to [0, 1];
/// Delta <= 0 (or NaN) gives sign(s).
double msat(double s, double Delta, double delta, double alpha);

/// The terms of the law at one instant (all finite, |each| <= kNftsmCap).
struct NftsmTerms {
  double s = 0.0;            // sliding variable, u
  double N = 0.0;            // equivalent term, u/s^2
  double R = 0.0;            // reaching term, u/s^2
  double e2_ddot_cmd = 0.0;  // commanded error acceleration -N - R, u/s^2 (the name is the brief's)
};

/// Numerical guards (not gains; they never act for sane gains and errors):
/// |e2| is clamped to kNftsmRateCap before the law, and s, N, R and the command to
/// +-kNftsmCap, so the law is finite for every input.
inline constexpr double kNftsmRateCap = 1e6;  // u/s
inline constexpr double kNftsmCap = 1e12;     // u, u/s^2

/// The law with its gain-dependent constants precomputed (setGains outside the loop).
/// Cost per evaluate(): at most 4 pow calls (|e1|^(k1-1), |e2|^(k2-1), msat, |s|^lambda),
/// each replaced by multiplies or sqrt when its exponent is an integer in [2, 64], 1, 1/2
/// or 1/4 (Table 2's k1 are integers, k2 - 1 is 0.25 or 0.5); msat's and |s|^lambda share
/// one log (then two exp) when delta < |s| < Delta. Default gains: no pow at all for
/// attitude, one (lambda, outside msat's middle zone) for position.
class Nftsm {
 public:
  Nftsm() { setGains(ChannelGains{}); }
  explicit Nftsm(const ChannelGains& g) { setGains(g); }

  void setGains(const ChannelGains& g);
  const ChannelGains& gains() const { return g_; }

  /// e1 = q - q_ref (u), e2 = e1_dot (u/s). Never NaN or Inf.
  NftsmTerms evaluate(double e1, double e2) const;

 private:
  /// x^p for x > 0, with p classified once in setGains.
  struct Power {
    double p = 1.0;
    int kind = 0;  // 0 general pow, 1 p == 1, 2 p == 0.5, 3 integer p in [2, 64], 4 p == 0, 5 p == 0.25
    int n = 0;     // the integer, for kind 3
    void set(double p_in);
    double operator()(double x) const;
  };

  ChannelGains g_{};
  Power pow_e1_{};      // |e1|^(k1-1)
  Power pow_e2_{};      // |e2|^(k2-1)
  Power pow_s_{};       // |s|^lambda
  double inv_mu_k2_ = 0.0;   // 1 / (mu k2)
  double eta_k1_ = 0.0;      // eta k1
  double e1_zero_p1_ = 0.0;  // |e1|^(k1-1) at e1 = 0 (0, 1, or capped for k1 < 1)
  // msat, normalised: zones [0, lin_end], (lin_end, sat_start), [sat_start, inf).
  double sat_start_ = 0.0;   // Delta
  double lin_end_ = 0.0;     // min(delta, Delta), 0 if no linear zone
  double lin_slope_ = 0.0;   // (lin_end / Delta)^alpha / lin_end
  double inv_Delta_ = 0.0;
  double log_Delta_ = 0.0;
  double alpha_ = 0.0;
};

/// One-off evaluation (builds the precomputed constants each call; use Nftsm in loops).
NftsmTerms nftsm(const ChannelGains& g, double e1, double e2);

}  // namespace amfce
