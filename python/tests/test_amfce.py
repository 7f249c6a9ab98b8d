"""The Python module against the command line and against physics: the same run gives the same
metrics and log, a Python PD controller hovers, the environment survives random actions and
resets without growing, and bad input raises exceptions (never a crash)."""

import csv
import json
import math
import os
import subprocess
import tempfile
import threading
import time

import numpy as np
import pytest

import amfce
from amfce.env import CutEnv

AMFCE = os.environ.get("AMFCE_BINARY", "amfce")


def cli(*args):
    return subprocess.run([AMFCE, *args], capture_output=True, text=True, check=False)


def without_wall_time(m):
    m = dict(m)
    m.pop("wall_time_s")
    return m


def test_run_equals_the_cli_metrics_and_log_exactly():
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "run")
        p = cli("run", "cut", "--set", "vehicle.mass=19.5", "--seed", "3", "--out", out, "--quiet")
        assert p.returncode == 0, p.stderr
        with open(os.path.join(out, "metrics.json")) as f:
            cli_metrics = json.load(f)
        with open(os.path.join(out, "log.csv")) as f:
            rows = list(csv.reader(f))
    r = amfce.run("cut", controller="ndo_nftsm", set={"vehicle.mass": 19.5}, seed=3)
    assert without_wall_time(r.metrics) == without_wall_time(cli_metrics)
    assert r.metrics["status"] == "completed" and r.metrics["cut"]["completed"] is True
    header, body = rows[0], np.array(rows[1:], dtype=float)
    assert header == [c["name"] for c in amfce.log_columns()]
    assert r.log_array.shape == body.shape
    # log.csv prints 9 significant digits; the arrays hold the doubles themselves.
    np.testing.assert_allclose(r.log_array, body, rtol=5e-9, atol=1e-300)
    np.testing.assert_allclose(r.log["x"], body[:, header.index("x")], rtol=5e-9, atol=1e-300)


def test_stepping_to_the_end_equals_run():
    sim = amfce.Simulation("hover", controller="pid", seed=1)
    steps = 0
    while not sim.step(7):
        steps += 1
        assert sim.phase in ("takeoff", "free_flight", "landing")
    stepped = sim.finish()
    whole = amfce.run("hover", controller="pid", seed=1, log=False).metrics
    assert without_wall_time(stepped) == without_wall_time(whole)
    assert steps > 100


def test_params_validation_and_reading():
    p = amfce.load_params("cut", set={"vehicle.mass": 19.5, "controller.observer": False})
    assert p["vehicle.mass"] == 19.5
    assert p["controller.observer"] is False
    assert p.to_dict()["vehicle"]["mass"] == 19.5
    assert "mass: 19.5" in p.yaml()
    assert p.scenario == "cut" and p.preset == "default"
    assert amfce.load_params(set=["vehicle.mass=20"])["vehicle.mass"] == 20.0
    with pytest.raises(KeyError):
        p["vehicle.nope"]
    # The CLI's messages: key, value, rule; a spelling hint for a mistyped key.
    with pytest.raises(amfce.InputError, match=r"key 'vehicle.mass' = -1: must be > 0"):
        amfce.load_params(set={"vehicle.mass": -1})
    with pytest.raises(amfce.InputError, match=r"vehicle.mas.*vehicle.mass"):
        amfce.load_params(set={"vehicle.mas": 19})
    with pytest.raises(amfce.InputError, match="scenario"):
        amfce.run("no_such_scenario")
    with pytest.raises(amfce.InputError, match="preset"):
        amfce.load_params(preset="fast")
    with pytest.raises(amfce.InputError, match="nope.yaml"):
        amfce.load_params(config="nope.yaml")
    assert issubclass(amfce.InputError, ValueError)


