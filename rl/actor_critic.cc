// The actor-critic and PPO phases of a Trainer iteration (wcs/rl/critic.h, wcs/rl/ppo.h): the
// critic's values, GAE, the critic's fit, and PPO's minibatch epochs. Every sum runs over fixed
// blocks of samples added in block order, and every shuffle is a function of (seed, iteration,
// epoch), so results do not depend on the thread count and a resumed run repeats them exactly.

#include <algorithm>
#include <cmath>
#include <exception>

#include "wcs/common/check.h"
#include "wcs/common/random.h"
#include "wcs/rl/critic.h"
#include "wcs/rl/ppo.h"
#include "wcs/rl/reinforce.h"

namespace wcs::rl {

using random::Purpose;
using random::RandomStream;

namespace {

constexpr int kBlock = 500;  // samples per work item (as the REINFORCE gradient's blocks)

// Runs body(c, first, n) over the fixed blocks of `block` out of N items; rethrows the first
// exception. Each block writes only its own slots.
template <typename Body>
void ForBlocks(Eigen::Index N, int threads, Body&& body, int block = kBlock) {
  const int blocks = static_cast<int>((N + block - 1) / block);
  std::exception_ptr failure;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int c = 0; c < blocks; ++c) {
    try {
      const Eigen::Index first = Eigen::Index{c} * block;
      body(c, first, std::min<Eigen::Index>(block, N - first));
    } catch (...) {
#pragma omp critical(wcs_actor_critic_failure)
      if (!failure) failure = std::current_exception();
    }
  }
  if (failure) std::rethrow_exception(failure);
}

int Blocks(Eigen::Index N) { return static_cast<int>((N + kBlock - 1) / kBlock); }

// Column of episode e, step t in the chunk-major store of the rollout.
Eigen::Index Column(int e, int t, int N, int T, int chunk) {
  const int first = (e / chunk) * chunk, n = std::min(chunk, N - first);
  return Eigen::Index{first} * T + Eigen::Index{t} * n + (e - first);
}

// A permutation of 0..S-1 (Fisher-Yates) from one stream.
std::vector<Eigen::Index> Shuffled(Eigen::Index S, RandomStream rs) {
  std::vector<Eigen::Index> p(S);
  for (Eigen::Index i = 0; i < S; ++i) p[i] = i;
  for (Eigen::Index i = S - 1; i > 0; --i) {
    const auto j = static_cast<Eigen::Index>(rs.NextU64() % static_cast<std::uint64_t>(i + 1));
    std::swap(p[i], p[j]);
  }
  return p;
}

}  // namespace

void Trainer::RestoreCritic(const Eigen::VectorXd& params, bool fitted, Vector offset, Vector scale, double target_offset,
                            double target_scale, const Adam& adam) {
  WCS_REQUIRE(critic_ != nullptr, "checkpoint: holds a critic, but the learner has none (learner.algorithm reinforce)");
  WCS_REQUIRE(params.size() == critic_->num_params() && adam.first_moment().size() == critic_->num_params(),
              "checkpoint: critic: expected " << critic_->num_params() << " parameters, got " << params.size());
  critic_->set_params(params);
  if (fitted) critic_->set_normalisation(std::move(offset), std::move(scale), target_offset, target_scale);
  *critic_adam_ = adam;
}

void Trainer::CriticAdvantages(int it, const std::vector<unsigned char>& diverged, int chunk) {
  const int N = N_, T = T_;
  const double gamma = sys_.spec().discount;
  const Eigen::Index cols = Eigen::Index{N} * T;
  // Per column: 1 for a live episode's sample, 0 for a diverged one; the return so far.
  Vector live(cols), ret(cols);
  for (int e = 0; e < N; ++e)
    for (int t = 0; t < T; ++t) {
      const Eigen::Index c = Column(e, t, N, T, chunk);
      live[c] = diverged[e] ? 0.0 : 1.0;
      ret[c] = diverged[e] ? 0.0 : A_(e, t);
    }
  if (!critic_->fitted()) critic_->Fit(F_, ret, live);  // the first iteration of a run

  if (static_cast<int>(critic_ws_.size()) < Blocks(cols)) critic_ws_.resize(Blocks(cols));
  Vector vcol(cols);
  ForBlocks(cols, o_.threads, [&](int c, Eigen::Index first, Eigen::Index n) {
    critic_->Values(F_.middleCols(first, n), &critic_ws_[c], vcol.segment(first, n));
  });
  // Per-step returns u_t = G_t - gamma G_{t+1} of the live episodes; GAE; TD(lambda) targets.
  Matrix U = Matrix::Zero(N, T), V = Matrix::Zero(N, T), adv;
  for (int e = 0; e < N; ++e) {
    if (diverged[e]) continue;
    for (int t = 0; t < T; ++t) {
      U(e, t) = A_(e, t) - (t + 1 < T ? gamma * A_(e, t + 1) : 0.0);
      V(e, t) = vcol[Column(e, t, N, T, chunk)];
    }
  }
  Gae(U, V, gamma, o_.ac.gae_lambda, &adv);
  Vector target(cols);
  for (int e = 0; e < N; ++e)
    for (int t = 0; t < T; ++t) {
      target[Column(e, t, N, T, chunk)] = diverged[e] ? 0.0 : adv(e, t) + V(e, t);
      A_(e, t) = diverged[e] ? 0.0 : adv(e, t);
    }

  // Fit the critic: epochs of shuffled minibatches of the live samples, mean squared error.
  std::vector<Eigen::Index> alive;
  for (Eigen::Index c = 0; c < cols; ++c)
    if (live[c] != 0.0) alive.push_back(c);
  const Eigen::Index S = static_cast<Eigen::Index>(alive.size());
  const int M = static_cast<int>(std::min<Eigen::Index>(o_.ac.critic_minibatches, S));
  const std::uint64_t seed = random::Mix64(train_seed_ ^ 0x637269746963ULL);  // "critic"
  const int d = critic_->feature_dim();
  Eigen::VectorXd theta = critic_->params();
  std::vector<Eigen::VectorXd> parts;
  for (int ep = 0; ep < o_.ac.critic_epochs; ++ep) {
    const std::vector<Eigen::Index> perm = Shuffled(S, RandomStream(seed, Purpose::kTraining, it, ep));
    for (int b = 0; b < M; ++b) {
      const Eigen::Index lo = S * b / M, len = S * (b + 1) / M - lo;
      Matrix f(d, len);
      Vector y(len);
      for (Eigen::Index j = 0; j < len; ++j) {
        f.col(j) = F_.col(alive[perm[lo + j]]);
        y[j] = target[alive[perm[lo + j]]];
      }
      const Vector w = Vector::Constant(len, 1.0 / static_cast<double>(len));
      parts.assign(Blocks(len), Eigen::VectorXd::Zero(critic_->num_params()));
      if (static_cast<int>(critic_ws_.size()) < Blocks(len)) critic_ws_.resize(Blocks(len));
      ForBlocks(len, o_.threads, [&](int c, Eigen::Index first, Eigen::Index n) {
        critic_->Loss(f.middleCols(first, n), y.segment(first, n), w.segment(first, n), &critic_ws_[c], &parts[c]);
      });
      Eigen::VectorXd grad = Eigen::VectorXd::Zero(critic_->num_params());
      for (const auto& g : parts) grad += g;
      if (!grad.allFinite()) continue;
      critic_adam_->Step(theta, grad, o_.ac.critic_learning_rate);
      critic_->set_params(theta);
    }
  }
}

