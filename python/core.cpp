// amfce._core: the C++ library for Python (pybind11). The Python-facing names and their
// documentation are in python/amfce/__init__.py, which wraps these into the public API
// (docs/python.md); this file only converts and forwards.
//
// Units and frames are the library's: SI, earth frame E north-east-down, body frame B
// front-right-down, quaternions [w, x, y, z] of R_EB (body -> earth).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <charconv>
#include <cstring>
#include <limits>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "amfce/control/cascade_common.hpp"
#include "amfce/control/controller_registry.hpp"
#include "amfce/io/campaign_io.hpp"
#include "amfce/io/log_schema.hpp"
#include "amfce/io/param_io.hpp"
#include "amfce/io/results.hpp"
#include "amfce/io/setup.hpp"
#include "amfce/sim/fault_spec.hpp"
#include "amfce/sim/montecarlo.hpp"
#include "amfce/sim/segment.hpp"
#include "amfce/sim/scenario.hpp"
#include "amfce/sim/simulation.hpp"

namespace py = pybind11;
using namespace amfce;

namespace {

/// Bad input (parameters, scenario, names, values): the library's one-line messages, one per
/// line. Raised in Python as amfce.InputError (a ValueError).
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string joinErrors(const std::vector<std::string>& errors) {
  std::string out;
  for (const std::string& e : errors) {
    // The command line's "error: " prefix is the exception's type here.
    std::string line = e.rfind("error: ", 0) == 0 ? e.substr(7) : e;
    // "--set: key ..." is the `set` argument here (and --config the `config` one).
    if (line.rfind("--", 0) == 0) line = line.substr(2);
    out += (out.empty() ? "" : "\n") + line;
  }
  return out;
}

// --- parameters -------------------------------------------------------------------------

/// The shortest text that reads back as `x` (what --set would carry for a float).
std::string numberText(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

/// A numpy bool (numpy.bool_: its dtype's kind is "b").
bool isNumpyBool(const py::handle& v) {
  return py::hasattr(v, "dtype") && py::str(v.attr("dtype").attr("kind")).cast<std::string>() == "b";
}

/// An integer (Python's, or numpy's: anything with __index__, but not a bool), or nullopt.
std::optional<py::int_> asIndex(const py::handle& v) {
  if (py::isinstance<py::bool_>(v) || isNumpyBool(v)) return std::nullopt;
  if (py::isinstance<py::int_>(v)) return v.cast<py::int_>();
  if (py::isinstance<py::float_>(v) || !py::hasattr(v, "__index__")) return std::nullopt;
  return py::module_::import("operator").attr("index")(v).cast<py::int_>();
}

/// A `set` value as the text `--set KEY=VALUE` would carry: Python's or numpy's bools, integers
/// and floats, strings, and lists of numbers (3-vectors).
std::string setText(const std::string& key, const py::handle& v) {
  if (py::isinstance<py::bool_>(v) || isNumpyBool(v)) return py::bool_(v.cast<py::object>()).cast<bool>() ? "true" : "false";
  if (const auto i = asIndex(v)) return py::repr(*i).cast<std::string>();
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (py::isinstance<py::float_>(v) || py::hasattr(v, "__float__"))
    return numberText(PyFloat_AsDouble(py::float_(v.cast<py::object>()).ptr()));
  if (py::isinstance<py::sequence>(v)) {
    std::string out = "[";
    for (const py::handle& x : v.cast<py::sequence>()) out += (out.size() > 1 ? ", " : "") + setText(key, x);
    return out + "]";
  }
  throw InputError("set: key '" + key + "' = " + py::repr(v).cast<std::string>() +
                   ": must be a number, a bool, a string or a list of numbers");
}

std::vector<std::string> setList(const py::object& set) {
  std::vector<std::string> out;
  if (set.is_none()) return out;
  if (py::isinstance<py::dict>(set)) {
    for (const auto& kv : set.cast<py::dict>()) {
      const std::string key = py::str(kv.first).cast<std::string>();
      out.push_back(key + "=" + setText(key, kv.second));
    }
    return out;
  }
  if (py::isinstance<py::str>(set)) return {set.cast<std::string>()};
  for (const py::handle& x : set.cast<py::sequence>()) out.push_back(py::str(x).cast<std::string>());
  return out;
}

std::vector<std::string> pathList(const py::object& files) {
  std::vector<std::string> out;
  if (files.is_none()) return out;
  const py::object fspath = py::module_::import("os").attr("fspath");
  if (py::isinstance<py::str>(files) || py::hasattr(files, "__fspath__")) return {fspath(files).cast<std::string>()};
  for (const py::handle& f : files.cast<py::sequence>()) out.push_back(fspath(f).cast<std::string>());
  return out;
}

struct SetupArgs {
  std::optional<std::string> scenario;
  std::optional<std::string> preset;
  py::object config = py::none();
  py::object set = py::none();
  std::optional<std::string> sensing;
  bool allow_unsafe_gains = false;
};

std::shared_ptr<Setup> resolve(const SetupArgs& a, const std::string& default_scenario) {
  SetupRequest req;
  req.scenario = a.scenario.value_or("");
  req.default_scenario = default_scenario;
  req.preset = a.preset.value_or("default");
  req.preset_given = a.preset.has_value();
  req.config_files = pathList(a.config);
  req.sets = setList(a.set);
  req.sensing = a.sensing.value_or("");
  req.allow_unsafe_gains = a.allow_unsafe_gains;
  auto s = std::make_shared<Setup>();
  const std::vector<std::string> errors = resolveSetup(req, *s);
  if (!errors.empty()) throw InputError(joinErrors(errors));
  return s;
}

/// The parameter tree as nested dicts of numbers, bools, strings and 3-lists.
struct DictVisitor {
  py::dict d;
  void leaf(std::string_view name, py::object v) { d[py::str(std::string(name))] = std::move(v); }
  void field(std::string_view name, double& x, const FieldInfo& = {}) { leaf(name, py::float_(x)); }
  void field(std::string_view name, int& x, const FieldInfo& = {}) { leaf(name, py::int_(x)); }
  void field(std::string_view name, bool& x, const FieldInfo& = {}) { leaf(name, py::bool_(x)); }
  void field(std::string_view name, std::string& x, const FieldInfo& = {}) { leaf(name, py::str(x)); }
  void field(std::string_view name, Vec3& x, const FieldInfo& = {}) {
    leaf(name, py::cast(std::vector<double>{x.x(), x.y(), x.z()}));
  }
  template <class G>
  void group(std::string_view name, G& g) {
    DictVisitor sub;
    g.visit(sub);
    leaf(name, std::move(sub.d));
  }
};

class PyParams {
 public:
  explicit PyParams(std::shared_ptr<Setup> s) : s_(std::move(s)) {}
  std::string yaml() const { return dumpYaml(s_->config); }
  py::dict toDict() const {
    DictVisitor v;
    Config c = s_->config;
    c.visit(v);
    return v.d;
  }
  std::string scenario() const { return s_->scenario.name; }
  std::string preset() const { return s_->preset; }
  std::vector<std::string> warnings() const { return s_->warnings; }
  const std::shared_ptr<Setup>& setup() const { return s_; }

 private:
  std::shared_ptr<Setup> s_;
};

// --- state, reference, controllers --------------------------------------------------------

py::array_t<double> vec(const double* x, py::ssize_t n) {
  py::array_t<double> a(n);
  std::copy(x, x + n, a.mutable_data());
  return a;
}
py::array_t<double> vec3(const Vec3& x) { return vec(x.data(), 3); }

/// A rigid-body state (the truth or the estimate) as the controller and the user read it.
struct PyState {
  RigidBodyState s;
  py::array_t<double> p() const { return vec3(s.p_EB_E); }
  py::array_t<double> v() const { return vec3(s.v_EB_E); }
  py::array_t<double> q() const {
    const double w[4] = {s.q_EB.w(), s.q_EB.x(), s.q_EB.y(), s.q_EB.z()};
    return vec(w, 4);
  }
  py::array_t<double> omega() const { return vec3(s.omega_B); }
  py::array_t<double> euler() const {
    const Euler e = eulerFromQuaternion(s.q_EB);
    const double x[3] = {e.phi, e.theta, e.psi};
    return vec(x, 3);
  }
  py::array_t<double> R() const {
    const Mat3 R = s.q_EB.toRotationMatrix();
    py::array_t<double> a({3, 3});
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) a.mutable_at(i, j) = R(i, j);
    return a;
  }
};

struct PyReference {
  Reference r;
  FlightMode mode = FlightMode::FreeFlight;
  py::array_t<double> p() const { return vec3(r.p_E); }
  py::array_t<double> v() const { return vec3(r.v_E); }
  py::array_t<double> a() const { return vec3(r.a_E); }
  const char* modeName() const { return mode == FlightMode::Cutting ? "cutting" : "free_flight"; }
};

/// A controller whose command comes from outside the library (a Python object, or a command
/// held by the caller): rotor speeds (6, rad/s) or a wrench demand [F_t, F_h, U_x, U_y, U_z]
/// (N, N, N m; U about the CoM in free flight, about the contact point while cutting) for the
/// allocator (eq 31-33). It reports what the library's controllers report: its model of the
/// rotors' force (the contact detector reads it) and the channel models (the logged true
/// disturbance).
class ExternalController : public Controller {
 public:
  ExternalController(const Config& cfg, std::unique_ptr<Controller> base)
      : model_(cfg.controller, cfg.plant), base_(std::move(base)) {
    lag_.configure(model_.airframe, model_.dt);
  }
  void reset(const RigidBodyState& s, const RotorVec& w) override {
    mode_ = FlightMode::FreeFlight;
    lag_.reset(w);
    out_ = ControlOutput{};
    out_.demand = model_.allocator.wrenchOf(w.cwiseProduct(w), AllocationMode::FreeFlight);
    if (base_) base_->reset(s, w);
  }
  void setMode(FlightMode m) override {
    mode_ = m;
    if (base_) base_->setMode(m);
  }
  void setLanded(bool landed) override {
    if (base_) base_->setLanded(landed);
  }
  const ControlOutput& update(const RigidBodyState& s, const Reference& ref) override {
    const CascadeFrame f = makeFrame(model_, s, mode_);
    const ControlOutput* base = base_ ? &base_->update(s, ref) : nullptr;
    int n = 0;
    const double* c = command(s, ref, n);
    if (n == kRotors && base == nullptr) {
      RotorVec w;
      for (int k = 0; k < kRotors; ++k) w[k] = std::max(c[k], 0.0);
      out_.allocation = AllocationResult{};
      out_.allocation.w_sq = w.cwiseProduct(w);
      out_.allocation.w_cmd = w;
      out_.allocation.achieved = model_.allocator.wrenchOf(out_.allocation.w_sq, f.amode);
      out_.demand = out_.allocation.achieved;
    } else {
      AllocationInput d{c[0], c[1], Vec3(c[2], c[3], c[4])};
      if (base != nullptr) {  // a residual on the base controller's demand
        d.F_t += base->demand.F_t;
        d.F_h += base->demand.F_h;
        d.U_B += base->demand.U_B;
      }
      out_.demand = d;
      out_.allocation = model_.allocator.allocate(d, f.amode);
    }
    out_.w_cmd = out_.allocation.w_cmd;
    out_.att_ref = base != nullptr ? base->att_ref : f.e;  // none of its own: the present attitude
    out_.d_hat = base != nullptr ? base->d_hat : ChannelVec{};
    out_.mode = mode_;
    const AllocationInput applied = lag_.applied(model_.allocator, out_.w_cmd, f.amode);
    out_.thrust_applied_B = Vec3(applied.F_h, 0.0, -applied.F_t);
    const Vec3 F_E = f.R_EB * out_.thrust_applied_B;
    const Vec3 G = couplingTerms(f.rate, f.J);
    for (int i = 0; i < 3; ++i) {
      out_.channel[i] = ChannelModel{f.J[i], G[i], applied.U_B[i] + f.tau_g[i], f.rate[i]};
      out_.channel[kX + i] =
          ChannelModel{model_.mass, i == 2 ? -model_.mass * model_.gravity : 0.0, F_E[i], s.v_EB_E[i]};
    }
    lag_.advance();
    return out_;
  }
  FlightMode mode() const { return mode_; }
  bool hasBase() const { return base_ != nullptr; }

