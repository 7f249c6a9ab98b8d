"""A gym-style environment of the approach-and-cut task (the paper's cutting experiment).

    env = amfce.env.CutEnv()
    obs, info = env.reset(seed=0)
    while True:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        if terminated or truncated:
            break

The interface is Gymnasium's (reset(seed=...) -> (obs, info); step(a) -> (obs, reward,
terminated, truncated, info); observation_space and action_space with shape, low, high,
dtype, sample() and contains()), without depending on it: any learning library that takes
that interface can use the environment, and gymnasium.spaces.Box(low, high) rebuilds a space.

Action (5 values in [-1, 1]), a wrench for the allocator (eq 31-33), scaled by action_scale:
  action="residual" (default): added to the wrench demand of the base controller (ndo_nftsm);
      zeros fly the paper's controller, so a policy learns a correction.
  action="wrench": the whole demand: F_t = m g (1 + a0) (N), F_h = F_h,max (a1 + 1) / 2 (N),
      U = a[2:5] * action_scale[2:5] (N m).
The action is held for frame_skip control periods (default 10: 100 Hz at rate_inner 1 kHz).

Observation (14 values, float64), from what the vehicle itself knows (the state estimate and
its contact detector, not the truth):
  0-2   position error p_est - p_ref in E (m)
  3-5   velocity error v_est - v_ref in E (m/s)
  6-8   roll, pitch, yaw error (rad; yaw relative to the reference)
  9-11  body rates (rad/s)
  12    contact detected (0 or 1)
  13    operating mode (0 free flight, 1 cutting)

Reward per step: -(|p error| + 0.5 |roll, pitch|) * dt - 0.01 |a|^2 * dt + 10 * (increase of
the cut fraction of the branch's cross-section) + 100 when the branch is cut through, -100
when the run crashes or diverges. terminated: the run ended (mission completed, crashed,
diverged or failed); truncated: max_time passed first (if given). info: time (s), phase, mode,
cut progress, status (at the end) and metrics (the run's metrics.json as a dict, at the end).
"""

import numpy as _np

from . import InputError, Params, _core


class Box:
    """A box in R^n: shape, low, high and dtype, as gymnasium.spaces.Box describes one."""

    def __init__(self, low, high, dtype=_np.float64):
        self.low = _np.asarray(low, dtype=dtype)
        self.high = _np.asarray(high, dtype=dtype)
        self.shape = self.low.shape
        self.dtype = _np.dtype(dtype)
        self._rng = _np.random.default_rng()

    def seed(self, seed=None):
        self._rng = _np.random.default_rng(seed)

    def sample(self):
        lo = _np.where(_np.isfinite(self.low), self.low, -1.0)
        hi = _np.where(_np.isfinite(self.high), self.high, 1.0)
        return self._rng.uniform(lo, hi).astype(self.dtype)

    def contains(self, x):
        x = _np.asarray(x)
        return x.shape == self.shape and bool(_np.all(x >= self.low) and _np.all(x <= self.high))

    def __repr__(self):
        return f"Box(shape={self.shape}, dtype={self.dtype})"


