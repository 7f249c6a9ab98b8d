#include "amfce/control/ndo.hpp"

#include <cmath>

namespace amfce {

namespace {

double discreteGain(double L, double dt, NdoDiscretisation mode) {
  if (mode == NdoDiscretisation::euler || !(dt > 0.0)) return L;
  // (1 - exp(-L dt)) / dt, written with expm1 so it stays accurate for small L dt.
  return -std::expm1(-L * dt) / dt;
}

}  // namespace

void Ndo::configure(double L, double dt, NdoDiscretisation mode) {
  const double d_hat = estimate(last_M_, last_v_);
  L_ = L;
  mode_ = mode;
  dt_ = dt;
  c_ = discreteGain(L_, dt_, mode_);
  setEstimate(d_hat, last_M_, last_v_);
}

void Ndo::reset(double M, double v0) { setEstimate(0.0, M, v0); }

void Ndo::setStep(double dt) {
  dt_ = dt;
  c_ = discreteGain(L_, dt_, mode_);
}

void Ndo::update(double M, double v, double G, double T_applied, double dt) {
  if (dt != dt_) {
    // Keep d_hat_k continuous across the gain change (only ZOH's c depends on dt).
    const double d_hat_old = estimate(M, v);
    setStep(dt);
    xi_ = d_hat_old - c_ * M * v;
  }
  const double d_hat = estimate(M, v);
  xi_ += dt * c_ * (G - T_applied - d_hat);  // errata N4, step 3
  last_M_ = M;
  last_v_ = v;
}

}  // namespace amfce