 protected:
  /// The command of this step: n = 6 rotor speeds or n = 5 wrench values (a residual with a base).
  virtual const double* command(const RigidBodyState& s, const Reference& ref, int& n) = 0;

 private:
  CascadeModel model_;
  std::unique_ptr<Controller> base_;
  RotorLagModel lag_;
  FlightMode mode_ = FlightMode::FreeFlight;
  ControlOutput out_{};
};

/// The command is set by the caller between steps (Simulation.command; the environment's action).
class HeldCommandController final : public ExternalController {
 public:
  using ExternalController::ExternalController;
  const char* name() const override { return "command"; }
  void set(const std::vector<double>& c) {
    if (c.size() != 5 && !(c.size() == 6 && !hasBase()))
      throw InputError("command: " + std::to_string(c.size()) + " values: must be 5 (wrench [F_t, F_h, U_x, U_y, U_z]" +
                       std::string(hasBase() ? ", a residual on the base controller's demand)" : ") or 6 (rotor speeds, rad/s)"));
    for (double x : c)
      if (!std::isfinite(x)) throw InputError("command: a value is not finite");
    n_ = static_cast<int>(c.size());
    std::copy(c.begin(), c.end(), c_.begin());
  }

 protected:
  const double* command(const RigidBodyState&, const Reference&, int& n) override {
    n = n_;
    return c_.data();
  }