def test_bad_arguments_raise_and_never_crash():
    with pytest.raises(amfce.InputError, match="controller.*must be one of: ndo_nftsm"):
        amfce.run("hover", controller="ndo_nftms")
    with pytest.raises(amfce.InputError, match="engine"):
        amfce.run("hover", engine="bullet")
    for seed in (-1, 2**64, 1.5, "0"):
        with pytest.raises(amfce.InputError, match="seed"):
            amfce.run("hover", seed=seed)
    with pytest.raises(amfce.InputError, match="runs"):
        amfce.montecarlo("hover", runs=0)
    with pytest.raises(amfce.InputError, match="wind_speed_maxx"):
        amfce.montecarlo("hover", runs=1, ranges={"wind_speed_maxx": 1})
    with pytest.raises(amfce.InputError, match="update"):
        amfce.Simulation("hover", controller=object())
    with pytest.raises(amfce.InputError, match="base"):
        amfce.Simulation("hover", controller="pid", base="pid")

    class Wrong:
        def update(self, state, ref):
            return [1.0, 2.0]

    with pytest.raises(amfce.InputError, match="must be 6 rotor speeds"):
        amfce.run("hover", controller=Wrong())

    class NotFinite:
        def update(self, state, ref):
            return [math.nan] * 5

    with pytest.raises(amfce.InputError, match="not finite"):
        amfce.run("hover", controller=NotFinite())

    class Raises:
        def __init__(self):
            self.calls = 0

        def update(self, state, ref):
            self.calls += 1
            if self.calls == 50:
                raise ZeroDivisionError("inside the controller")
            return [2000.0] * 4 + [0.0, 0.0]

    c = Raises()
    sim = amfce.Simulation("hover", controller=c)
    with pytest.raises(ZeroDivisionError, match="inside the controller"):
        sim.step(100)
    with pytest.raises(RuntimeError, match="reset"):
        sim.step()
    sim.reset()  # a consistent start again
    assert sim.time == 0.0
    sim.step(10)
    assert sim.control_steps == 10
    with pytest.raises(amfce.InputError, match="command"):
        sim.command = [0.0] * 5  # not a "command" simulation


class PythonPd(amfce.Controller):
    """Position PD with an altitude integral and an attitude PD into a wrench for the allocator."""

    def __init__(self, params):
        tree = params.to_dict()
        self.m = tree["vehicle"]["mass"]
        self.g = tree["environment"]["gravity"]
        self.J = np.array(tree["vehicle"]["inertia"])
        self.z_int = 0.0
        self.dt = 1.0 / tree["controller"]["rate_inner"]

    def reset(self, state, rotor_speeds):
        assert rotor_speeds.shape == (6,)
        self.z_int = 0.0

    def update(self, s, r):
        e_p, e_v = r.p - s.p, r.v - s.v
        self.z_int = np.clip(self.z_int + 0.5 * e_p[2] * self.dt, -2.0, 2.0)
        a = r.a + 2.25 * e_p + 2.7 * e_v + np.array([0.0, 0.0, self.z_int])
        phi, theta, psi = s.euler
        F_t = self.m * (self.g - a[2]) / max(math.cos(phi) * math.cos(theta), 0.5)
        c, sn = math.cos(psi), math.sin(psi)
        u1, u2 = c * a[0] + sn * a[1], -sn * a[0] + c * a[1]  # into the heading frame (eq 39)
        phi_d = math.asin(np.clip(self.m * u2 / F_t, -0.5, 0.5))
        theta_d = -math.asin(np.clip(self.m * u1 / (F_t * math.cos(phi_d)), -0.5, 0.5))
        err = np.array([phi_d - phi, theta_d - theta, (r.psi - psi + math.pi) % (2 * math.pi) - math.pi])
        kp, kd = np.array([36.0, 36.0, 9.0]), np.array([9.6, 9.6, 5.4])
        U = self.J * (kp * err + kd * (np.array([0.0, 0.0, r.psi_dot]) - s.omega))
        return [F_t, 0.0, U[0], U[1], U[2]]


def test_a_python_pd_controller_hovers():
    params = amfce.load_params("hover")
    r = amfce.run(controller=PythonPd(params), params=params, log=True)
    m = r.metrics
    assert m["status"] == "completed", m["reason"]
    assert m["controller"] == "python"
    # Steps of 0.5 m and a 30 deg yaw step: tracked within a few cm rms, never tilted far.
    assert m["phases"]["free_flight"]["pos_rms_m"] < 0.15
    assert m["att_max_deg"] < 20.0
    # At the end of the hold before landing it sits at its reference.
    t = r.log["t"]
    airborne = (r.log["phase"] == 1)
    assert airborne.any()
    last = np.where(airborne)[0][-1]
    assert abs(r.log["z"][last] - r.log["z_ref"][last]) < 0.05, (t[last], r.log["z"][last])


