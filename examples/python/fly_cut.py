#!/usr/bin/python3
"""Flies the paper's cutting experiment (`cut`) with a controller written in Python and plots it.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/fly_cut.py [--out cut_python.png] [--seed 0]

The controller is a position PD with an altitude integral and an attitude PD, returning a wrench
demand [F_t, F_h, U_x, U_y, U_z] for the library's allocator. While cutting (ref.mode ==
"cutting") it does what the paper's cutting mode does (eq 46): pitch reference 0, the ducts push
the feed force plus velocity damping along the heading, and the pitch torque is taken about the
saw-tree contact point (the allocator's cutting rows, eq 31). It prints the run's metrics and
draws position, attitude, rotor speeds and the cut's progress.
"""

import argparse
import math
import sys

import numpy as np

import amfce


class PythonPd(amfce.Controller):
    def __init__(self, params):
        t = params.to_dict()
        self.m = t["vehicle"]["mass"]                  # kg, nominal
        self.g = t["environment"]["gravity"]           # m/s^2
        self.J = np.array(t["vehicle"]["inertia"])     # kg m^2, about the CoM (B)
        self.r_c = np.array(t["saw"]["tip_position"])  # m, B: the contact point from the CoM
        c = t["controller"]
        self.dt = 1.0 / c["rate_inner"]
        self.feed, self.feed_max, self.damping = c["feed_force"], c["feed_force_max"], c["feed_damping"]
        self.tilt = math.sin(c["tilt_max"])
        self.z_int = 0.0

    def reset(self, state, rotor_speeds):
        self.z_int = 0.0

    def update(self, s, r):
        cutting = r.mode == "cutting"
        e_p, e_v = r.p - s.p, r.v - s.v
        if not cutting:
            self.z_int = float(np.clip(self.z_int + 1.0 * e_p[2] * self.dt, -3.0, 3.0))
        a = r.a + 2.25 * e_p + 2.7 * e_v + np.array([0.0, 0.0, self.z_int])  # m/s^2, E
        phi, theta, psi = s.euler
        F_t = self.m * (self.g - a[2]) / max(math.cos(phi) * math.cos(theta), 0.5)
        cp, sp = math.cos(psi), math.sin(psi)
        u1, u2 = cp * a[0] + sp * a[1], -sp * a[0] + cp * a[1]  # into the heading frame K (eq 39)
        phi_d = math.asin(np.clip(self.m * u2 / F_t, -self.tilt, self.tilt))
        if cutting:
            # eq 46 with the force feed: the ducts push along the heading, the pitch reference is 0
            v_k = cp * e_v[0] + sp * e_v[1]
            F_h = float(np.clip(self.feed + self.m * self.damping * v_k, 0.0, self.feed_max))
            theta_d = 0.0
        else:
            F_h = 0.0
            theta_d = -math.asin(np.clip(self.m * u1 / (F_t * math.cos(phi_d)), -self.tilt, self.tilt))
        err = np.array([phi_d - phi, theta_d - theta, (r.psi - psi + math.pi) % (2 * math.pi) - math.pi])
        kp, kd = np.array([36.0, 36.0, 9.0]), np.array([9.6, 9.6, 5.4])
        U = self.J * (kp * err + kd * (np.array([0.0, 0.0, r.psi_dot]) - s.omega))  # N m about the CoM
        if cutting:
            # the pitch torque about the contact point: U_C = U - r_C x F_thrust (B)
            F = np.array([F_h, 0.0, -F_t])
            U[1] -= np.cross(self.r_c, F)[1]
        return [F_t, F_h, U[0], U[1], U[2]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="cut_python.png", help="the figure (PNG)")
    ap.add_argument("--seed", type=int, default=0, help="the sensors' noise")
    a = ap.parse_args()

    params = amfce.load_params("cut")
    r = amfce.run(controller=PythonPd(params), params=params, seed=a.seed)
    m = r.metrics
    cut = m["cut"]
    print(f"{m['scenario']} with a Python controller: {m['status']}, sim {m['sim_time_s']:.1f} s, wall {m['wall_time_s']:.2f} s")
    print(f"  free flight: position rms {m['phases']['free_flight']['pos_rms_m'] * 100:.1f} cm, "
          f"attitude rms {m['phases']['free_flight']['att_rms_deg']:.2f} deg")
    if cut["t_contact_s"] is not None:
        print(f"  cut: {'through' if cut['completed'] else 'NOT through'}, contact {cut['t_contact_s']:.2f} s, "
              f"roll/pitch deviation {cut['max_roll_pitch_dev_deg']:.2f} deg, "
              f"peak rotor speed {cut['max_rotor_speed_ratio'] * 100:.0f} % of its limit")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    L = r.log
    t = L["t"]
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    for k, c in zip("xyz", ("C0", "C1", "C2")):
        ax[0].plot(t, L[k], c, label=k)
        ax[0].plot(t, L[k + "_ref"], c + "--", lw=0.8)
    ax[0].set_ylabel("position, E (m)")
    ax[0].legend(loc="upper right")
    for k, c in zip(("phi", "theta", "psi"), ("C0", "C1", "C2")):
        ax[1].plot(t, np.degrees(L[k]), c, label=k)
    ax[1].set_ylabel("attitude (deg)")
    ax[1].legend(loc="upper right")
    for k in range(1, 7):
        ax[2].plot(t, L[f"w{k}"], lw=0.8, label=f"w{k}")
    ax[2].set_ylabel("rotor speed (rad/s)")
    ax[2].legend(loc="upper right", ncol=3)
    ax[3].plot(t, L["cut_progress"], label="cut progress")
    ax[3].plot(t, L["mode"], label="mode (1 cutting)")
    ax[3].set_ylabel("-")
    ax[3].set_xlabel("t (s)")
    ax[3].legend(loc="upper left")
    fig.suptitle("cut, Python PD controller")
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)
    print(f"  figure: {a.out}")
    return 0 if m["status"] == "completed" and cut["completed"] else 1


if __name__ == "__main__":
    sys.exit(main())