 private:
  std::array<double, 6> c_{};
  int n_ = 5;  // zero wrench (with a base: no residual)
};

/// The command comes from a Python object's update(state, reference) (docs/python.md).
class PythonController final : public ExternalController {
 public:
  PythonController(const Config& cfg, std::unique_ptr<Controller> base, py::object obj)
      : ExternalController(cfg, std::move(base)), obj_(std::move(obj)) {
    if (!py::hasattr(obj_, "update")) throw InputError("controller: the object has no update(state, reference) method");
    update_ = obj_.attr("update");
    if (py::hasattr(obj_, "reset")) reset_ = obj_.attr("reset");
  }
  const char* name() const override { return "python"; }
  void reset(const RigidBodyState& s, const RotorVec& w) override {
    ExternalController::reset(s, w);
    if (reset_) reset_(PyState{s}, vec(w.data(), kRotors));
  }

 protected:
  const double* command(const RigidBodyState& s, const Reference& ref, int& n) override {
    const py::object r = update_(PyState{s}, PyReference{ref, mode()});
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(r);
    const py::ssize_t size = a ? a.size() : -1;
    if (!a || a.ndim() != 1 || (size != 5 && !(size == 6 && !hasBase())))
      throw InputError("controller.update returned " + py::repr(r).cast<std::string>() +
                       ": must be 6 rotor speeds (rad/s) or a wrench [F_t, F_h, U_x, U_y, U_z] (N, N m)" +
                       (hasBase() ? " (with a base controller: a wrench residual, 5 values)" : ""));
    for (py::ssize_t k = 0; k < size; ++k) {
      c_[static_cast<std::size_t>(k)] = a.at(k);
      if (!std::isfinite(a.at(k))) throw InputError("controller.update returned a value that is not finite");
    }
    n = static_cast<int>(size);
    return c_.data();
  }

