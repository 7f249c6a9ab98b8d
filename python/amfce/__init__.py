"""amfce: the aerial manipulator with a front cutting effector, from Python.

The simulator and controllers are the C++ library's; this package loads parameters with the
command line's validation, flies missions and Monte Carlo campaigns, steps a simulation with a
controller written in Python, and offers a gym-style environment of the approach-and-cut task
(amfce.env.CutEnv). docs/python.md describes every name.

Units are SI; the earth frame E is north-east-down, the body frame B front-right-down;
quaternions are [w, x, y, z] of R_EB (body -> earth).

    >>> import amfce
    >>> r = amfce.run("cut", controller="ndo_nftsm", set={"vehicle.mass": 19.5}, seed=0)
    >>> r.metrics["cut"]["completed"], r.log["x"][-1]
"""

import csv as _csv
import io as _io
import json as _json

import numpy as _np

from . import _core
from ._core import InputError, Reference, State

__all__ = [
    "InputError", "State", "Reference", "Params", "Result", "MonteCarloResult", "Simulation", "Controller",
    "load_params", "run", "montecarlo", "controllers", "scenarios", "presets", "engines", "log_columns",
    "segment_types", "fault_types", "version",
]


def version():
    """This build: "amfce 0.1.0 (commit ..., Release build)"."""
    return _core.version()


def controllers():
    """Names of the registered controllers (built-ins first), for `controller=`."""
    return _core.controllers()


def scenarios():
    """Names of the built-in scenarios (a YAML scenario file's path works too)."""
    return _core.scenarios()


def presets():
    """Names of the gain presets: "default" and "paper" (Table 2 as printed)."""
    return _core.presets()


def engines():
    """Names of the physics engines of this build: "native", and "mujoco" if built with it."""
    return _core.engines()


def segment_types():
    """The segment types a scenario's `mission:` list takes (registered order): dicts of name,
    summary and keys (each: key, unit, rule, required)."""
    return _core.segment_types()


def fault_types():
    """The fault types a scenario's `faults:` list takes, as segment_types() (besides each
    fault's type, at and after_contact)."""
    return _core.fault_types()


def log_columns():
    """The log's columns in order: dicts of name, unit, frame, meaning and enumerated values."""
    return _core.log_columns()


_COLUMNS = [c["name"] for c in _core.log_columns()]


class Params:
    """A resolved parameter tree: preset, then parameter files, then `set` overrides, then the
    scenario's changes, validated as the command line validates them.

    scenario  built-in name or scenario file (None: the parameters without a scenario)
    preset    "default" or "paper" (None: a config file's run.preset, else "default")
    config    a parameter file or a list of them (YAML, applied in order; a run's config.yaml
              repeats that run)
    set       {"vehicle.mass": 19.5, ...} or ["vehicle.mass=19.5", ...]
    sensing   "ideal", "rtk" or "mocap" (sensing.profile; None: as configured)

    Raises InputError naming the key, the value and the rule.
    """

    def __init__(self, scenario=None, preset=None, config=None, set=None, sensing=None, allow_unsafe_gains=False,
                 _default_scenario=""):
        self._p = _core.Params(scenario=scenario, preset=preset, config=config, set=set, sensing=sensing,
                               allow_unsafe_gains=allow_unsafe_gains, default_scenario=_default_scenario)

    @property
    def scenario(self):
        """The scenario's name ("" without one)."""
        return self._p.scenario

    @property
    def preset(self):
        return self._p.preset

    @property
    def warnings(self):
        """One line per warning (e.g. gains outside their validated region)."""
        return list(self._p.warnings)

    def yaml(self):
        """The whole tree as `amfce params` prints it (units and sources as comments)."""
        return self._p.yaml()

    def to_dict(self):
        """The whole tree as nested dicts (numbers, bools, strings, 3-lists)."""
        return self._p.to_dict()

    def __getitem__(self, key):
        """A value by its dotted key, e.g. params["vehicle.mass"]."""
        node = self._p.to_dict()
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                raise KeyError(key)
            node = node[part]
        return node

    def __repr__(self):
        if not hasattr(self, "_p"):  # its construction raised
            return "Params(<invalid>)"
        return f"Params(scenario={self.scenario!r}, preset={self.preset!r})"