void Trainer::PpoUpdate(int it, const std::vector<unsigned char>& diverged, int chunk, double sigma, IterationStats& st) {
  const int N = N_, T = T_, k = policy_.k();
  const Eigen::Index cols = Eigen::Index{N} * T;
  // The live samples, their actions a = mu_old + sigma z and old means (the rollout's output layer).
  std::vector<Eigen::Index> alive;
  for (int e = 0; e < N; ++e)
    if (!diverged[e])
      for (int t = 0; t < T; ++t) alive.push_back(Column(e, t, N, T, chunk));
  std::sort(alive.begin(), alive.end());
  const Eigen::Index S = static_cast<Eigen::Index>(alive.size());
  const Eigen::Map<const Matrix> mu_old(act_.back().data(), k, cols);
  const int M = static_cast<int>(std::min<Eigen::Index>(o_.ac.ppo_minibatches, S));
  const std::uint64_t seed = random::Mix64(train_seed_ ^ 0x70706fULL);  // "ppo"
  const int nx = sys_.state_dim();
  const double total = static_cast<double>(S);
  Eigen::VectorXd theta = policy_.params();
  std::vector<Eigen::VectorXd> parts;
  int steps = 0, skipped = 0;
  for (int ep = 0; ep < o_.ac.ppo_epochs; ++ep) {
    const std::vector<Eigen::Index> perm = Shuffled(S, RandomStream(seed, Purpose::kTraining, it, ep));
    for (int b = 0; b < M; ++b) {
      const Eigen::Index lo = S * b / M, len = S * (b + 1) / M - lo;
      Matrix x(nx, len), h(H_.rows(), len), a(k, len), mu(k, len);
      Vector w(len);
      // W_ holds A / S (S live samples); a minibatch of len takes the mean: A / len.
      const double rescale = total / static_cast<double>(len);
      for (Eigen::Index j = 0; j < len; ++j) {
        const Eigen::Index c = alive[perm[lo + j]];
        x.col(j) = X_.col(c);
        h.col(j) = H_.col(c);
        mu.col(j) = mu_old.col(c);
        a.col(j) = mu.col(j) + sigma * Z_.col(c);
        w[j] = W_[c] * rescale;
      }
      if (static_cast<int>(ppo_ws_.size()) < Blocks(len)) ppo_ws_.resize(Blocks(len));
      parts.assign(Blocks(len), Eigen::VectorXd::Zero(policy_.num_params()));
      ForBlocks(len, o_.threads, [&](int c, Eigen::Index first, Eigen::Index n) {
        Eigen::Ref<Vector> g(parts[c]);
        PpoSurrogate(policy_, x.middleCols(first, n), h.middleCols(first, n), a.middleCols(first, n),
                     mu.middleCols(first, n), sigma, w.segment(first, n), o_.ac.ppo_clip, &ppo_ws_[c], &g);
      });
      Eigen::VectorXd grad = Eigen::VectorXd::Zero(policy_.num_params());
      for (const auto& g : parts) grad += g;
      const double norm = grad.norm();
      if (steps + skipped == 0) st.grad_norm = norm;
      if (!std::isfinite(norm) || norm == 0.0) {
        ++skipped;
        continue;
      }
      if (o_.grad_clip > 0 && norm > o_.grad_clip) grad *= o_.grad_clip / norm;
      adam_.Step(theta, grad, st.learning_rate);
      policy_.set_params(theta);
      ++steps;
    }
  }
  st.skipped = steps == 0 ? 1 : 0;
}

}  // namespace wcs::rl