 private:
  py::object obj_, update_, reset_;
  std::array<double, 6> c_{};
};

// --- runs ---------------------------------------------------------------------------------

py::array_t<double> logArray(const CsvLog& log) {
  const auto& rows = log.rows();
  py::array_t<double> a({static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(kLogColumns)});
  if (!rows.empty()) std::memcpy(a.mutable_data(), rows.data(), rows.size() * sizeof(LogRow));
  return a;
}

std::uint64_t toSeed(const py::object& seed) {
  if (seed.is_none()) return 0;
  const auto i = asIndex(seed);
  const std::string rule = ": must be a whole number in [0, 2^64 - 1]";
  if (!i) throw InputError("seed: key 'seed' = " + py::repr(seed).cast<std::string>() + rule);
  if (*i < py::int_(0) || *i > py::int_(std::numeric_limits<std::uint64_t>::max()))
    throw InputError("seed: key 'seed' = " + py::repr(*i).cast<std::string>() + rule);
  return i->cast<std::uint64_t>();
}

void checkEngine(const std::string& engine) {
  if (const std::string e = checkEngineName(engine, "engine"); !e.empty()) throw InputError(joinErrors({e}));
}

/// The controller by name (the registry) or a Python object; `base` (a name) under a Python
/// controller makes its output a residual on that controller's demand.
std::unique_ptr<Controller> makeAny(const py::object& controller, const std::optional<std::string>& base,
                                    const Config& cfg, std::string& name, bool& python) {
  auto named = [&cfg](const std::string& n, const char* key) {
    auto c = makeController(n, cfg);
    if (!c) {
      std::string known;
      for (const auto& k : controllerNames()) known += (known.empty() ? "" : ", ") + k;
      throw InputError(std::string(key) + ": key '" + key + "' = " + n + ": must be one of: " + known);
    }
    return c;
  };
  std::unique_ptr<Controller> b = base ? named(*base, "base") : nullptr;
  if (py::isinstance<py::str>(controller)) {
    name = controller.cast<std::string>();
    python = false;
    if (name == "command") return std::make_unique<HeldCommandController>(cfg, std::move(b));
    if (b) throw InputError("base: a base controller needs a Python controller or \"command\"");
    return named(name, "controller");
  }
  python = true;
  name = "python";
  return std::make_unique<PythonController>(cfg, std::move(b), controller);
}

/// A simulation the caller steps (Simulation in Python).
class PySimulation {
 public:
  PySimulation(const PyParams& params, const py::object& controller, const std::optional<std::string>& base,
               const std::string& engine, const py::object& seed, bool log)
      : setup_(params.setup()), truth_(setup_->config.truth()) {
    checkEngine(engine);
    seed_ = toSeed(seed);
    controller_ = makeAny(controller, base, setup_->config, controller_name_, python_);
    std::string error;
    auto eng = makeEngine(engine, truth_, error);
    if (!eng) throw InputError(joinErrors({error}));
    engine_name_ = engine;
    sim_ = std::make_unique<Simulation>(setup_->config, truth_, setup_->scenario.mission, *controller_, std::move(eng));
    sim_->setSeed(seed_);
    sim_->setFaults(setup_->scenario.faults);
    if (log) {
      log_ = std::make_unique<CsvLog>();
      sim_->setLogSink(log_.get());
    }
  }