def load_params(scenario=None, preset=None, config=None, set=None, sensing=None, allow_unsafe_gains=False):
    """Params(...): see Params."""
    return Params(scenario, preset, config, set, sensing, allow_unsafe_gains)


def _params(params, scenario, preset, config, set, sensing, allow_unsafe_gains=False):
    if params is not None:
        if any(x is not None for x in (preset, config, set, sensing)):
            raise InputError("params: give either params or preset/config/set/sensing, not both")
        return params
    return Params(scenario, preset, config, set, sensing, allow_unsafe_gains, _default_scenario="cut")


def _log_dict(array):
    if array is None:
        return None
    return {name: array[:, i] for i, name in enumerate(_COLUMNS)}


class Result:
    """One flown mission.

    metrics   dict with the keys of the run's metrics.json (null there is None here)
    log       dict of numpy arrays, one per log column (amfce.log_columns(); "t" is the time, s)
    log_array the same as one (rows x columns) array, columns in log_columns() order
    status    "completed", "crashed", "diverged" or "failed"
    config    the Params the run was flown with
    """

    def __init__(self, metrics_json, log_array, params):
        self.metrics = _json.loads(metrics_json)
        self.log_array = log_array
        self.log = _log_dict(log_array)
        self.config = params

    @property
    def status(self):
        return self.metrics["status"]

    def __repr__(self):
        m = self.metrics
        return f"Result({m['scenario']!r}, {m['controller']!r}, status={m['status']!r})"


def run(scenario="cut", controller="ndo_nftsm", *, preset=None, config=None, set=None, sensing=None, seed=0,
        engine="native", log=True, base=None, params=None, allow_unsafe_gains=False):
    """Flies one mission, as `amfce run` does, and returns a Result.

    controller  a registered name (amfce.controllers()) or a Python controller (see Controller)
    base        with a Python controller: a registered controller whose wrench demand the Python
                controller's output is added to (a residual)
    seed        the sensors' noise (a whole number)
    engine      "native" or "mujoco"
    log         keep the log (at simulation.log_rate); False saves the memory
    params      a Params to fly instead of preset/config/set/sensing

    A named controller runs with the GIL released; a Python controller is called once per
    control period (1 / controller.rate_inner).
    """
    p = _params(params, scenario, preset, config, set, sensing, allow_unsafe_gains)
    out = _core.run_mission(p._p, controller, base=base, engine=engine, seed=seed, log=log)
    return Result(out["metrics_json"], out["log"], p)


def _runs_dict(text):
    rows = list(_csv.reader(_io.StringIO(text)))
    header, body = rows[0], rows[1:]
    out = {}
    for i, name in enumerate(header):
        col = [r[i] for r in body]
        if name in ("status", "reason"):
            out[name] = col
        else:
            out[name] = _np.array([float(x) if x not in ("", "null") else _np.nan for x in col])
    return out


class MonteCarloResult:
    """A Monte Carlo campaign.

    summary  dict with the keys of the campaign's summary.json (success rate, percentiles, ...)
    runs     dict of the columns of runs.csv: numpy arrays (sampled parameters and metrics; NaN
             where runs.csv is empty), lists of str for "status" and "reason"
    ranges   the sampling ranges used, as YAML text
    """

    def __init__(self, out):
        self.summary = _json.loads(out["summary_json"])
        self.runs = _runs_dict(out["runs_csv"])
        self.ranges = out["ranges_yaml"]

    def __repr__(self):
        s = self.summary
        return f"MonteCarloResult(runs={len(self.runs['index'])}, success_rate={s.get('success_rate')})"


