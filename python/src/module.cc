// wcs._core: the C++ library as a Python extension (pybind11). The Python package wcs
// (python/wcs/__init__.py) wraps it; docs/python.md documents both. Arrays cross the boundary as
// NumPy float64 arrays in C order with one row per environment (or episode), which is exactly
// the column-major layout of the library's batches (one column per episode): the library reads
// and writes them in place.

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "wcs/common/check.h"
#include "wcs/formats/dp_table.h"
#include "wcs/formats/learner_section.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/formats/results.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/rl/evaluate.h"
#include "wcs/rl/policy_registry.h"
#include "wcs/rl/presets.h"
#include "wcs/rl/vector_env.h"
#include "wcs/studies/training.h"
#include "wcs/version.h"

namespace py = pybind11;

namespace wcs::python {
namespace {

using Matrix = Eigen::MatrixXd;
using CArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Vector = Eigen::VectorXd;

// A loaded scenario and its System (linearised, discretised, LQR gains), shared by everything
// made from it (environments, policies), which keep it alive.
struct Scenario {
  std::shared_ptr<const formats::LoadedScenario> loaded;
  std::shared_ptr<const rl::System> system;
};

Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  auto loaded = std::make_shared<formats::LoadedScenario>(formats::LoadScenario(path, overrides));
  auto system = std::make_shared<const rl::System>(formats::BuildSystem(*loaded));
  return {std::move(loaded), std::move(system)};
}

// A number for a message: ten significant digits (a sum of 0.3s reads 3.2).
std::string Readable(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// A (rows, cols) float64 array in C order, uninitialised: the library fills it.
py::array_t<double> NewArray(py::ssize_t rows, py::ssize_t cols) { return py::array_t<double>({rows, cols}); }

// An allocation policy with the system it was made for (a learned one also keeps its network).
struct Policy {
  std::shared_ptr<const rl::System> system;
  std::shared_ptr<const policy::AllocationPolicy> policy;
  std::shared_ptr<const policy::LearnedPolicy> learned;  // set for trained and loaded policies
  double exploration_std = 0.0;  // trained or loaded Gaussian-softmax policies: the final exploration std
};

// A copy of a trained policy whose Allocate returns the head's mean action ("mean") or draws of
// the head ("sample"; Gaussian-softmax with `std`, default the policy's exploration std).
Policy WithAction(const Policy& p, const std::string& mode, py::object std_arg) {
  if (!p.learned) throw py::value_error("with_action: only a trained policy has an action mode, '" + p.policy->name() + "' is built in");
  policy::ActionMode a;
  if (!policy::ParseActionMode(mode, &a)) throw py::value_error("with_action: expected mode 'mean' or 'sample', got '" + mode + "'");
  const double sigma = std_arg.is_none() ? p.exploration_std : std_arg.cast<double>();
  if (a == policy::ActionMode::kSample && !p.learned->dirichlet() && !(sigma > 0 && std::isfinite(sigma)))
    throw py::value_error("with_action: expected std > 0 for sampled actions of a gaussian-softmax or water-fill policy (the policy records none), got " +
                          Readable(sigma));
  auto copy = std::make_shared<policy::LearnedPolicy>(*p.learned);
  copy->set_action(a, sigma);
  Policy out = p;
  out.learned = copy;
  out.policy = copy;
  return out;
}

// Checks a (N, d) array and returns it as C-ordered float64 (converting when needed).
CArray Batch(const py::handle& a, const char* what, py::ssize_t cols) {
  CArray arr = CArray::ensure(a);
  if (!arr) throw py::type_error(std::string(what) + ": expected an array of numbers");
  if (arr.ndim() != 2 || arr.shape(1) != cols)
    throw py::value_error(std::string(what) + ": expected shape (N, " + std::to_string(cols) + "), got " +
                          std::string(py::str(arr.attr("shape"))));
  return arr;
}

py::array_t<double> CallPolicy(const Policy& p, const py::handle& x_obs, const py::handle& h_obs, int step,
                               std::uint64_t first_episode, std::uint64_t seed, const py::object& h_past) {
  const rl::System& sys = *p.system;
  CArray x = Batch(x_obs, "x", sys.state_dim());
  CArray h = Batch(h_obs, "h", sys.m());
  if (x.shape(0) != h.shape(0))
    throw py::value_error("x and h: expected the same number of rows, got " + std::to_string(x.shape(0)) + " and " +
                          std::to_string(h.shape(0)));
  const py::ssize_t N = x.shape(0);
  // observation.fading_memory K: the earlier fading observations, (N, K m), plant i of step
  // t - 1 - j in column j m + i.
  const int K = sys.layout().fading_memory;
  const py::ssize_t km = static_cast<py::ssize_t>(K) * sys.m();
  if (K > 0 && h_past.is_none())
    throw py::value_error("h_past: expected an array of shape (N, " + std::to_string(km) +
                          ") (the scenario's observation.fading_memory is " + std::to_string(K) + "), got None");
  if (K == 0 && !h_past.is_none())
    throw py::value_error("h_past: expected None (the scenario's observation.fading_memory is 0)");
  CArray hp = K > 0 ? Batch(h_past, "h_past", km) : CArray();
  if (K > 0 && hp.shape(0) != N)
    throw py::value_error("h_past: expected " + std::to_string(N) + " rows, got " + std::to_string(hp.shape(0)));
  py::array_t<double> out = NewArray(N, sys.m());
  {
    Eigen::Map<const Matrix> xm(x.data(), sys.state_dim(), N), hm(h.data(), sys.m(), N);
    Eigen::Map<const Matrix> hpm(K > 0 ? hp.data() : nullptr, km, K > 0 ? N : 0);
    Eigen::Map<Matrix> pm(out.mutable_data(), sys.m(), N);
    py::gil_scoped_release release;
    if (K > 0) p.policy->Allocate(policy::Observation(xm, hm, hpm, step, first_episode, seed), pm);
    else p.policy->Allocate(policy::Observation(xm, hm, step, first_episode, seed), pm);
  }
  return out;
}

// A Python callable as an allocation policy. It is called with the GIL held (from whichever
// worker thread runs the batch) with a dict {"x": (N, n), "h": (N, m), "step": t, "h_past":
// (N, K m) when observation.fading_memory K > 0,
// "episode": (N,) global indices} and returns powers of shape (N, m). A Python exception is kept
// and raised again once the simulation has stopped.
class PythonPolicy : public policy::AllocationPolicy {
 public:
  PythonPolicy(std::string name, py::object fn, const rl::System& system)
      : name_(std::move(name)), fn_(std::move(fn)), sys_(system) {}
  ~PythonPolicy() override {
    py::gil_scoped_acquire gil;
    fn_ = py::object();
    error_.reset();
  }
  std::string name() const override { return name_; }
  using AllocationPolicy::Allocate;
  void Allocate(const policy::Observation& obs, Eigen::Ref<Matrix> p) const override {
    py::gil_scoped_acquire gil;
    if (error_) throw Stopped();
    try {
      const auto N = static_cast<py::ssize_t>(obs.episodes());
      py::array_t<double> x = NewArray(N, sys_.state_dim()), h = NewArray(N, sys_.m());
      Eigen::Map<Matrix>(x.mutable_data(), sys_.state_dim(), N) = obs.x;
      Eigen::Map<Matrix>(h.mutable_data(), sys_.m(), N) = obs.h;
      py::array_t<std::int64_t> episode(N);
      for (py::ssize_t e = 0; e < N; ++e) episode.mutable_at(e) = static_cast<std::int64_t>(obs.first_episode + e);
      py::dict d;
      d["x"] = x;
      d["h"] = h;
      d["step"] = obs.step;
      d["episode"] = episode;
      if (sys_.layout().fading_memory > 0) {  // (N, K m): plant i of step t - 1 - j in column j m + i
        const auto km = static_cast<py::ssize_t>(obs.h_past.rows());
        py::array_t<double> hp = NewArray(N, km);
        Eigen::Map<Matrix>(hp.mutable_data(), km, N) = obs.h_past;
        d["h_past"] = hp;
      }
      py::object r = fn_(d);
      // float32 powers (PyTorch's default) may exceed the budget by a few roundings of float32
      const bool single = py::isinstance<py::array>(r) && py::reinterpret_borrow<py::array>(r).dtype().itemsize() < 8;
      const double rel_tol = single ? 4.0 * sys_.m() * 0x1p-24 : 1e-9;
      CArray a = CArray::ensure(r);
      if (!a || a.ndim() != 2 || a.shape(0) != N || a.shape(1) != sys_.m())
        throw py::value_error("policy '" + name_ + "': expected powers of shape (" + std::to_string(N) + ", " +
                              std::to_string(sys_.m()) + ")");
      const double budget = sys_.spec().p_max;
      for (py::ssize_t e = 0; e < N; ++e) {
        double sum = 0.0;
        for (int i = 0; i < sys_.m(); ++i) {
          const double v = a.at(e, i);
          if (!std::isfinite(v) || v < 0.0)
            throw py::value_error("policy '" + name_ + "': episode " + std::to_string(obs.first_episode + e) +
                                  ", step " + std::to_string(obs.step) + ": expected finite powers >= 0, got " +
                                  ShortestNumber(v) + " for plant " + std::to_string(i));
          sum += v;
        }
        if (sum > budget * (1.0 + rel_tol))
          throw py::value_error("policy '" + name_ + "': episode " + std::to_string(obs.first_episode + e) + ", step " +
                                std::to_string(obs.step) + ": expected powers summing to at most the budget " +
                                ShortestNumber(budget) + ", got a sum of " + Readable(sum));
        if (sys_.layout().scheduled()) {  // the channel rule (docs/scheduling.md)
          int on = 0;
          for (int i = 0; i < sys_.m(); ++i) on += a.at(e, i) > 0.0 ? 1 : 0;
          if (on > sys_.spec().channels)
            throw py::value_error("policy '" + name_ + "': episode " + std::to_string(obs.first_episode + e) +
                                  ", step " + std::to_string(obs.step) + ": expected at most channel.channels = " +
                                  std::to_string(sys_.spec().channels) + " powers > 0, got " + std::to_string(on));
        }
      }
      p = Eigen::Map<const Matrix>(a.data(), sys_.m(), N);
    } catch (py::error_already_set& e) {
      error_ = std::move(e);
      throw Stopped();
    } catch (const py::builtin_exception& e) {
      e.set_error();
      error_ = py::error_already_set();
      throw Stopped();
    }
  }
  // Raises the kept Python exception, if any.
  void RaiseIfFailed() const {
    if (error_) {
      py::error_already_set e = std::move(*error_);
      error_.reset();
      throw e;
    }
  }
  struct Stopped : std::exception {
    const char* what() const noexcept override { return "a Python policy raised an exception"; }
  };

 private:
  std::string name_;
  py::object fn_;
  const rl::System& sys_;
  mutable std::optional<py::error_already_set> error_;  // guarded by the GIL
};

// The policies of an evaluate/simulate call: names of registered policies, wcs policies, or
// Python callables, in the given order.
struct PolicySet {
  std::vector<std::unique_ptr<policy::AllocationPolicy>> owned;
  std::vector<std::shared_ptr<const policy::AllocationPolicy>> shared;
  std::vector<const PythonPolicy*> python;
  std::vector<const policy::AllocationPolicy*> list;
  std::vector<std::string> names;
};

// Reports a policy under `name` whatever its own name() says.
class Renamed : public policy::AllocationPolicy {
 public:
  Renamed(std::string name, const policy::AllocationPolicy& inner) : name_(std::move(name)), inner_(inner) {}
  std::string name() const override { return name_; }
  using AllocationPolicy::Allocate;
  void Allocate(const policy::Observation& obs, Eigen::Ref<Matrix> p) const override { inner_.Allocate(obs, p); }

 private:
  std::string name_;
  const policy::AllocationPolicy& inner_;
};

PolicySet MakePolicies(const Scenario& sc, const std::vector<std::pair<std::string, py::object>>& entries) {
  PolicySet set;
  for (const auto& [name, value] : entries) {
    for (const std::string& seen : set.names)
      if (seen == name) throw py::value_error("policies: '" + name + "' is given twice");
    if (py::isinstance<py::str>(value)) {
      auto made = rl::MakePolicy(value.cast<std::string>(), *sc.system);
      set.list.push_back(made.get());
      if (made->name() != name) {
        set.owned.push_back(std::make_unique<Renamed>(name, *made));
        set.list.back() = set.owned.back().get();
      }
      set.owned.push_back(std::move(made));
    } else if (py::isinstance<Policy>(value)) {
      const Policy& p = value.cast<const Policy&>();
      if (p.system.get() != sc.system.get() &&
          formats::ScenarioHash(p.system->spec()) != formats::ScenarioHash(sc.system->spec()))
        throw py::value_error("policies: '" + name + "' was made for another scenario");
      set.shared.push_back(p.policy);
      set.owned.push_back(std::make_unique<Renamed>(name, *p.policy));
      set.list.push_back(set.owned.back().get());
    } else if (PyCallable_Check(value.ptr())) {
      auto py_policy = std::make_unique<PythonPolicy>(name, value, *sc.system);
      set.python.push_back(py_policy.get());
      set.list.push_back(py_policy.get());
      set.owned.push_back(std::move(py_policy));
    } else {
      throw py::type_error("policies: '" + name + "': expected a policy name, a wcs.Policy or a callable");
    }
    set.names.push_back(name);
  }
  if (set.list.empty()) throw py::value_error("policies: expected at least one policy");
  return set;
}

rl::SimulationOptions Options(const Scenario& sc, std::optional<int> episodes, std::optional<int> horizon,
                              std::optional<std::uint64_t> seed, int threads) {
  rl::SimulationOptions so;
  so.episodes = episodes.value_or(sc.system->spec().test_episodes);
  so.horizon = horizon.value_or(sc.system->spec().test_horizon);
  so.seed = seed.value_or(sc.system->spec().seed);
  so.threads = threads;
  if (so.episodes <= 0) throw py::value_error("episodes: expected a positive number, got " + std::to_string(so.episodes));
  if (so.horizon <= 0) throw py::value_error("horizon: expected a positive number, got " + std::to_string(so.horizon));
  if (so.threads <= 0) throw py::value_error("threads: expected a positive number, got " + std::to_string(so.threads));
  return so;
}

py::dict TrajectoryDict(const rl::Trajectory& tr) {
  // Rows are steps, as in the vector environment.
  auto rows = [](const Matrix& m) { return py::array_t<double>(py::cast(Matrix(m.transpose()))); };
  py::dict d;
  d["x"] = rows(tr.x);
  d["x_obs"] = rows(tr.x_obs);
  d["h"] = rows(tr.h);
  d["h_obs"] = rows(tr.h_obs);
  d["p"] = rows(tr.p);
  d["success"] = rows(tr.success);
  d["u"] = rows(tr.u);
  d["stage_cost"] = py::array_t<double>(py::cast(Eigen::VectorXd(tr.stage_cost)));
  return d;
}

// Runs the policies on common random numbers; returns the statistics of `wcs evaluate` (its JSON,
// as a dict) with the per-episode costs as arrays.
py::dict Evaluate(const Scenario& sc, const std::vector<std::pair<std::string, py::object>>& entries,
                  std::optional<int> episodes, std::optional<int> horizon, std::optional<std::uint64_t> seed,
                  int threads, const std::string& ratio_to, bool trajectory, bool simulation, const std::string& reference,
                  const std::string& interval, int resamples, double level) {
  PolicySet set = MakePolicies(sc, entries);
  rl::SimulationOptions so = Options(sc, episodes, horizon, seed, threads);
  so.record_trajectory = trajectory;
  rl::StatisticsOptions stats;
  if (interval != "percentile" && interval != "bca")
    throw py::value_error("interval: expected 'percentile' or 'bca', got '" + interval + "'");
  stats.method = interval == "bca" ? rl::IntervalMethod::kBCa : rl::IntervalMethod::kPercentile;
  if (resamples < 1) throw py::value_error("resamples: expected a positive number, got " + std::to_string(resamples));
  if (!(level > 0.0 && level < 1.0)) throw py::value_error("level: expected a number in (0, 1), got " + ShortestNumber(level));
  stats.resamples = resamples;
  stats.level = level;
  if (!reference.empty() && std::find(set.names.begin(), set.names.end(), reference) == set.names.end()) {
    std::string names;
    for (const std::string& n : set.names) names += (names.empty() ? "" : ", ") + n;
    throw py::value_error("reference: expected one of the evaluated policies (" + names + "), got '" + reference + "'");
  }
  rl::Evaluation ev;
  try {
    py::gil_scoped_release release;
    ev = rl::EvaluatePolicies(*sc.system, set.list, so, reference, stats);
  } catch (const PythonPolicy::Stopped&) {
    for (const PythonPolicy* p : set.python) p->RaiseIfFailed();
    throw;
  }
  py::dict out = py::module_::import("json").attr("loads")(simulation ? formats::SimulationJson(ev)
                                                                      : formats::EvaluationJson(ev, ratio_to));
  py::dict costs, discounted, diverged, trajectories;
  for (const rl::PolicyEvaluation& pe : ev.policies) {
    costs[py::str(pe.name)] = py::array_t<double>(py::cast(pe.result.cost));
    discounted[py::str(pe.name)] = py::array_t<double>(py::cast(pe.result.discounted_cost));
    py::array_t<bool> d(static_cast<py::ssize_t>(pe.result.diverged.size()));
    for (std::size_t e = 0; e < pe.result.diverged.size(); ++e) d.mutable_at(e) = pe.result.diverged[e] != 0;
    diverged[py::str(pe.name)] = d;
    if (pe.result.trajectory) trajectories[py::str(pe.name)] = TrajectoryDict(*pe.result.trajectory);
  }
  out["costs"] = costs;
  out["discounted_costs"] = discounted;
  out["diverged_episodes"] = diverged;
  if (trajectory) out["trajectories"] = trajectories;
  return out;
}

// Result arrays of one kind (say, the observed states) of a vector environment. A step fills an
// array the caller no longer holds (reference count 1: only the pool's) in place, else a new
// one: arrays a caller keeps are never overwritten, and a loop that drops them touches no new
// memory (freshly allocated arrays of this size would page-fault on every step).
template <class T>
class ArrayPool {
 public:
  ArrayPool(py::ssize_t rows, py::ssize_t cols) : rows_(rows), cols_(cols) {}
  py::array_t<T> Take() {
    for (py::array_t<T>& a : arrays_)
      if (a.ref_count() == 1) return a;
    py::array_t<T> a = cols_ > 0 ? py::array_t<T>({rows_, cols_}) : py::array_t<T>(rows_);
    if (arrays_.size() < kKept) arrays_.push_back(a);
    return a;
  }

 private:
  static constexpr std::size_t kKept = 3;  // the last step's, the one before, and one spare
  py::ssize_t rows_, cols_;
  std::vector<py::array_t<T>> arrays_;
};

// The vector environment: a thin layer over rl::VectorEnv that provides the result arrays and
// lets the library fill them.
class VectorEnvCore {
 public:
  VectorEnvCore(Scenario sc, int num_envs, std::optional<std::uint64_t> seed, std::optional<int> horizon, int threads)
      : sc_(std::move(sc)),
        env_(*sc_.system, {num_envs, seed.value_or(sc_.system->spec().seed),
                           horizon.value_or(sc_.system->spec().test_horizon), threads}),
        x_obs_(num_envs, sc_.system->state_dim()),
        h_obs_(num_envs, sc_.system->m()),
        x_(num_envs, sc_.system->state_dim()),
        h_(num_envs, sc_.system->m()),
        success_(num_envs, sc_.system->m()),
        u_(num_envs, sc_.system->input_dim()),
        reward_(num_envs, 0),
        terminated_(num_envs, 0),
        truncated_(num_envs, 0),
        episode_(num_envs, 0) {}

  py::tuple Reset(std::optional<std::uint64_t> seed) {
    std::unique_lock<std::mutex> lock = Lock();
    py::array_t<double> x_obs = x_obs_.Take(), h_obs = h_obs_.Take(), x = x_.Take(), h = h_.Take();
    py::array_t<std::int64_t> episode = episode_.Take();
    rl::VectorEnvOutput o;
    o.x_obs = x_obs.mutable_data();
    o.h_obs = h_obs.mutable_data();
    o.x = x.mutable_data();
    o.h = h.mutable_data();
    o.episode = episode.mutable_data();
    {
      py::gil_scoped_release release;
      env_.Reset(seed ? &*seed : nullptr, o);
    }
    started_ = true;
    return py::make_tuple(x_obs, h_obs, x, h, episode, env_.seed());
  }

  py::tuple Step(const py::handle& actions) {
    std::unique_lock<std::mutex> lock = Lock();
    if (!started_) throw py::value_error("step: call reset() first");
    const rl::System& s = *sc_.system;
    const py::ssize_t N = env_.num_envs();
    // Powers computed in single precision (PyTorch's default) sum to the budget within a few
    // float32 roundings: allowed, as are double sums within 1e-9; nothing is rescaled.
    const bool single = py::isinstance<py::array>(actions) &&
                        py::reinterpret_borrow<py::array>(actions).dtype().itemsize() < 8;
    const double rel_tol = single ? 4.0 * s.m() * 0x1p-24 : 1e-9;
    CArray a = CArray::ensure(actions);
    if (!a || a.ndim() != 2 || a.shape(0) != N || a.shape(1) != s.m())
      throw py::value_error("actions: expected an array of shape (" + std::to_string(N) + ", " + std::to_string(s.m()) +
                            ") of powers");
    try {
      env_.CheckAllocation(a.data(), rel_tol);
    } catch (const InputError& e) {
      throw py::value_error(e.what());
    }
    py::array_t<double> x_obs = x_obs_.Take(), h_obs = h_obs_.Take(), x = x_.Take(), h = h_.Take(),
                        success = success_.Take(), u = u_.Take(), reward = reward_.Take();
    py::array_t<bool> terminated = terminated_.Take(), truncated = truncated_.Take();
    py::array_t<std::int64_t> episode = episode_.Take();
    const bool last = env_.step() + 1 == env_.horizon();
    py::object final_x_obs = py::none(), final_h_obs = py::none(), final_x = py::none(), final_h = py::none();
    rl::VectorEnvOutput o;
    o.x_obs = x_obs.mutable_data();
    o.h_obs = h_obs.mutable_data();
    o.x = x.mutable_data();
    o.h = h.mutable_data();
    o.success = success.mutable_data();
    o.u = u.mutable_data();
    o.reward = reward.mutable_data();
    o.terminated = terminated.mutable_data();
    o.truncated = truncated.mutable_data();
    o.episode = episode.mutable_data();
    if (last) {  // once per horizon: new arrays
      py::array_t<double> fxo = NewArray(N, s.state_dim()), fho = NewArray(N, s.m()), fx = NewArray(N, s.state_dim()),
                          fh = NewArray(N, s.m());
      o.final_x_obs = fxo.mutable_data();
      o.final_h_obs = fho.mutable_data();
      o.final_x = fx.mutable_data();
      o.final_h = fh.mutable_data();
      final_x_obs = fxo;
      final_h_obs = fho;
      final_x = fx;
      final_h = fh;
    }
    {
      py::gil_scoped_release release;
      env_.Step(a.data(), o, rel_tol);
    }
    return py::make_tuple(x_obs, h_obs, reward, terminated, truncated, x, h, success, u, episode,
                          py::make_tuple(final_x_obs, final_h_obs, final_x, final_h), env_.step(), env_.seed());
  }

  const rl::VectorEnv& env() const { return env_; }
  const Scenario& scenario() const { return sc_; }

 private:
  // One reset or step at a time, should several Python threads share the environment: the lock
  // is taken without the GIL (a thread waiting for it holds no GIL, so no deadlock) and held to
  // the end of the call.
  std::unique_lock<std::mutex> Lock() {
    std::unique_lock<std::mutex> lock(mutex_, std::defer_lock);
    py::gil_scoped_release release;
    lock.lock();
    return lock;
  }
  Scenario sc_;
  rl::VectorEnv env_;
  std::mutex mutex_;
  bool started_ = false;
  ArrayPool<double> x_obs_, h_obs_, x_, h_, success_, u_, reward_;
  ArrayPool<bool> terminated_, truncated_;
  ArrayPool<std::int64_t> episode_;
};

py::list Discretise(const Scenario& sc) {
  py::list plants;
  for (const rl::PlantModel& pm : sc.system->plants()) {
    py::dict d;
    d["name"] = pm.name;
    d["n"] = pm.n;
    d["q"] = pm.q;
    d["offset"] = pm.offset;
    d["x_star"] = pm.x_op;
    d["u_star"] = pm.u_op;
    d["Ac"] = pm.linearisation.Ac;
    d["Bc"] = pm.linearisation.Bc;
    d["A"] = pm.discretisation.A;
    d["B"] = pm.discretisation.B;
    d["K"] = pm.K;
    d["W"] = Matrix(pm.W_factor * pm.W_factor.transpose());
    d["S0"] = Matrix(pm.S0_factor * pm.S0_factor.transpose());
    d["Q"] = pm.cost_Q;
    d["fading_rate"] = pm.fading_rate;
    d["sample_period"] = sc.system->spec().sample_period;
    plants.append(d);
  }
  return plants;
}

// The channel model of a scenario (docs/channel-models.md) as a dict.
py::dict ChannelDict(const Scenario& sc) {
  const rl::System& sys = *sc.system;
  const channel::ChannelModel& c = sys.spec().channel;
  py::dict d;
  d["fading"] = std::string(channel::ToString(c.fading));
  d["rate"] = Vector(sys.channel().fading_rate());
  d["correlation"] = c.correlation.empty() ? Vector(Vector::Zero(sys.m())) : Vector(Eigen::Map<const Vector>(c.correlation.data(), sys.m()));
  d["shadowing_db"] = c.shadowing_db;
  const std::vector<double> a = c.PathGains(sys.m());
  d["path_gain"] = Vector(Eigen::Map<const Vector>(a.data(), sys.m()));
  d["success"] = std::string(channel::ToString(c.success));
  d["threshold"] = c.threshold;
  d["noise"] = c.noise;
  d["expression"] = c.expression;
  d["gains"] = c.interference.size() != 0 ? Matrix(c.interference) : Matrix(Matrix::Zero(sys.m(), sys.m()));
  d["paper"] = c.IsPaperChannel();
  return d;
}

py::dict IterationDict(const std::vector<rl::IterationStats>& h) {
  const auto n = static_cast<py::ssize_t>(h.size());
  py::array_t<std::int64_t> it(n), diverged(n), skipped(n);
  py::array_t<double> mean(n), sd(n), grad(n), std_(n), lr(n), sec(n);
  for (py::ssize_t k = 0; k < n; ++k) {
    const rl::IterationStats& s = h[k];
    it.mutable_at(k) = s.iteration;
    mean.mutable_at(k) = s.mean_cost;
    sd.mutable_at(k) = s.std_cost;
    grad.mutable_at(k) = s.grad_norm;
    std_.mutable_at(k) = s.exploration_std;
    lr.mutable_at(k) = s.learning_rate;
    diverged.mutable_at(k) = s.diverged;
    skipped.mutable_at(k) = s.skipped;
    sec.mutable_at(k) = s.seconds;
  }
  py::dict d;
  d["iteration"] = it;
  d["mean_cost"] = mean;
  d["std_cost"] = sd;
  d["grad_norm"] = grad;
  d["exploration_std"] = std_;
  d["learning_rate"] = lr;
  d["diverged"] = diverged;
  d["skipped"] = skipped;
  d["seconds"] = sec;
  return d;
}

py::dict Train(const Scenario& sc, std::optional<int> iterations, std::optional<int> episodes, int threads,
               std::optional<std::uint64_t> seed, const std::string& preset, const std::string& out_dir, bool force,
               const py::object& progress) {
  if (preset != "tuned" && preset != "paper")
    throw py::value_error("preset: expected 'tuned' or 'paper', got '" + preset + "'");
  if (threads <= 0) throw py::value_error("threads: expected a positive number, got " + std::to_string(threads));
  studies::TrainJob job;
  job.scenario = *sc.loaded;
  if (seed) job.scenario.spec.seed = *seed;
  const bool paper = preset == "paper";
  job.learner = formats::ParseLearner(job.scenario, paper ? rl::PaperLearner(true) : rl::TunedLearner(), !paper);
  if (iterations) {
    if (*iterations <= 0) throw py::value_error("iterations: expected a positive number, got " + std::to_string(*iterations));
    job.learner.train.iterations = *iterations;
  }
  if (episodes) {
    if (*episodes <= 0) throw py::value_error("episodes: expected a positive number, got " + std::to_string(*episodes));
    job.learner.train.episodes = *episodes;
  }
  job.learner.train.threads = threads;
  job.learner.train.seed = job.scenario.spec.seed;
  if (!out_dir.empty()) formats::CheckOutputDirectory(out_dir, {"policy.json", "train.csv", "train-summary.json"}, force);
  bool interrupted = false;
  job.stop_requested = [&interrupted] {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      interrupted = true;
      PyErr_Clear();
    }
    return interrupted;
  };
  std::optional<py::error_already_set> progress_error;
  std::function<void(const rl::IterationStats&)> report;
  if (!progress.is_none())
    report = [&](const rl::IterationStats& s) {
      py::gil_scoped_acquire gil;
      if (progress_error) return;
      try {
        progress(IterationDict({s}));
      } catch (py::error_already_set& e) {
        progress_error = std::move(e);
        interrupted = true;
      }
    };
  studies::TrainResult result;
  try {
    py::gil_scoped_release release;
    result = studies::RunTrainJob(job, report);
  } catch (const studies::TrainingStopped&) {
    if (progress_error) throw *progress_error;
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
  if (!out_dir.empty()) studies::WriteTrainOutputs(out_dir, job, result);
  py::dict d;
  Policy p;
  p.system = std::shared_ptr<const rl::System>(std::move(result.system));
  std::shared_ptr<const policy::LearnedPolicy> learned(std::move(result.policy));
  p.policy = learned;
  p.learned = learned;
  p.exploration_std = job.learner.train.std_final;
  d["policy"] = p;
  d["history"] = IterationDict(result.history);
  d["episodes"] = result.episodes;
  d["horizon"] = result.horizon;
  d["seconds"] = result.seconds;
  d["seed"] = job.scenario.spec.seed;
  d["learner_yaml"] = formats::LearnerYaml(job.learner);
  return d;
}

}  // namespace
}  // namespace wcs::python