  void reset(const py::object& seed) {
    const Busy busy(*this);
    if (!seed.is_none()) {
      seed_ = toSeed(seed);
      sim_->setSeed(seed_);
    }
    if (log_) {
      log_ = std::make_unique<CsvLog>();
      sim_->setLogSink(log_.get());
    }
    broken_ = true;  // until the reset (which calls the controller's reset) has gone through
    sim_->reset();
    broken_ = false;
  }

  bool step(long n) {
    if (n < 1) throw InputError("step: n = " + std::to_string(n) + ": must be a whole number >= 1");
    const Busy busy(*this);
    if (broken_) throw std::runtime_error("step: the last step raised an exception; call reset() first");
    if (sim_->ended()) return true;
    try {
      if (python_) return sim_->step(n).ended;
      py::gil_scoped_release release;
      return sim_->step(n).ended;
    } catch (...) {
      broken_ = true;  // the step stopped half way: only reset() makes the simulation consistent again
      throw;
    }
  }

  void setCommand(const std::vector<double>& c) {
    check();
    auto* h = dynamic_cast<HeldCommandController*>(controller_.get());
    if (h == nullptr) throw InputError("command: only a Simulation with controller=\"command\" takes a command");
    h->set(c);
  }

  std::string metricsJsonNow(bool final) {
    const Busy busy(*this);
    RunMetrics m = final ? sim_->finish() : sim_->metrics();
    return metricsJson(info(), m);
  }

  RunInfo info() const {
    return RunInfo{setup_->scenario.name, controller_name_, setup_->preset, engine_name_, seed_,
                   setup_->config.plant.sensing.profile, buildProvenance()};
  }

  py::object log() const {
    check();
    return log_ ? py::object(logArray(*log_)) : py::object(py::none());
  }
  /// The controller is a Python object (its steps need the GIL).
  bool pythonController() const { return python_; }
  /// For run_mission, which owns this object alone.
  Simulation& sim() { return *sim_; }
  /// For the readers: refused while a step runs (another thread, or the controller calling back).
  const Simulation& sim() const {
    check();
    return *sim_;
  }