def test_held_command_rotor_speeds_and_residual():
    # Rotor speeds straight to the engine: below hover speed the vehicle stays on the ground.
    sim = amfce.Simulation("hover", controller="command")
    sim.command = [500.0] * 4 + [0.0, 0.0]
    sim.step(1)
    z0 = sim.truth.p[2]  # m, NED: the CoM above the ground on the landing gear
    sim.step(500)
    np.testing.assert_allclose(sim.rotor_commands, [500.0] * 4 + [0.0, 0.0])
    assert sim.truth.p[2] > z0 - 1e-3  # not lifted (it settles on the gear by mm)
    sim.command = [2300.0] * 4 + [0.0, 0.0]  # above hover speed: it climbs
    sim.step(500)
    assert sim.truth.p[2] < z0 - 0.1 and sim.truth.v[2] < -0.5
    # A zero residual on ndo_nftsm flies ndo_nftsm exactly.
    base = amfce.Simulation("hover", controller="ndo_nftsm", seed=2)
    res = amfce.Simulation("hover", controller="command", base="ndo_nftsm", seed=2)
    base.step(3000)
    res.step(3000)
    np.testing.assert_array_equal(base.truth.p, res.truth.p)
    with pytest.raises(amfce.InputError, match="5"):
        res.command = [0.0] * 6


def test_montecarlo_matches_the_cli_and_releases_the_gil():
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "mc")
        p = cli("montecarlo", "hover", "--runs", "4", "--threads", "2", "--seed", "5", "--out", out, "--quiet")
        assert p.returncode == 0, p.stderr
        with open(os.path.join(out, "summary.json")) as f:
            cli_summary = json.load(f)
        with open(os.path.join(out, "runs.csv")) as f:
            cli_runs = f.read()
    r = amfce.montecarlo("hover", runs=4, threads=2, seed=5)
    for k in ("wall_time_s", "runs_per_s"):
        cli_summary.pop(k, None)
        r.summary.pop(k, None)
    assert r.summary == cli_summary
    assert r.runs["status"] == [row.split(",")[21] for row in cli_runs.strip().split("\n")[1:]]
    np.testing.assert_array_equal(r.runs["index"], [0, 1, 2, 3])
    assert len(r.runs["mass_scale"]) == 4


def ticks_while(fn):
    """How often the calling thread ran Python code while fn ran in another thread: with the GIL
    held for the whole call this stays near 1."""
    done = threading.Event()
    result = {}

    def worker():
        try:
            result["value"] = fn()
        finally:
            done.set()

    t = threading.Thread(target=worker)
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    return ticks, result.get("value")


def test_runs_and_campaigns_release_the_gil():
    ticks, r = ticks_while(lambda: amfce.montecarlo("cut", runs=6, threads=1, seed=1))
    assert len(r.runs["index"]) == 6
    assert ticks >= 20, ticks
    ticks, r = ticks_while(lambda: [amfce.run("cut", log=False) for _ in range(3)])
    assert ticks >= 20, ticks


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.parametrize("action", ["residual", "wrench"])
def test_environment_survives_random_steps_and_resets_without_growing(action):
    env = CutEnv(action=action)
    assert env.observation_space.shape == (14,) and env.action_space.shape == (5,)
    obs, info = env.reset(seed=0)
    assert obs.shape == (14,) and np.all(np.isfinite(obs))
    assert info["phase"] == "takeoff"

    def run(n):
        resets = 0
        for _ in range(n):
            a = env.action_space.sample()
            assert env.action_space.contains(a)
            obs, reward, terminated, truncated, info = env.step(a)
            assert np.all(np.isfinite(obs)) and math.isfinite(reward)
            if terminated or truncated:
                assert info["status"] in ("completed", "crashed", "diverged", "failed")
                env.reset(seed=resets)
                resets += 1
        return resets

    run(1000)  # warm up the allocator's and numpy's caches
    before = rss_bytes()
    resets = run(10000)
    growth = rss_bytes() - before
    assert growth < 8 * 2**20, f"{growth / 2**20:.1f} MiB after 10,000 steps and {resets} resets"
    if action == "wrench":
        assert resets > 5  # random wrenches crash: the resets were exercised
    env.close()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(5))


