#include "amfce/control/nftsm.hpp"

#include <cmath>

namespace amfce {

namespace {

/// NaN -> 0, then clamp to +-kNftsmCap: the last line of defence, cheap compares only.
inline double bounded(double x) {
  if (x != x) return 0.0;
  return x < -kNftsmCap ? -kNftsmCap : (x > kNftsmCap ? kNftsmCap : x);
}

/// min(x, hi) for non-NaN x (std::fmin is a libm call at -O2).
inline double upTo(double x, double hi) { return x > hi ? hi : x; }
inline double within(double x, double lim) { return x > lim ? lim : (x < -lim ? -lim : x); }

}  // namespace

double msat(double s, double Delta, double delta, double alpha) {
  if (s != s) return 0.0;
  const double a = std::fabs(s);
  if (!(a < Delta)) return s > 0.0 ? 1.0 : (s < 0.0 ? -1.0 : 0.0);  // also Delta <= 0 or NaN
  // Here 0 <= a < Delta, so Delta > 0 and every ratio below is in [0, 1].
  const double al = alpha > 0.0 ? (alpha < 1.0 ? alpha : 1.0) : 0.0;  // NaN alpha -> 0
  const double d = delta < Delta ? delta : Delta;                     // NaN delta -> Delta
  const double r = (d > 0.0 && a <= d) ? (s / d) * std::pow(d / Delta, al)  // linear zone
                                       : std::copysign(std::pow(a / Delta, al), s);  // fal / Delta^alpha
  return r == r ? r : 0.0;  // NaN only for degenerate parameters (delta = Delta = inf)
}

void Nftsm::Power::set(double p_in) {
  p = p_in;
  n = 0;
  if (p == 1.0) {
    kind = 1;
  } else if (p == 0.5) {
    kind = 2;
  } else if (p == 0.25) {
    kind = 5;
  } else if (p == 0.0) {
    kind = 4;
  } else if (p >= 2.0 && p <= 64.0 && p == std::floor(p)) {
    kind = 3;
    n = static_cast<int>(p);
  } else {
    kind = 0;
  }
}

inline double Nftsm::Power::operator()(double x) const {
  switch (kind) {
    case 1:
      return x;
    case 2:
      return std::sqrt(x);
    case 4:
      return 1.0;
    case 5:
      return std::sqrt(std::sqrt(x));
    case 3: {  // exponentiation by squaring: at most 11 multiplies for n <= 64
      double r = 1.0, b = x;
      for (int k = n; k > 0; k >>= 1) {
        if (k & 1) r *= b;
        b *= b;
      }
      return r;
    }
    default:
      return std::pow(x, p);
  }
}

void Nftsm::setGains(const ChannelGains& g) {
  g_ = g;
  pow_e1_.set(g.k1 - 1.0);
  pow_e2_.set(g.k2 - 1.0);
  pow_s_.set(g.lambda);
  inv_mu_k2_ = 1.0 / (g.mu * g.k2);
  eta_k1_ = g.eta * g.k1;
  // lim |e1|^(k1-1) at e1 = 0: 0 (k1 > 1), 1 (k1 = 1), +inf (k1 < 1; capped, gains outside
  // the conditions must stay finite).
  e1_zero_p1_ = g.k1 > 1.0 ? 0.0 : (g.k1 == 1.0 ? 1.0 : kNftsmCap);
  sat_start_ = g.Delta;
  inv_Delta_ = 1.0 / g.Delta;
  log_Delta_ = std::log(g.Delta);
  alpha_ = g.alpha > 0.0 ? (g.alpha < 1.0 ? g.alpha : 1.0) : 0.0;
  lin_end_ = g.delta < g.Delta ? g.delta : g.Delta;
  if (!(lin_end_ > 0.0)) lin_end_ = 0.0;
  lin_slope_ = lin_end_ > 0.0 ? std::pow(lin_end_ * inv_Delta_, alpha_) / lin_end_ : 0.0;
}

NftsmTerms Nftsm::evaluate(double e1, double e2) const {
  // Clamp the error (ChannelGains::e1_max) and, as a numerical guard, the rate.
  // +-inf go onto the bounds; NaN inputs become 0.
  const double e1c = e1 == e1 ? within(e1, g_.e1_max) : 0.0;
  const double e2c = e2 == e2 ? within(e2, kNftsmRateCap) : 0.0;

  // |e1|^(k1-1) once; sig^k1(e1) = e1 |e1|^(k1-1).
  const double a = std::fabs(e1c);
  const double p1 = a > 0.0 ? upTo(pow_e1_(a), kNftsmCap) : e1_zero_p1_;  // pow may give inf
  const double sig_k1 = e1c * p1;

  // |e2|^(k2-1) once; sig^k2(e2) = e2 q, sig^(2-k2)(e2) = e2 / q (0 at e2 = 0, as sig()).
  const double b = std::fabs(e2c);
  double sig_k2 = 0.0, sig_2mk2 = 0.0;
  if (b > 0.0) {
    const double q = pow_e2_(b);
    sig_k2 = e2c * q;
    sig_2mk2 = q > 0.0 ? e2c / q : std::copysign(kNftsmCap, e2c);  // q underflows only for k2 > 2
  }

  NftsmTerms t;
  t.s = bounded(e1c + g_.eta * sig_k1 + g_.mu * sig_k2);
  t.N = bounded(inv_mu_k2_ * bounded(sig_2mk2) * (1.0 + eta_k1_ * p1));

  // R = k3 msat(s) + k4 sig^lambda(s), msat inlined with the precomputed constants. In msat's
  // middle zone both powers come from one log: (|s|/Delta)^alpha = exp(alpha (ln|s| - ln Delta)),
  // |s|^lambda = exp(lambda ln|s|) (two exp and a log cost less than two pow).
  const double as = std::fabs(t.s);
  double m, mag_l;  // msat(|s|) and |s|^lambda
  if (as >= sat_start_) {
    m = 1.0;
    mag_l = pow_s_(as);
  } else if (as <= lin_end_) {
    m = as * lin_slope_;
    mag_l = as > 0.0 ? pow_s_(as) : 0.0;
  } else {
    const double l = std::log(as);
    m = upTo(std::exp(alpha_ * (l - log_Delta_)), 1.0);
    mag_l = pow_s_.kind == 0 ? std::exp(g_.lambda * l) : pow_s_(as);
  }
  const double r = g_.k3 * m + g_.k4 * bounded(mag_l);
  t.R = bounded(std::copysign(r, t.s));
  t.e2_ddot_cmd = bounded(-t.N - t.R);
  return t;
}

NftsmTerms nftsm(const ChannelGains& g, double e1, double e2) { return Nftsm(g).evaluate(e1, e2); }

}  // namespace amfce