 private:
  /// Marks a call that changes the simulation; a second one meanwhile is refused. The step
  /// releases the GIL (a C++ controller), so another Python thread may call in.
  struct Busy {
    explicit Busy(PySimulation& s) : s_(s) {
      if (s_.busy_.exchange(true)) throw std::runtime_error(kBusy);
    }
    ~Busy() { s_.busy_ = false; }
    PySimulation& s_;
  };
  static constexpr const char* kBusy =
      "Simulation is busy: a step is running (in another thread, or the controller called back into it)";
  void check() const {
    if (busy_) throw std::runtime_error(kBusy);
  }

  std::atomic<bool> busy_{false};
  std::shared_ptr<Setup> setup_;
  PlantParams truth_;
  std::unique_ptr<Controller> controller_;
  std::unique_ptr<Simulation> sim_;
  std::unique_ptr<CsvLog> log_;
  std::uint64_t seed_ = 0;
  std::string controller_name_, engine_name_;
  bool python_ = false;
  bool broken_ = false;
};

/// A whole mission, as `amfce run` flies it: metrics.json's text, the log and config.yaml's text.
py::dict runMission(const PyParams& params, const py::object& controller, const std::optional<std::string>& base,
                    const std::string& engine, const py::object& seed, bool log) {
  PySimulation s(params, controller, base, engine, seed, log);
  RunMetrics m;
  {
    std::optional<py::gil_scoped_release> release;
    if (!s.pythonController()) release.emplace();  // a Python controller needs the GIL at every step
    m = s.sim().run();
  }
  py::dict out;
  out["metrics_json"] = metricsJson(s.info(), m);
  out["log"] = s.log();
  return out;
}

/// A Monte Carlo campaign on `threads` threads with the GIL released; Ctrl-C stops it (the
/// finished runs are kept and KeyboardInterrupt is raised after).
py::dict monteCarlo(const PyParams& params, const std::string& controller, long runs, const py::object& threads_obj,
                    const py::object& seed, const py::object& range_files, const py::object& ranges_set,
                    const std::string& engine) {
  if (runs < 1 || runs > 1000000)
    throw InputError("runs: key 'runs' = " + std::to_string(runs) + ": must be a whole number in [1, 1000000]");
  long threads = static_cast<long>(std::max(1u, std::thread::hardware_concurrency()));
  if (!threads_obj.is_none()) {
    const auto i = asIndex(threads_obj);
    if (!i || *i < py::int_(1) || *i > py::int_(256))
      throw InputError("threads: key 'threads' = " + py::repr(threads_obj).cast<std::string>() +
                       ": must be a whole number in [1, 256]");
    threads = i->cast<long>();
  }
  if (threads < 1 || threads > 256)
    throw InputError("threads: key 'threads' = " + std::to_string(threads) + ": must be a whole number in [1, 256]");
  const std::uint64_t s = toSeed(seed);
  checkEngine(engine);
  const Setup& setup = *params.setup();
  if (!findController(controller)) {
    std::string known;
    for (const auto& k : controllerNames()) known += (known.empty() ? "" : ", ") + k;
    throw InputError("controller: key 'controller' = " + controller + ": must be one of: " + known);
  }
  MonteCarloRanges ranges;
  if (auto errors = resolveRanges(pathList(range_files), setList(ranges_set), ranges); !errors.empty())
    throw InputError(joinErrors(errors));

  std::atomic<bool> stop{false};
  bool interrupted = false;
  auto progress = [&](const MonteCarloProgress&) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      stop = true;
      interrupted = true;
      PyErr_Clear();  // raised again below, after the runs in flight have finished
    }
  };
  MonteCarloResult r;
  {
    py::gil_scoped_release release;
    r = runMonteCarlo(setup.config, setup.scenario, controller, makeController, ranges, runs, static_cast<int>(threads),
                      s, progress, &stop, engineFactory(engine));
  }
  if (interrupted) {
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
  py::dict out;
  out["summary_json"] = summaryJson(r, ranges, setup.preset, buildProvenance());
  out["runs_csv"] = runsCsv(r.rows);
  out["ranges_yaml"] = dumpYaml(ranges);
  return out;
}

