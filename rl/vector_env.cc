#include "wcs/rl/vector_env.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <exception>

#include "wcs/common/check.h"

namespace wcs::rl {

namespace {

using ConstMap = Eigen::Map<const Matrix>;
using MutMap = Eigen::Map<Matrix>;

// A number for a message: ten significant digits, so that a sum of 0.3s reads 3.2, not
// 3.1999999999999993.
std::string Readable(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// Copies `src` (rows x n) into columns [first, first + n) of the column-major buffer `dst`.
template <class Src>
void PutColumns(double* dst, int first, const Src& src) {
  if (dst == nullptr) return;
  MutMap(dst + static_cast<Eigen::Index>(first) * src.rows(), src.rows(), src.cols()) = src;
}

}  // namespace

VectorEnv::VectorEnv(const System& system, const VectorEnvOptions& options) : sys_(system), options_(options) {
  if (options.num_envs <= 0)
    throw InputError("num_envs", "expected a positive number of environments, got " + std::to_string(options.num_envs));
  if (options.horizon <= 0)
    throw InputError("horizon", "expected a positive number of steps, got " + std::to_string(options.horizon));
  if (options.threads <= 0)
    throw InputError("threads", "expected a positive number of threads, got " + std::to_string(options.threads));
  seed_ = options.seed;
  const int N = options.num_envs;
  const int blocks = (N + kBlock - 1) / kBlock;
  envs_.reserve(blocks);
  // Every block has the capacity of the first, as rl::Simulate's chunks do: in nonlinear mode
  // the integrated system has `capacity` columns (the unused ones at rest), which CVODE's error
  // norm sees.
  for (int b = 0; b < blocks; ++b) envs_.emplace_back(system, std::min(kBlock, N));
}

template <class F>
void VectorEnv::ForEachBlock(const F& f) {
  const int blocks = static_cast<int>(envs_.size());
  const int threads = std::min(options_.threads, blocks);
  std::exception_ptr failure;
  // Static: each thread takes a contiguous run of blocks (the blocks cost the same), with no
  // dispatch per block; one thread runs without a parallel region at all.
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
  for (int b = 0; b < blocks; ++b) {
    try {
      f(b);
    } catch (...) {
#pragma omp critical(wcs_vector_env_failure)
      if (!failure) failure = std::current_exception();
    }
  }
  if (failure) std::rethrow_exception(failure);
}

void VectorEnv::WriteObservation(int b, const VectorEnvOutput& out, bool final) const {
  const Environment& env = envs_[b];
  const int first = b * kBlock;
  PutColumns(final ? out.final_x_obs : out.x_obs, first, env.x_obs());
  PutColumns(final ? out.final_h_obs : out.h_obs, first, env.h_obs());
  PutColumns(final ? out.final_x : out.x, first, env.x());
  PutColumns(final ? out.final_h : out.h, first, env.h());
  if (!final && out.episode != nullptr)
    for (int e = 0; e < env.size(); ++e) out.episode[first + e] = static_cast<std::int64_t>(env.first_episode() + e);
}

void VectorEnv::Reset(const std::uint64_t* new_seed, const VectorEnvOutput& out) {
  if (new_seed != nullptr) {
    seed_ = *new_seed;
    next_first_ = 0;
  }
  first_ = next_first_;
  next_first_ += static_cast<std::uint64_t>(options_.num_envs);
  t_ = 0;
  started_ = true;
  ForEachBlock([&](int b) {
    Environment& env = envs_[b];
    env.Reset(seed_, first_ + static_cast<std::uint64_t>(b) * kBlock, std::min(kBlock, options_.num_envs - b * kBlock));
    env.Observe();
    WriteObservation(b, out, false);
  });
}

void VectorEnv::CheckAllocation(const double* p, double rel_tol) const {
  const int m = sys_.m();
  const double budget = sys_.spec().p_max;
  for (int e = 0; e < options_.num_envs; ++e) {
    const double* col = p + static_cast<std::ptrdiff_t>(e) * m;
    double sum = 0.0;
    for (int i = 0; i < m; ++i) {
      if (!std::isfinite(col[i]))
        throw InputError("actions[" + std::to_string(e) + "]",
                         "expected finite powers, got " + ShortestNumber(col[i]) + " for plant " + std::to_string(i));
      if (col[i] < 0.0)
        throw InputError("actions[" + std::to_string(e) + "]", "expected powers >= 0, got " + ShortestNumber(col[i]) +
                                                                   " for plant " + std::to_string(i));
      sum += col[i];
    }
    if (sum > budget * (1.0 + rel_tol))
      throw InputError("actions[" + std::to_string(e) + "]", "expected powers summing to at most the budget " +
                                                                 ShortestNumber(budget) + ", got a sum of " +
                                                                 Readable(sum));
    if (sys_.layout().scheduled()) {  // the channel rule (docs/scheduling.md)
      int on = 0;
      for (int i = 0; i < m; ++i) on += col[i] > 0.0 ? 1 : 0;
      if (on > sys_.spec().channels)
        throw InputError("actions[" + std::to_string(e) + "]",
                         "expected at most channel.channels = " + std::to_string(sys_.spec().channels) +
                             " powers > 0, got " + std::to_string(on));
    }
  }
}

bool VectorEnv::Step(const double* p, const VectorEnvOutput& out, double rel_tol) {
  WCS_CHECK(started_, "VectorEnv::Step before Reset");
  CheckAllocation(p, rel_tol);
  const int m = sys_.m();
  const bool truncate = t_ + 1 == options_.horizon;
  const std::uint64_t next_first = next_first_;
  ForEachBlock([&](int b) {
    Environment& env = envs_[b];
    const int first = b * kBlock, n = env.size();
    env.Step(ConstMap(p + static_cast<std::ptrdiff_t>(first) * m, m, n));
    for (int e = 0; e < n; ++e) {
      if (out.reward != nullptr) out.reward[first + e] = -env.stage_cost()[e];
      if (out.terminated != nullptr) out.terminated[first + e] = env.diverged(e);
      if (out.truncated != nullptr) out.truncated[first + e] = truncate;
    }
    PutColumns(out.success, first, env.success());
    PutColumns(out.u, first, env.u_applied());
    if (truncate) {
      env.Observe();  // the observation at t = T: the draws of step T, which no decision uses
      WriteObservation(b, out, true);
      env.Reset(seed_, next_first + static_cast<std::uint64_t>(first), n);
    }
    env.Observe();
    WriteObservation(b, out, false);
  });
  if (truncate) {
    t_ = 0;
    first_ = next_first_;
    next_first_ += static_cast<std::uint64_t>(options_.num_envs);
  } else {
    ++t_;
  }
  return truncate;
}

plants::IntegratorStats VectorEnv::integrator_stats() const {
  plants::IntegratorStats total;
  for (const Environment& env : envs_) {
    const plants::IntegratorStats s = env.integrator_stats();
    total.steps += s.steps;
    total.rhs_evals += s.rhs_evals;
    total.jac_evals += s.jac_evals;
    total.error_test_fails += s.error_test_fails;
    total.nonlinear_fails += s.nonlinear_fails;
  }
  return total;
}

}  // namespace wcs::rl