class CutEnv:
    """The approach-and-cut task (scenario "cut" by default) as a gym-style environment."""

    metadata = {"render_modes": []}
    render_mode = None

    def __init__(self, scenario="cut", action="residual", base="ndo_nftsm", frame_skip=10, max_time=None,
                 action_scale=None, preset=None, config=None, set=None, sensing=None, engine="native"):
        if action not in ("residual", "wrench"):
            raise InputError(f"action: key 'action' = {action}: must be residual or wrench")
        if not (isinstance(frame_skip, int) and frame_skip >= 1):
            raise InputError(f"frame_skip: key 'frame_skip' = {frame_skip}: must be a whole number >= 1")
        if max_time is not None and not max_time > 0:
            raise InputError(f"max_time: key 'max_time' = {max_time}: must be > 0 s")
        self.params = Params(scenario, preset, config, set, sensing)
        tree = self.params.to_dict()
        self._m = tree["vehicle"]["mass"]
        self._g = tree["environment"]["gravity"]
        f_h_max = tree["controller"]["feed_force_max"]
        self.action_mode = action
        if action_scale is None:
            # residual: 20 % of the weight, half the duct range, torques of the order the
            # attitude loops use; wrench: the whole range
            action_scale = ([0.2 * self._m * self._g, 0.5 * f_h_max, 5.0, 5.0, 1.0] if action == "residual"
                            else [self._m * self._g, f_h_max, 20.0, 20.0, 2.0])
        self.action_scale = _np.asarray(action_scale, dtype=float)
        if self.action_scale.shape != (5,) or not _np.all(self.action_scale > 0):
            raise InputError("action_scale: must be 5 positive numbers")
        self._sim = _core.Simulation(self.params._p, "command", base=base if action == "residual" else None,
                                     engine=engine, seed=0, log=False)
        self.frame_skip = frame_skip
        self.max_time = max_time
        self.dt = frame_skip * self._sim.control_period
        self.action_space = Box(-_np.ones(5), _np.ones(5))
        self.observation_space = Box(-_np.full(14, _np.inf), _np.full(14, _np.inf))
        self._progress = 0.0
        self._through = False
        self._done = True
        self._seeds = _np.random.default_rng()  # each reset without a seed draws new sensor noise

    def _command(self, a):
        s = self.action_scale
        if self.action_mode == "residual":
            return a * s
        return _np.array([self._m * self._g * (1.0 + a[0]), s[1] * 0.5 * (a[1] + 1.0), a[2] * s[2], a[3] * s[3],
                          a[4] * s[4]])

    def _observe(self):
        sim = self._sim
        e, r = sim.estimate, sim.reference
        euler = e.euler
        err = euler - _np.array([0.0, 0.0, r.psi])
        err[2] = (err[2] + _np.pi) % (2 * _np.pi) - _np.pi
        return _np.concatenate([e.p - r.p, e.v - r.v, err, e.omega,
                                [1.0 if sim.contact_detected else 0.0, 1.0 if sim.mode == "cutting" else 0.0]])

    def _info(self):
        return {"time": self._sim.time, "phase": self._sim.phase, "mode": self._sim.mode, "cut_progress": self._progress}

    def reset(self, seed=None, options=None):
        """Back to the start. `seed` seeds the episodes from here on (the sensors' noise and the
        action space's sampler), as in Gymnasium; without it each episode draws a new noise seed."""
        if seed is not None:
            self.action_space.seed(seed)
            self._seeds = _np.random.default_rng(seed)
        self._sim.reset(int(self._seeds.integers(0, 2**63)))
        self._sim.set_command([0.0] * 5 if self.action_mode == "residual"
                              else list(self._command(_np.zeros(5))))
        self._progress = 0.0
        self._through = False
        self._done = False
        return self._observe(), self._info()

    def step(self, action):
        if self._done:
            raise RuntimeError("step: the episode has ended; call reset()")
        a = _np.clip(_np.asarray(action, dtype=float).reshape(-1), -1.0, 1.0)
        if a.shape != (5,) or not _np.all(_np.isfinite(a)):
            raise InputError(f"action: {action!r}: must be 5 finite numbers in [-1, 1]")
        self._sim.set_command(list(self._command(a)))
        ended = self._sim.step(self.frame_skip)
        obs = self._observe()
        cut = self._sim.cut
        reward = -(_np.linalg.norm(obs[0:3]) + 0.5 * _np.linalg.norm(obs[6:8])) * self.dt - 0.01 * float(a @ a) * self.dt
        reward += 10.0 * max(cut["progress"] - self._progress, 0.0)
        self._progress = max(self._progress, cut["progress"])
        if cut["through"] and not self._through:
            self._through = True
            reward += 100.0
        info = self._info()
        terminated = bool(ended)
        truncated = not terminated and self.max_time is not None and self._sim.time >= self.max_time
        if terminated or truncated:
            metrics = _json_metrics(self._sim, final=terminated)
            info["status"] = metrics["status"]
            info["metrics"] = metrics
            if metrics["status"] in ("crashed", "diverged"):
                reward -= 100.0
            self._done = True
        return obs, float(reward), terminated, truncated, info

    def close(self):
        self._done = True


def _json_metrics(sim, final):
    import json

    return json.loads(sim.finish_json() if final else sim.metrics_json())