py::list logColumnList() {
  py::list out;
  for (const LogColumn& c : kLogTable) {
    py::dict d;
    d["name"] = c.name;
    d["unit"] = c.unit;
    d["frame"] = c.frame;
    d["meaning"] = c.meaning;
    d["values"] = c.values;
    out.append(d);
  }
  return out;
}

/// Each registered type of a scenario file's `mission:` (or `faults:`) list: name, one line and
/// its keys with unit, rule and whether they are required.
template <class Kind>
py::list typeList(const std::vector<std::string>& names, const Kind* (*find)(std::string_view)) {
  py::list out;
  for (const std::string& n : names) {
    const Kind& k = *find(n);
    py::list keys;
    for (const auto& f : k.fields) {
      py::dict d;
      d["key"] = f.key;
      d["unit"] = std::string(f.unit);
      d["rule"] = f.bound.describe();
      d["required"] = !f.required.empty();
      keys.append(d);
    }
    py::dict d;
    d["name"] = k.name;
    d["summary"] = k.summary;
    d["keys"] = keys;
    out.append(d);
  }
  return out;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "amfce's C++ library (the public API is the amfce package)";
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);

  m.def("version", [] { return versionLine(); });
  m.def("controllers", [] { return controllerNames(); });
  m.def("scenarios", [] { return builtinScenarioNames(); });
  m.def("presets", [] { return presetNames(); });
  m.def("engines", [] { return engineNames(); });
  m.def("log_columns", &logColumnList);
  m.def("segment_types", [] { return typeList<SegmentKind>(segmentKindNames(), &findSegmentKind); });
  m.def("fault_types", [] { return typeList<FaultKind>(faultTypeNames(), &findFaultKind); });
  m.def("log_schema_json", [] { return logSchemaJson(); });

  py::class_<PyParams>(m, "Params")
      .def(py::init([](std::optional<std::string> scenario, std::optional<std::string> preset, py::object config,
                       py::object set, std::optional<std::string> sensing, bool allow_unsafe_gains,
                       std::string default_scenario) {
             SetupArgs a{std::move(scenario), std::move(preset), std::move(config), std::move(set), std::move(sensing),
                         allow_unsafe_gains};
             return PyParams(resolve(a, default_scenario));
           }),
           py::arg("scenario") = py::none(), py::arg("preset") = py::none(), py::arg("config") = py::none(),
           py::arg("set") = py::none(), py::arg("sensing") = py::none(), py::arg("allow_unsafe_gains") = false,
           py::arg("default_scenario") = "")
      .def("yaml", &PyParams::yaml)
      .def("to_dict", &PyParams::toDict)
      .def_property_readonly("scenario", &PyParams::scenario)
      .def_property_readonly("preset", &PyParams::preset)
      .def_property_readonly("warnings", &PyParams::warnings);

  py::class_<PyState>(m, "State")
      .def_property_readonly("p", &PyState::p, "CoM position in E (NED), m")
      .def_property_readonly("v", &PyState::v, "CoM velocity in E, m/s")
      .def_property_readonly("q", &PyState::q, "attitude quaternion [w, x, y, z] of R_EB (body -> earth)")
      .def_property_readonly("omega", &PyState::omega, "body rates (p, q, r) in B, rad/s")
      .def_property_readonly("euler", &PyState::euler, "ZYX Euler angles (roll, pitch, yaw), rad")
      .def_property_readonly("R", &PyState::R, "rotation matrix R_EB (3 x 3)")
      .def("__repr__", [](const PyState& s) {
        return "State(p=[" + formatNumber(s.s.p_EB_E.x()) + ", " + formatNumber(s.s.p_EB_E.y()) + ", " +
               formatNumber(s.s.p_EB_E.z()) + "])";
      });

  py::class_<PyReference>(m, "Reference")
      .def_property_readonly("p", &PyReference::p, "position reference in E (NED), m")
      .def_property_readonly("v", &PyReference::v, "velocity reference in E, m/s")
      .def_property_readonly("a", &PyReference::a, "acceleration reference in E, m/s^2")
      .def_property_readonly("psi", [](const PyReference& r) { return r.r.psi; }, "yaw reference, rad")
      .def_property_readonly("psi_dot", [](const PyReference& r) { return r.r.psi_dot; }, "rad/s")
      .def_property_readonly("psi_ddot", [](const PyReference& r) { return r.r.psi_ddot; }, "rad/s^2")
      .def_property_readonly("mode", &PyReference::modeName, "operating mode: free_flight | cutting");

  py::class_<PySimulation>(m, "Simulation")
      .def(py::init<const PyParams&, const py::object&, const std::optional<std::string>&, const std::string&,
                    const py::object&, bool>(),
           py::arg("params"), py::arg("controller"), py::arg("base") = py::none(), py::arg("engine") = "native",
           py::arg("seed") = 0, py::arg("log") = false)
      .def("reset", &PySimulation::reset, py::arg("seed") = py::none())
      .def("step", &PySimulation::step, py::arg("n") = 1)
      .def("set_command", &PySimulation::setCommand)
      .def("metrics_json", [](PySimulation& s) { return s.metricsJsonNow(false); })
      .def("finish_json", [](PySimulation& s) { return s.metricsJsonNow(true); })
      .def("log", &PySimulation::log)
      .def_property_readonly("ended", [](const PySimulation& s) { return s.sim().ended(); })
      .def_property_readonly("time", [](const PySimulation& s) { return s.sim().time(); })
      .def_property_readonly("control_period", [](const PySimulation& s) { return s.sim().controlPeriod(); })
      .def_property_readonly("control_steps", [](const PySimulation& s) { return s.sim().controlSteps(); })
      .def_property_readonly("truth", [](const PySimulation& s) { return PyState{s.sim().truth().body}; })
      .def_property_readonly("estimate", [](const PySimulation& s) { return PyState{s.sim().estimate()}; })
      .def_property_readonly("reference",
                             [](const PySimulation& s) { return PyReference{s.sim().reference(), s.sim().mode()}; })
      .def_property_readonly("phase", [](const PySimulation& s) { return missionPhaseName(s.sim().phase()); })
      .def_property_readonly("mode", [](const PySimulation& s) {
        return s.sim().mode() == FlightMode::Cutting ? "cutting" : "free_flight";
      })
      .def_property_readonly("rotor_speeds", [](const PySimulation& s) { return vec(s.sim().truth().w.data(), kRotors); })
      .def_property_readonly("rotor_commands",
                             [](const PySimulation& s) { return vec(s.sim().control().w_cmd.data(), kRotors); })
      .def_property_readonly("demand", [](const PySimulation& s) {
        const AllocationInput& d = s.sim().control().demand;
        const double x[5] = {d.F_t, d.F_h, d.U_B.x(), d.U_B.y(), d.U_B.z()};
        return vec(x, 5);
      })
      .def_property_readonly("saturation", [](const PySimulation& s) { return s.sim().control().allocation.saturation; })
      .def_property_readonly("contact_detected", [](const PySimulation& s) { return s.sim().detector().inContact(); })
      .def_property_readonly("cut", [](const PySimulation& s) {
        const CutState& c = s.sim().truth().cut;
        py::dict d;
        d["in_kerf"] = c.phase == ContactPhase::InKerf;
        d["touching"] = c.phase == ContactPhase::Touching;
        d["engaged"] = c.engaged;
        d["depth"] = c.depth;
        d["area"] = c.cut_area;
        d["through"] = c.branch_cut;
        const double D = s.sim().engine().params().branch.diameter;  // m
        d["progress"] = D > 0.0 ? c.cut_area / (kPi * 0.25 * D * D) : 0.0;
        d["saw_speed"] = s.sim().truth().saw_speed;
        return d;
      });

  m.def("run_mission", &runMission, py::arg("params"), py::arg("controller"), py::arg("base") = py::none(),
        py::arg("engine") = "native", py::arg("seed") = 0, py::arg("log") = true);
  m.def("montecarlo", &monteCarlo, py::arg("params"), py::arg("controller"), py::arg("runs"),
        py::arg("threads") = py::none(), py::arg("seed") = 0, py::arg("range_files") = py::none(),
        py::arg("ranges") = py::none(), py::arg("engine") = "native");
}
