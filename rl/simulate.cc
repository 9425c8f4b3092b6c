#include "wcs/rl/simulate.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <string>

#include "wcs/common/check.h"
#include "wcs/common/memory.h"

namespace wcs::rl {

namespace {
constexpr int kChunk = 128;  // episodes per work item; fixed so results never depend on threads

// One live episode's per-plant sums when every plant is scalar and plant i is state i:
// ce += d (q d) with d = x - x_op, de += success, we += p, over the m plants, in vectors. The
// cost and its sum stay two roundings, as in the general loop (where the cost has another use,
// so GCC never fuses them): this function is compiled without contraction on GCC (clang fuses
// only within one expression).
#if defined(__GNUC__) && !defined(__clang__)
__attribute__((optimize("fp-contract=off")))
#endif
void AddScalarPlantSums(int m, const double* x, const double* x_op, const double* q, const double* success,
                        const double* p, double* __restrict ce, double* __restrict de, double* __restrict we) {
  for (int i = 0; i < m; ++i) {
    const double d = x[i] - x_op[i];
    const double cost = d * (q[i] * d);
    ce[i] += cost;
    de[i] += success[i];
    we[i] += p[i];
  }
}

// After env.Step(p): adds each live episode's per-plant stage cost, packet outcome and power to
// pc, pd, pw (m x n), and counts in row 3 of sums the plants of the episodes that diverged at this
// step (a plant counts when its state is non-finite or beyond the bound, or its cost non-finite).
void AccumulatePlants(const System& system, const Environment& env, const Eigen::Ref<const Matrix>& p, Matrix* pc,
                      Matrix* pd, Matrix* pw, std::vector<unsigned char>* live, Matrix* sums) {
  const int n = env.size();
  const auto x = env.x();
  const auto success = env.success();
  const int m = system.m();
  bool scalar = true;
  for (const PlantModel& pm : system.plants()) scalar = scalar && pm.n == 1;
  if (scalar && m <= 64) {
    // Every plant scalar (the paper's systems): the same operations as the general loop below,
    // with the plants' constants and the columns' addresses hoisted out of the loops (the
    // general loop reloaded them for every plant: 17% of a baseline simulate).
    int offset[64];
    double x_op[64], q[64];
    for (int i = 0; i < m; ++i) {
      const PlantModel& pm = system.plants()[i];
      offset[i] = pm.offset;
      x_op[i] = pm.x_op[0];
      q[i] = pm.cost_Q(0, 0);
    }
    bool contiguous = true;  // plant i is state i (the paper's systems)
    for (int i = 0; i < m; ++i) contiguous = contiguous && offset[i] == i;
    unsigned char* alive = live->data();
    double* diverged_count = &(*sums)(3, 0);
    const Eigen::Index sums_ld = sums->rows();
    for (int e = 0; e < n; ++e) {
      if (!alive[e]) continue;
      const bool diverged_now = env.diverged(e);
      const double* xe = x.data() + e * x.outerStride();
      const double* se = success.data() + e * success.outerStride();
      const double* pe = p.data() + e * p.outerStride();
      double* ce = &(*pc)(0, e);
      double* de = &(*pd)(0, e);
      double* we = &(*pw)(0, e);
      if (contiguous && !diverged_now) {
        AddScalarPlantSums(m, xe, x_op, q, se, pe, ce, de, we);
        continue;
      }
      for (int i = 0; i < m; ++i) {
        const double v = xe[offset[i]], d = v - x_op[i];
        const double cost = d * (q[i] * d);
        ce[i] += cost;
        de[i] += se[i];
        we[i] += pe[i];
        if (diverged_now) {
          const bool bad = !std::isfinite(v) || std::abs(v) > Environment::kDivergenceBound;
          if (bad || !std::isfinite(cost)) diverged_count[i * sums_ld] += 1.0;
        }
      }
      if (diverged_now) alive[e] = 0;
    }
    return;
  }
  for (int e = 0; e < n; ++e) {
    if (!(*live)[e]) continue;
    const bool diverged_now = env.diverged(e);
    for (int i = 0; i < system.m(); ++i) {
      const PlantModel& pm = system.plants()[i];
      double cost;
      bool bad;
      if (pm.n == 1) {
        const double v = x(pm.offset, e), d = v - pm.x_op[0];
        cost = d * (pm.cost_Q(0, 0) * d);
        bad = !std::isfinite(v) || std::abs(v) > Environment::kDivergenceBound;
      } else {
        const Vector d = x.col(e).segment(pm.offset, pm.n) - pm.x_op;
        cost = d.dot(pm.cost_Q * d);
        const auto xs = x.col(e).segment(pm.offset, pm.n);
        bad = !xs.allFinite() || xs.cwiseAbs().maxCoeff() > Environment::kDivergenceBound;
      }
      (*pc)(i, e) += cost;
      (*pd)(i, e) += success(i, e);
      (*pw)(i, e) += p(i, e);
      if (diverged_now && (bad || !std::isfinite(cost))) (*sums)(3, i) += 1.0;
    }
    if (diverged_now) (*live)[e] = 0;
  }
}
}  // namespace

SimulationResult Simulate(const System& system, const policy::AllocationPolicy& policy,
                          const SimulationOptions& options) {
  return std::move(SimulateAll(system, {&policy}, options).front());
}

double SimulationMemoryBytes(const System& system, int num_policies, const SimulationOptions& options) {
  // Per policy: three values per episode (17 bytes), the recorded trajectory, and per thread one
  // environment of kChunk episodes.
  const double N = options.episodes, T = options.horizon, m = system.m();
  const double sd = system.state_dim(), in = system.input_dim();
  const double trajectory = options.record_trajectory ? 8.0 * (T + 1.0) * (2 * sd + 4.0 * m + in + 1) : 0.0;
  const double per_policy = 17.0 * N + trajectory + options.threads * 8.0 * kChunk * (4 * sd + 4.0 * m + in);
  return num_policies * per_policy;
}

std::vector<SimulationResult> SimulateAll(const System& system, const std::vector<const policy::AllocationPolicy*>& policies,
                                          const SimulationOptions& options) {
  WCS_REQUIRE(options.episodes > 0, "episodes must be > 0, got " << options.episodes);
  WCS_REQUIRE(options.horizon > 0, "horizon must be > 0, got " << options.horizon);
  WCS_REQUIRE(options.threads > 0, "threads must be > 0, got " << options.threads);
  WCS_CHECK(!policies.empty(), "SimulateAll needs at least one policy");
  const int N = options.episodes, T = options.horizon, m = system.m();
  const int P = static_cast<int>(policies.size());
  const double gamma = system.spec().discount;
  {
    // Checked before any of it is allocated.
    RequireMemory(SimulationMemoryBytes(system, P, options), "the simulation",
                  std::to_string(P) + " policies x " + std::to_string(N) + " episodes" +
                      (options.record_trajectory ? " and a trajectory of " + std::to_string(T) + " steps" : ""),
                  "lower test.episodes (--episodes), test.horizon (--horizon) or the number of policies");
  }
  std::vector<SimulationResult> results(P);
  for (SimulationResult& result : results) {
    result.cost.setZero(N);
    result.discounted_cost.setZero(N);
    result.power.setZero(N);
    result.diverged.assign(N, 0);
    if (options.record_trajectory) {
      Trajectory tr;
      tr.x.setZero(system.state_dim(), T + 1);
      tr.x_obs.setZero(system.state_dim(), T);
      tr.h.setZero(m, T);
      tr.h_obs.setZero(m, T);
      tr.p.setZero(m, T);
      tr.success.setZero(m, T);
      tr.u.setZero(system.input_dim(), T);
      tr.stage_cost.setZero(T);
      result.trajectory = std::move(tr);
    }
  }
  const int chunks = (N + kChunk - 1) / kChunk;
  std::exception_ptr failure;
  int episodes_done = 0;  // for options.progress, under its critical section
  std::vector<std::vector<plants::IntegratorStats>> stats(P, std::vector<plants::IntegratorStats>(chunks));
  // Per-plant sums of each chunk (added in chunk order at the end, so independent of threads):
  // rows cost, delivered, power, diverged, and column m holds the chunk's non-diverged episodes.
  std::vector<std::vector<Matrix>> plant_sums(options.per_plant ? P : 0, std::vector<Matrix>(chunks));
  std::vector<SaturationCount> saturation(P);  // integer sums: the same in any order

#pragma omp parallel num_threads(options.threads)
  {
    // One environment per policy; the first draws each step's random numbers and the others take
    // them (Environment::FollowDraws): every policy sees the same draws, drawn once.
    std::vector<Environment> envs;
    envs.reserve(P);
    for (int k = 0; k < P; ++k) envs.emplace_back(system, std::min(kChunk, N));
    for (int k = 1; k < P; ++k) envs[k].FollowDraws(&envs[0]);
    Matrix p(m, std::min(kChunk, N));
    // Per-plant accumulators of the chunk's episodes: cost, delivered packets, power (m x n each).
    std::vector<Matrix> pc(P), pd(P), pw(P);
    std::vector<std::vector<unsigned char>> live(P);
#pragma omp for schedule(dynamic, 1)
    for (int c = 0; c < chunks; ++c) {
      try {
        const int first = c * kChunk;
        const int n = std::min(kChunk, N - first);
        std::vector<plants::IntegratorStats> before(P);
        for (int k = 0; k < P; ++k) {
          before[k] = envs[k].integrator_stats();
          envs[k].Reset(options.seed, options.first_episode + first, n);
          if (results[k].trajectory && c == 0) results[k].trajectory->x.col(0) = envs[k].x().col(0);
          if (options.per_plant) {
            pc[k].setZero(m, n);
            pd[k].setZero(m, n);
            pw[k].setZero(m, n);
            live[k].assign(n, 1);
            plant_sums[k][c].setZero(4, m + 1);
          }
        }
        double discount = 1.0;
        for (int t = 0; t < T; ++t) {
          for (int k = 0; k < P; ++k) {
            Environment& env = envs[k];
            SimulationResult& result = results[k];
            env.Observe();
            auto pb = p.leftCols(n);
            policies[k]->Allocate(env.observation(), pb);
            if (system.layout().scheduled())  // the channel rule, naming the policy that broke it
              policy::CheckChannels(system.layout(), pb, "policy '" + policies[k]->name() + "'");
            env.Step(pb);
            if (options.per_plant) AccumulatePlants(system, env, pb, &pc[k], &pd[k], &pw[k], &live[k], &plant_sums[k][c]);
            result.cost.segment(first, n) += env.stage_cost();
            result.discounted_cost.segment(first, n) += discount * env.stage_cost();
            result.power.segment(first, n) += pb.colwise().sum().transpose() / T;
            if (result.trajectory && c == 0) {
              Trajectory& tr = *result.trajectory;
              tr.x_obs.col(t) = env.x_obs().col(0);
              tr.h.col(t) = env.h().col(0);
              tr.h_obs.col(t) = env.h_obs().col(0);
              tr.p.col(t) = pb.col(0);
              tr.success.col(t) = env.success().col(0);
              tr.u.col(t) = env.u_applied().col(0);
              tr.x.col(t + 1) = env.x().col(0);
              tr.stage_cost[t] = env.stage_cost()[0];
            }
          }
          discount *= gamma;
        }
        for (int k = 0; k < P; ++k) {
          for (int e = 0; e < n; ++e) results[k].diverged[first + e] = envs[k].diverged(e) ? 1 : 0;
          if (envs[k].has_input_limits()) {
            SaturationCount chunk;
            for (int e = 0; e < n; ++e) {
              chunk.clipped += envs[k].clipped_inputs(e);
              chunk.applied += envs[k].limited_inputs(e);
            }
#pragma omp critical(wcs_simulate_saturation)
            {
              saturation[k].clipped += chunk.clipped;
              saturation[k].applied += chunk.applied;
            }
          }
          if (options.per_plant) {
            Matrix& sums = plant_sums[k][c];
            for (int e = 0; e < n; ++e) {
              if (envs[k].diverged(e)) continue;
              sums.block(0, 0, 1, m) += pc[k].col(e).transpose();
              sums.block(1, 0, 1, m) += pd[k].col(e).transpose();
              sums.block(2, 0, 1, m) += pw[k].col(e).transpose();
              sums(0, m) += 1.0;
            }
          }
          const plants::IntegratorStats after = envs[k].integrator_stats();
          stats[k][c].steps = after.steps - before[k].steps;
          stats[k][c].rhs_evals = after.rhs_evals - before[k].rhs_evals;
          stats[k][c].jac_evals = after.jac_evals - before[k].jac_evals;
          stats[k][c].error_test_fails = after.error_test_fails - before[k].error_test_fails;
          stats[k][c].nonlinear_fails = after.nonlinear_fails - before[k].nonlinear_fails;
        }
        if (options.progress) {
#pragma omp critical(wcs_simulate_progress)
          {
            episodes_done += n;
            options.progress(episodes_done);
          }
        }
      } catch (...) {
#pragma omp critical(wcs_simulate_failure)
        if (!failure) failure = std::current_exception();
      }
    }
  }
  if (failure) std::rethrow_exception(failure);
  bool limits = false;
  for (const PlantModel& pm : system.plants()) limits = limits || pm.input_limits.size() != 0;
  for (int k = 0; k < P; ++k) {
    if (limits) results[k].saturation = saturation[k];
    for (const auto& s : stats[k]) {
      results[k].integrator.steps += s.steps;
      results[k].integrator.rhs_evals += s.rhs_evals;
      results[k].integrator.jac_evals += s.jac_evals;
      results[k].integrator.error_test_fails += s.error_test_fails;
      results[k].integrator.nonlinear_fails += s.nonlinear_fails;
    }
    if (options.per_plant) {
      Matrix total = Matrix::Zero(4, m + 1);
      for (const Matrix& s : plant_sums[k]) total += s;
      PlantBreakdown pb;
      const double kept = total(0, m);
      pb.episodes = static_cast<int>(kept);
      pb.cost = total.block(0, 0, 1, m).transpose() / kept;
      pb.delivered = total.block(1, 0, 1, m).transpose() / (kept * T);
      pb.power = total.block(2, 0, 1, m).transpose() / (kept * T);
      for (int i = 0; i < m; ++i) pb.diverged.push_back(static_cast<int>(total(3, i)));
      results[k].plants = std::move(pb);
    }
  }
  return results;
}

CostSummary Summarise(const Vector& cost, const std::vector<unsigned char>& diverged) {
  CostSummary s;
  s.episodes = static_cast<int>(cost.size());
  std::vector<double> ok;
  ok.reserve(cost.size());
  for (Eigen::Index e = 0; e < cost.size(); ++e) {
    if (diverged[e] || !std::isfinite(cost[e])) ++s.diverged;
    else ok.push_back(cost[e]);
  }
  const auto k = static_cast<double>(ok.size());
  if (ok.empty()) {
    s.mean = s.std_dev = s.std_error = s.median = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  double sum = 0.0;
  for (double v : ok) sum += v;
  s.mean = sum / k;
  // Deviations are scaled by the largest one before squaring: costs of episodes that stayed just
  // below the divergence bound reach ~1e200, whose squares would overflow to inf.
  double scale = 0.0;
  for (double v : ok) scale = std::max(scale, std::abs(v - s.mean));
  double ss = 0.0;
  if (scale > 0.0) {
    for (double v : ok) {
      const double d = (v - s.mean) / scale;
      ss += d * d;
    }
  }
  s.std_dev = ok.size() > 1 ? scale * std::sqrt(ss / (k - 1)) : 0.0;
  s.std_error = s.std_dev / std::sqrt(k);
  std::sort(ok.begin(), ok.end());
  const std::size_t h = ok.size() / 2;
  s.median = ok.size() % 2 ? ok[h] : 0.5 * (ok[h - 1] + ok[h]);
  return s;
}

}  // namespace wcs::rl