PYBIND11_MODULE(_core, m) {
  using namespace wcs::python;
  namespace rl = wcs::rl;
  m.doc() = "wcs C++ core (see the wcs package and docs/python.md)";
  m.attr("__version__") = WCS_VERSION;
  wcs::formats::RegisterDpPolicy(rl::PolicyRegistry::Global());  // "dp:FILE", as on the command line

  // wcs.InputError (a ValueError) and wcs.NumericalError (a RuntimeError) are defined in Python;
  // the package registers them here so that the library's errors arrive as those types.
  static py::object input_error_type, numerical_error_type;
  m.def("_register_errors", [](py::object input_error, py::object numerical_error) {
    input_error_type = std::move(input_error);
    numerical_error_type = std::move(numerical_error);
  });
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const wcs::InputError& e) {
      if (!input_error_type) throw py::value_error(e.what());
      PyErr_SetObject(input_error_type.ptr(), input_error_type(e.what(), e.key_path()).ptr());
    } catch (const wcs::NumericalError& e) {
      if (!numerical_error_type) throw std::runtime_error(e.what());
      PyErr_SetObject(numerical_error_type.ptr(), numerical_error_type(e.what()).ptr());
    }
  });

  py::class_<Scenario>(m, "Scenario")
      .def_property_readonly("name", [](const Scenario& s) { return s.system->spec().name; })
      .def_property_readonly("path", [](const Scenario& s) { return s.loaded->path; })
      .def_property_readonly("overrides", [](const Scenario& s) { return s.loaded->overrides; })
      .def_property_readonly("m", [](const Scenario& s) { return s.system->m(); })
      .def_property_readonly("state_dim", [](const Scenario& s) { return s.system->state_dim(); })
      .def_property_readonly("input_dim", [](const Scenario& s) { return s.system->input_dim(); })
      .def_property_readonly("plant_names",
                             [](const Scenario& s) {
                               std::vector<std::string> names;
                               for (const auto& pm : s.system->plants()) names.push_back(pm.name);
                               return names;
                             })
      .def_property_readonly("state_offsets",
                             [](const Scenario& s) {
                               std::vector<int> v;
                               for (const auto& pm : s.system->plants()) v.push_back(pm.offset);
                               return v;
                             })
      .def_property_readonly("state_dims",
                             [](const Scenario& s) {
                               std::vector<int> v;
                               for (const auto& pm : s.system->plants()) v.push_back(pm.n);
                               return v;
                             })
      .def_property_readonly("input_limits",
                             [](const Scenario& s) {
                               // Per plant: a (q, 2) array of [lo, hi] rows, or None without limits.
                               py::list v;
                               for (const auto& pm : s.system->plants()) {
                                 if (pm.input_limits.size() == 0) v.append(py::none());
                                 else v.append(py::cast(Matrix(pm.input_limits)));
                               }
                               return v;
                             })
      .def_property_readonly("estimator", [](const Scenario& s) { return std::string(rl::ToString(s.system->spec().estimator)); })
      .def_property_readonly("kalman_gains",
                             [](const Scenario& s) {
                               // Per plant: the steady-state Kalman gain (n, n), or None without the filter.
                               py::list v;
                               for (const auto& pm : s.system->plants()) {
                                 if (pm.kalman_gain.size() == 0) v.append(py::none());
                                 else v.append(py::cast(Matrix(pm.kalman_gain)));
                               }
                               return v;
                             })
      .def_property_readonly("channel_delay", [](const Scenario& s) { return s.system->spec().channel_delay; })
      .def_property_readonly("power_budget", [](const Scenario& s) { return s.system->spec().p_max; })
      .def_property_readonly("sample_period", [](const Scenario& s) { return s.system->spec().sample_period; })
      .def_property_readonly("dynamics", [](const Scenario& s) { return std::string(rl::ToString(s.system->spec().dynamics)); })
      .def_property_readonly("seed", [](const Scenario& s) { return s.system->spec().seed; })
      .def_property_readonly("discount", [](const Scenario& s) { return s.system->spec().discount; })
      .def_property_readonly("test_episodes", [](const Scenario& s) { return s.system->spec().test_episodes; })
      .def_property_readonly("test_horizon", [](const Scenario& s) { return s.system->spec().test_horizon; })
      .def_property_readonly("train_episodes", [](const Scenario& s) { return s.system->spec().train_episodes; })
      .def_property_readonly("train_horizon", [](const Scenario& s) { return s.system->spec().train_horizon; })
      .def_property_readonly("state_observation_variance",
                             [](const Scenario& s) { return s.system->spec().observation_state_variance; })
      .def_property_readonly("fading_observation_variance",
                             [](const Scenario& s) { return s.system->spec().observation_fading_variance; })
      .def_property_readonly("fading_memory", [](const Scenario& s) { return s.system->spec().fading_memory; })
      .def_property_readonly("fading_delay", [](const Scenario& s) { return s.system->spec().fading_delay; })
      .def_property_readonly("channel", &ChannelDict)
      .def_property_readonly("hash", [](const Scenario& s) { return wcs::formats::ScenarioHash(s.system->spec()); })
      .def("resolved_yaml", [](const Scenario& s) { return wcs::formats::ResolvedScenarioYaml(s.system->spec()); })
      .def("discretise", &Discretise);

  m.def("load_scenario", &LoadScenario, py::arg("path"), py::arg("overrides"));

  py::class_<Policy>(m, "Policy")
      .def_property_readonly("name", [](const Policy& p) { return p.policy->name(); })
      .def_property_readonly("trained", [](const Policy& p) { return p.learned != nullptr; })
      .def("__call__", &CallPolicy, py::arg("x"), py::arg("h"), py::arg("step") = 0, py::arg("first_episode") = 0,
           py::arg("seed") = 0, py::arg("h_past") = py::none())
      .def("save", [](const Policy& p, const std::string& path, int iterations) {
        if (!p.learned) throw py::value_error("save: only a trained policy can be saved, '" + p.policy->name() + "' is built in");
        wcs::formats::PolicyFileInfo info;
        info.scenario_name = p.system->spec().name;
        info.scenario_hash = wcs::formats::ScenarioHash(p.system->spec());
        info.seed = p.system->spec().seed;
        info.iterations = iterations;
        info.exploration_std = p.exploration_std;
        wcs::formats::WriteFileAtomic(path, wcs::formats::PolicyJson(*p.learned, info));
      }, py::arg("path"), py::arg("iterations") = 0)
      .def_property_readonly("head", [](const Policy& p) -> py::object {
        if (!p.learned) return py::none();
        return py::str(wcs::policy::ToString(p.learned->config().head));
      })
      .def_property_readonly("action", [](const Policy& p) -> py::object {
        if (!p.learned) return py::none();
        return py::str(wcs::policy::ToString(p.learned->action_mode()));
      })
      .def_property_readonly("action_std", [](const Policy& p) -> py::object {
        if (!p.learned || p.learned->action_std() <= 0) return py::none();
        return py::float_(p.learned->action_std());
      })
      .def("with_action", &WithAction, py::arg("mode"), py::arg("std") = py::none());

  m.def("make_policy", [](const Scenario& sc, const std::string& name) {
    Policy p;
    p.system = sc.system;
    p.policy = std::shared_ptr<const wcs::policy::AllocationPolicy>(rl::MakePolicy(name, *sc.system));
    return p;
  }, py::arg("scenario"), py::arg("name"));
  m.def("load_policy", [](const std::string& path, const Scenario& sc, bool allow_other_scenario) {
    Policy p;
    p.system = sc.system;
    wcs::formats::PolicyFileInfo info;
    std::shared_ptr<const wcs::policy::LearnedPolicy> learned(
        wcs::formats::LoadPolicy(path, *sc.system, allow_other_scenario, &info));
    p.policy = learned;
    p.learned = learned;
    p.exploration_std = info.exploration_std;
    return p;
  }, py::arg("path"), py::arg("scenario"), py::arg("allow_other_scenario") = false);
  m.def("policy_names", [] { return rl::PolicyRegistry::Global().Names(); });

  m.def("evaluate", &Evaluate, py::arg("scenario"), py::arg("policies"), py::arg("episodes"), py::arg("horizon"),
        py::arg("seed"), py::arg("threads"), py::arg("ratio_to"), py::arg("trajectory"), py::arg("simulation"),
        py::arg("reference"), py::arg("interval"), py::arg("resamples"), py::arg("level"));
  m.def("train", &Train, py::arg("scenario"), py::arg("iterations"), py::arg("episodes"), py::arg("threads"),
        py::arg("seed"), py::arg("preset"), py::arg("out"), py::arg("force"), py::arg("progress"));

  py::class_<VectorEnvCore>(m, "VectorEnvCore")
      .def(py::init<Scenario, int, std::optional<std::uint64_t>, std::optional<int>, int>(), py::arg("scenario"),
           py::arg("num_envs"), py::arg("seed"), py::arg("horizon"), py::arg("threads"))
      .def("reset", &VectorEnvCore::Reset, py::arg("seed"))
      .def("step", &VectorEnvCore::Step, py::arg("actions"))
      .def_property_readonly("num_envs", [](const VectorEnvCore& v) { return v.env().num_envs(); })
      .def_property_readonly("horizon", [](const VectorEnvCore& v) { return v.env().horizon(); })
      .def_property_readonly("threads", [](const VectorEnvCore& v) { return v.env().threads(); })
      .def_property_readonly("seed", [](const VectorEnvCore& v) { return v.env().seed(); })
      .def_property_readonly("step_index", [](const VectorEnvCore& v) { return v.env().step(); })
      .def_property_readonly("first_episode", [](const VectorEnvCore& v) { return v.env().first_episode(); })
      .def_property_readonly("scenario", [](const VectorEnvCore& v) { return v.scenario(); });
}
