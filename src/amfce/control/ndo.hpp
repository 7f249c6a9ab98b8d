// Discrete nonlinear disturbance observer of one channel (eq 36-37, 43, 50; errata N4).
//
// Channel model: M x_ddot = -G + T + d, with v = x_dot. Estimate d_hat = xi + c M v, update
//   xi_{k+1} = xi_k + dt c (G_k - T_k - d_hat_k),
// which makes d_hat_{k+1} = (1 - c dt) d_hat_k + c dt d_mean_k exactly, d_mean_k being the
// disturbance averaged over the step (eq 37 discretised). The gain c is
//   Euler: c = L                        (pole 1 - L dt; needs L dt < 1 to be non-oscillatory)
//   ZOH:   c = (1 - exp(-L dt)) / dt    (pole exp(-L dt), the exact sampled first-order
//                                        filter; stable for every L dt)
// Fixed-size, no heap; one exp only when dt changes (ZOH).
#pragma once

namespace amfce {

enum class NdoDiscretisation { euler, zoh };

class Ndo {
 public:
  Ndo() = default;
  /// L: bandwidth (1/s); dt: the nominal step (s), used until update() sees another one.
  Ndo(double L, double dt, NdoDiscretisation mode = NdoDiscretisation::euler) { configure(L, dt, mode); }

  /// Sets bandwidth, nominal step and discretisation. Bumpless: keeps the current estimate
  /// for the state (M, v) last seen by reset/update/setEstimate.
  void configure(double L, double dt, NdoDiscretisation mode);

  /// xi_0 = -c M v0, so d_hat_0 = 0.
  void reset(double M, double v0);
  /// d_hat = xi + c M v (force or torque, same unit as T).
  double estimate(double M, double v) const { return xi_ + c_ * M * v; }
  /// One step: G, T_applied at step k (T after saturation and allocation, so saturation is
  /// not seen as a disturbance), v = v_k, M = M_k. A dt different from the last one
  /// recomputes c (ZOH) and re-initialises xi so the estimate stays continuous.
  void update(double M, double v, double G, double T_applied, double dt);
  /// Bumpless switch: sets xi so that estimate(M, v) == d_hat (e.g. when M changes with
  /// the rotation centre at contact).
  void setEstimate(double d_hat, double M, double v) {
    xi_ = d_hat - c_ * M * v;
    last_M_ = M;
    last_v_ = v;
  }

  double bandwidth() const { return L_; }
  /// The discrete gain c (= L for Euler).
  double gain() const { return c_; }
  /// The pole of the estimation error per step: 1 - c dt.
  double pole() const { return 1.0 - c_ * dt_; }
  double xi() const { return xi_; }
  NdoDiscretisation mode() const { return mode_; }

 private:
  void setStep(double dt);

  double L_ = 0.0;
  double dt_ = 1e-3;
  double c_ = 0.0;
  double xi_ = 0.0;
  double last_M_ = 0.0;
  double last_v_ = 0.0;
  NdoDiscretisation mode_ = NdoDiscretisation::euler;
};

}  // namespace amfce