def test_environment_with_zero_residual_cuts_the_branch():
    env = CutEnv(action="residual", frame_skip=20)
    env.reset(seed=0)
    total, through = 0.0, False
    while True:
        obs, reward, terminated, truncated, info = env.step(np.zeros(5))
        total += reward
        through = through or info["cut_progress"] >= 1.0
        if terminated or truncated:
            break
    assert info["status"] == "completed"
    assert info["metrics"]["cut"]["completed"] is True
    assert through and total > 100.0


def test_the_python_example_flies_the_cut_and_plots_it():
    script = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python", "fly_cut.py")
    with tempfile.TemporaryDirectory() as d:
        png = os.path.join(d, "cut.png")
        p = subprocess.run(["/usr/bin/python3", script, "--out", png], capture_output=True, text=True, check=False,
                           env=dict(os.environ, MPLBACKEND="Agg"))
        assert p.returncode == 0, p.stdout + p.stderr
        assert "cut: through" in p.stdout
        with open(png, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_numpy_values_are_numbers_and_a_busy_simulation_refuses_calls():
    # numpy scalars wherever numbers go
    p = amfce.load_params(set={"vehicle.mass": np.float64(19.5), "controller.observer": np.bool_(False),
                               "controller.rate_inner": np.int64(1000)})
    assert p["vehicle.mass"] == 19.5 and p["controller.observer"] is False and p["controller.rate_inner"] == 1000.0
    m = amfce.run("hover", seed=np.uint64(4), log=False).metrics
    assert m["seed"] == 4
    with pytest.raises(amfce.InputError, match="threads"):
        amfce.montecarlo("hover", runs=1, threads=1.5)

    # the controller calling back into its own simulation while it steps
    holder = {}

    class CallsBack:
        def update(self, state, ref):
            holder["sim"].step()
            return [0.0] * 6

    sim = amfce.Simulation("hover", controller=CallsBack())
    holder["sim"] = sim
    with pytest.raises(RuntimeError, match="busy"):
        sim.step()
    sim.reset()  # usable again
    assert sim.time == 0.0

    # a second thread while a long step runs with the GIL released
    long_sim = amfce.Simulation("cut", controller="pid")
    errors = []

    def reader():
        time.sleep(0.01)
        try:
            long_sim.truth
        except RuntimeError as e:
            errors.append(str(e))

    t = threading.Thread(target=reader)
    t.start()
    long_sim.step(60000)
    t.join()
    assert errors and "busy" in errors[0]


def test_environment_episodes_draw_new_noise_unless_seeded():
    env = CutEnv(frame_skip=50)
    first = [env.reset(seed=3)[0] for _ in range(1)][0]
    env.step(np.zeros(5))
    a = env.step(np.zeros(5))[0]
    env.reset(seed=3)
    env.step(np.zeros(5))
    b = env.step(np.zeros(5))[0]
    np.testing.assert_array_equal(a, b)  # the same seed: the same episode
    env.reset()
    env.step(np.zeros(5))
    c = env.step(np.zeros(5))[0]
    assert not np.array_equal(a, c)  # no seed: new noise
    assert first.shape == (14,)


def test_segment_and_fault_types_name_their_keys():
    segs = {t["name"]: t for t in amfce.segment_types()}
    assert list(segs)[:8] == ["takeoff", "hold", "goto", "step", "circle", "saw", "cut", "land"]
    goto = {k["key"]: k for k in segs["goto"]["keys"]}
    assert list(goto) == ["position", "yaw_deg", "duration"]
    assert goto["position"]["required"] and not goto["duration"]["required"]
    assert goto["position"]["unit"] == "m" and goto["yaw_deg"]["unit"] == "deg"
    assert "must be" in goto["duration"]["rule"]
    faults = {t["name"]: t for t in amfce.fault_types()}
    assert "rotor_loss" in faults and "dropped_step" in faults
    assert [k["key"] for k in faults["rotor_loss"]["keys"]] == ["rotor", "loss", "duration"]