def montecarlo(scenario="cut", runs=100, controller="ndo_nftsm", *, threads=None, seed=0, ranges=None,
               range_files=None, preset=None, config=None, set=None, sensing=None, engine="native", params=None):
    """Runs a campaign as `amfce montecarlo` does, on `threads` threads (default: all cores) with
    the GIL released, and returns a MonteCarloResult. Run i of seed S is the same run whatever the
    thread count.

    ranges       sampling ranges to override: {"wind_speed_max": 0, ...} or ["wind_speed_max=0"]
    range_files  YAML files of ranges, applied before `ranges`

    Ctrl-C stops the campaign (the runs in flight finish) and raises KeyboardInterrupt; the finished
    runs are not returned (the CLI's `amfce montecarlo` writes them).
    """
    p = _params(params, scenario, preset, config, set, sensing)
    if not isinstance(controller, str):
        raise InputError("controller: a campaign flies a registered controller (a name); step a Python "
                         "controller with amfce.Simulation")
    return MonteCarloResult(_core.montecarlo(p._p, controller, int(runs), threads=threads, seed=seed,
                                             range_files=range_files, ranges=ranges, engine=engine))


class Controller:
    """What a Python controller looks like (subclassing is optional; any object with `update` will do).

    reset(state, rotor_speeds)  at the start of a run: the state (State) and the rotors' speeds
                                (numpy array of 6, rad/s: 4 main rotors, 2 ducts)
    update(state, reference)    once per control period: the estimate the controller reads
                                (State) and the reference (Reference, with .mode "free_flight" or
                                "cutting"); returns either
                                  6 rotor speeds (rad/s), or
                                  a wrench demand [F_t, F_h, U_x, U_y, U_z] for the allocator:
                                  F_t (N) main-rotor lift along -Z_B, F_h (N) duct thrust along
                                  +X_B, U (N m, B) about the CoM in free flight and about the
                                  saw-tree contact point while cutting.
    """

    def reset(self, state, rotor_speeds):
        pass

    def update(self, state, reference):
        raise NotImplementedError


class Simulation:
    """A mission stepped from Python.

        sim = amfce.Simulation("hover", controller=MyController())
        while not sim.step():
            x = sim.truth.p            # or sim.estimate, sim.reference, sim.phase, sim.mode, ...
        metrics = sim.finish()

    controller  a registered name, a Python controller (see Controller), or "command": the
                command is whatever was last given to `sim.command = [...]` (5 wrench values, or
                6 rotor speeds; with `base`, a wrench residual)
    base        a registered controller under a Python controller or "command" (residual)
    Other arguments as for run(). The first step() (or reset()) starts the run.

    Reading (between steps): time (s), ended, truth and estimate (State), reference
    (Reference), phase and mode (str), rotor_speeds and rotor_commands (rad/s), demand
    (the wrench demanded of the allocator), saturation, contact_detected, cut (dict),
    control_period (s), control_steps.
    """

    def __init__(self, scenario="cut", controller="ndo_nftsm", *, base=None, preset=None, config=None, set=None,
                 sensing=None, seed=0, engine="native", log=False, params=None, allow_unsafe_gains=False):
        self.params = _params(params, scenario, preset, config, set, sensing, allow_unsafe_gains)
        self._s = _core.Simulation(self.params._p, controller, base=base, engine=engine, seed=seed, log=log)
        self._controller = controller  # kept alive with the simulation

    def reset(self, seed=None):
        """Back to the scenario start (with a new sensor-noise seed if given)."""
        self._s.reset(seed)

    def step(self, n=1):
        """Advances up to n control periods; returns True once the run has ended."""
        return self._s.step(n)

    @property
    def command(self):
        raise AttributeError("command is write-only")

    @command.setter
    def command(self, values):
        self._s.set_command([float(x) for x in values])

    def metrics(self):
        """The metrics so far (the keys of metrics.json)."""
        return _json.loads(self._s.metrics_json())

    def finish(self):
        """Ends the run (a run not yet ended ends as failed) and returns its metrics."""
        return _json.loads(self._s.finish_json())

    @property
    def log(self):
        """The log so far as a dict of numpy arrays (None unless log=True)."""
        return _log_dict(self._s.log())

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._s, name)


from . import env  # noqa: E402  (the environment uses the names above)
