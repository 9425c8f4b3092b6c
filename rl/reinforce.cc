#include "wcs/rl/reinforce.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <string>

#include "wcs/common/check.h"
#include "wcs/common/memory.h"
#include "wcs/common/random.h"
#include "wcs/policy/baselines.h"
#include "wcs/policy/dirichlet.h"
#include "wcs/policy/scheduling_baselines.h"
#include "wcs/policy/water_fill_head.h"

namespace wcs::rl {

using random::Purpose;
using random::RandomStream;

namespace {

// Work items have fixed sizes, so that sums never depend on the number of threads.
constexpr int kChunk = 50;         // episodes per rollout work item
static_assert(kChunk % 2 == 0, "paired rollouts (learner.baseline = paired) never straddle two work items");
constexpr int kGradBlock = 500;    // samples (episode-steps) per gradient work item
constexpr int kPretrainBlock = 256;  // samples per pre-training work item (a minibatch is 4 of them)

// Runs `body(c, first, n)` over fixed chunks of `chunk` items out of N on `threads` threads and
// rethrows the first exception. Each chunk writes only its own slots, so results are
// independent of order.
template <typename Body>
void ForChunks(int N, int threads, Body&& body, int chunk = kChunk) {
  const int chunks = (N + chunk - 1) / chunk;
  std::exception_ptr failure;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int c = 0; c < chunks; ++c) {
    try {
      const int first = c * chunk;
      body(c, first, std::min(chunk, N - first));
    } catch (...) {
#pragma omp critical(wcs_reinforce_failure)
      if (!failure) failure = std::current_exception();
    }
  }
  if (failure) std::rethrow_exception(failure);
}

int NumChunks(int N, int chunk = kChunk) { return (N + chunk - 1) / chunk; }

}  // namespace

const char* ToString(ReturnKind r) {
  switch (r) {
    case ReturnKind::kCost: return "cost";
    case ReturnKind::kLogCost: return "log-cost";
    case ReturnKind::kScaledCost: return "scaled-cost";
  }
  return "?";
}

const char* ToString(Baseline b) { return b == Baseline::kPaired ? "paired" : "batch"; }

void TrainOptions::Validate() const {
  WCS_REQUIRE(iterations >= 0, "train.iterations must be >= 0, got " << iterations);
  WCS_REQUIRE(episodes >= 0, "train.episodes must be >= 0, got " << episodes);
  WCS_REQUIRE(horizon >= 0, "train.horizon must be >= 0, got " << horizon);
  WCS_REQUIRE(threads >= 1, "threads must be >= 1, got " << threads);
  WCS_REQUIRE(std_initial > 0 && std_final > 0 && std::isfinite(std_initial) && std::isfinite(std_final),
              "learner.std_initial and learner.std_final must be > 0");
  WCS_REQUIRE(learning_rate > 0 && final_learning_rate > 0, "learner.learning_rate and final_learning_rate must be > 0");
  WCS_REQUIRE(grad_clip >= 0, "learner.grad_clip must be >= 0, got " << grad_clip);
  WCS_REQUIRE(initial_scale_min > 0 && initial_scale_max >= initial_scale_min,
              "learner.initial_scale: expected 0 < min <= max, got [" << initial_scale_min << ", " << initial_scale_max << "]");
  WCS_REQUIRE(std::isfinite(average_power) && average_power >= 0,
              "learner.constraint.average_power: expected a number >= 0, got " << average_power);
  WCS_REQUIRE(std::isfinite(dual_step) && dual_step >= 0 && (average_power == 0 || dual_step > 0),
              "learner.constraint.dual_step: expected a number > 0 with an average power, got " << dual_step);
  WCS_REQUIRE(pretrain_iterations >= 0, "learner.pretrain_iterations must be >= 0, got " << pretrain_iterations);
  WCS_REQUIRE(pretrain_learning_rate > 0, "learner.pretrain_learning_rate must be > 0");
  WCS_REQUIRE(returns != ReturnKind::kScaledCost || ac.algorithm == Algorithm::kReinforce,
              "expected learner.returns = cost or log-cost with learner.algorithm = "
                  << ToString(ac.algorithm) << " (the critic's targets are sums of per-step signals), got scaled-cost");
  WCS_REQUIRE(baseline == Baseline::kBatch || ac.algorithm == Algorithm::kReinforce,
              "expected learner.baseline = batch with learner.algorithm = " << ToString(ac.algorithm)
                                                                            << " (its baseline is the critic), got paired");
  ac.Validate();
}

double Trainer::DualUpdate(double lambda, double step, double measured, double target) {
  if (!std::isfinite(measured)) return lambda;
  return std::max(0.0, lambda + step * (measured - target));
}

std::uint64_t Trainer::TrainingSeed(std::uint64_t seed) {
  return random::Mix64(seed ^ 0x747261696e696e67ULL);  // "training"
}

Trainer::Trainer(const System& system, policy::LearnedPolicy& policy, TrainOptions options)
    : sys_(system), policy_(policy), o_((options.Validate(), options)), adam_(policy.num_params()) {
  N_ = o_.episodes > 0 ? o_.episodes : sys_.spec().train_episodes;
  T_ = o_.horizon > 0 ? o_.horizon : sys_.spec().train_horizon;
  train_seed_ = TrainingSeed(o_.seed);
  WCS_CHECK(policy.m() == sys_.m() && policy.state_dim() == sys_.state_dim() &&
                policy.fading_memory() == sys_.layout().fading_memory,
            "policy does not fit the system");
  // The time input is the fraction of this horizon still to go (studies::RunTrainJob sets it).
  WCS_REQUIRE(!policy.config().time_input || policy.config().time_horizon == T_,
              "policy.time_input: expected the policy's time horizon to be the training horizon " << T_ << ", got "
                                                                                                  << policy.config().time_horizon);
  // PPO's ratio is that of the Gaussian head; the scheduling head's choice of plants is not in it.
  WCS_REQUIRE(!(o_.ac.algorithm == Algorithm::kPpo && sys_.layout().scheduled()),
              "learner.algorithm: expected reinforce or actor-critic with channel.channels = "
                  << sys_.spec().channels << " < m = " << sys_.m()
                  << " (PPO's ratio does not include the scheduling head's choice), got ppo");
  // PPO's ratio is that of the Gaussian head's logits.
  WCS_REQUIRE(!(o_.ac.algorithm == Algorithm::kPpo && policy.dirichlet()),
              "learner.algorithm: expected reinforce or actor-critic with learner.policy.head = dirichlet (PPO's "
              "ratio is that of the Gaussian-softmax head), got ppo");
  // The stored batch of an iteration (Iterate): per step and episode the k head outputs, three
  // returns/baselines and every layer's activations (per network column); checked before any of
  // it is allocated.
  double per_step = policy.k() + 3.0;
  if (policy.deep_set()) {
    per_step += policy.k() + policy.state_dim() + policy.m();  // mu and the observation, re-run in the gradient phase
  } else {
    const double per = static_cast<double>(policy.k()) / policy.network().output_dim();
    for (int size : policy.network().layer_sizes()) per_step += per * size;
  }
  if (o_.ac.algorithm != Algorithm::kReinforce) {
    critic_ = std::make_unique<Critic>(sys_.layout(), T_, o_.ac.critic_hidden);
    critic_->Initialize(random::Mix64(train_seed_ ^ 0x637269746963ULL));  // "critic"
    critic_adam_ = std::make_unique<Adam>(critic_->num_params());
    per_step += critic_->feature_dim();
    if (o_.ac.algorithm == Algorithm::kPpo && !policy.deep_set()) per_step += sys_.state_dim() + sys_.m();
  }
  RequireMemory(8.0 * N_ * T_ * per_step, "training",
                std::to_string(N_) + " episodes x " + std::to_string(T_) + " steps x " +
                    std::to_string(static_cast<long long>(per_step)) + " stored values per step of 8 bytes",
                "lower learner.episodes (--episodes), learner.horizon (--horizon) or the network size");
}

namespace {

// Initial-state scales of a batch: s = exp(U(log min, log max)), one per global episode.
Vector InitialScales(std::uint64_t seed, std::uint64_t first, int n, double lo, double hi) {
  Vector s = Vector::Ones(n);
  if (hi > lo) {
    for (int e = 0; e < n; ++e) {
      RandomStream rs(seed, Purpose::kTraining, first + e, 0);
      s[e] = std::exp(std::log(lo) + (std::log(hi) - std::log(lo)) * rs.Uniform());
    }
  } else {
    s.setConstant(lo);
  }
  return s;
}

}  // namespace

PretrainStats Trainer::Prepare() {
  // Observations along rollouts of the control-aware heuristic, from the training distribution:
  // the data for the fixed input scaling and for pre-training.
  const int m = sys_.m(), nx = sys_.state_dim(), k = policy_.k();
  const std::uint64_t seed = random::Mix64(train_seed_ ^ 0x7072657472616eULL);  // "pretran"
  const int N = N_, T = T_;
  // H holds the policy's fading input [h_obs; h_past] ((1 + K) m rows with fading memory K),
  // then the time to go with the time input.
  const int mh = policy_.fading_rows();
  const Eigen::Index mk = Eigen::Index{m} * (1 + sys_.layout().fading_memory);
  Matrix X(nx, Eigen::Index{N} * T), H(mh, Eigen::Index{N} * T), P(m, Eigen::Index{N} * T);
  // With fewer channels than plants the heuristic is its scheduling form (largest-x-first).
  const policy::ControlAwarePolicy control_aware(sys_.layout());
  const policy::LargestFirstPolicy largest_first(sys_.layout());
  const policy::AllocationPolicy& heuristic =
      sys_.layout().scheduled() ? static_cast<const policy::AllocationPolicy&>(largest_first) : control_aware;
  ForChunks(N, o_.threads, [&](int, int first, int n) {
    Environment env(sys_, n);
    const Vector scales = InitialScales(seed, first, n, o_.initial_scale_min, o_.initial_scale_max);
    env.Reset(seed, first, n, &scales);
    Matrix p(m, n);
    for (int t = 0; t < T; ++t) {
      env.Observe();
      heuristic.Allocate(env.observation(), p);
      const Eigen::Index col = Eigen::Index{first} * T + Eigen::Index{t} * n;
      X.middleCols(col, n) = env.x_obs();
      H.block(0, col, mk, n) = env.policy_fading();
      if (mh > mk) H.block(mk, col, 1, n).setConstant(policy_.TimeToGo(t));
      P.middleCols(col, n) = p;
      env.Step(p);
    }
  });
  // Diverged heuristic episodes would poison the scaling; drop non-finite columns.
  std::vector<Eigen::Index> keep;
  for (Eigen::Index c = 0; c < X.cols(); ++c)
    if (X.col(c).allFinite() && H.col(c).allFinite()) keep.push_back(c);
  WCS_REQUIRE(keep.size() > 1, "pre-training: every heuristic rollout diverged; the scenario is too unstable to learn on");
  if (keep.size() < static_cast<std::size_t>(X.cols())) {
    Matrix X2(nx, keep.size()), H2(mh, keep.size()), P2(m, keep.size());
    for (std::size_t j = 0; j < keep.size(); ++j) {
      X2.col(j) = X.col(keep[j]);
      H2.col(j) = H.col(keep[j]);
      P2.col(j) = P.col(keep[j]);
    }
    X.swap(X2);
    H.swap(H2);
    P.swap(P2);
  }
  policy_.FitNormalisation(X, H);

  // Shuffle the samples once (deterministically) so that consecutive minibatches mix steps and
  // episodes.
  const Eigen::Index S = X.cols();
  {
    RandomStream rs(seed, Purpose::kTraining, 0, 1);
    for (Eigen::Index i = S - 1; i > 0; --i) {
      const auto j = static_cast<Eigen::Index>(rs.NextU64() % static_cast<std::uint64_t>(i + 1));
      X.col(i).swap(X.col(j));
      H.col(i).swap(H.col(j));
      P.col(i).swap(P.col(j));
    }
  }

  // Cross-entropy to the heuristic's shares y = p / p_max over a minibatch B of the samples:
  // L = -mean_{n in B} sum_i y_i log softmax(mu)_i,  dL/dmu = (softmax(mu) - y) / |B|.
  PretrainStats st;
  st.iterations = o_.pretrain_iterations;
  Matrix Y = Matrix::Zero(k, S);
  Y.topRows(m) = P / sys_.spec().p_max;
  // Workspaces per work item, kept across minibatches (a minibatch never allocates).
  std::vector<policy::LearnedPolicyWorkspace> pre_ws;
  std::vector<Eigen::VectorXd> parts;
  std::vector<Matrix> softmax;
  auto loss_and_grad = [&](Eigen::Index begin, Eigen::Index count, Eigen::VectorXd* grad) {
    const int chunks = NumChunks(static_cast<int>(count), kPretrainBlock);
    if (static_cast<int>(pre_ws.size()) < chunks) {
      pre_ws.resize(chunks);
      parts.resize(chunks);
      softmax.resize(chunks);
    }
    for (int c = 0; c < chunks; ++c) parts[c].setZero(policy_.num_params());
    std::vector<double> losses(chunks, 0.0);
    ForChunks(static_cast<int>(count), o_.threads, [&](int c, int first, int n) {
      policy::LearnedPolicyWorkspace& ws = pre_ws[c];
      const Eigen::Index col = begin + first;
      const Matrix& mu = policy_.Logits(X.middleCols(col, n), H.middleCols(col, n), &ws);
      Matrix& sm = softmax[c];
      sm.resize(k, n);
      const auto y = Y.middleCols(col, n);
      if (const policy::DirichletHead* dir = policy_.dirichlet()) {
        // The Dirichlet mean q = alpha / alpha_0 in place of the softmax:
        // dL/du_i = (sum_j y_j / alpha_0 - y_i / alpha_i) alpha'(u_i) / |B|.
        Matrix alpha(k, n), dlink(k, n);
        dir->Alpha(mu, alpha);
        for (int j = 0; j < n; ++j) sm.col(j) = alpha.col(j) / alpha.col(j).sum();
        losses[c] = -(y.array() * (sm.array().max(1e-300)).log()).sum() / static_cast<double>(count);
        if (grad) {
          dir->LinkDerivative(mu, dlink);
          for (int j = 0; j < n; ++j) {
            const double a0 = alpha.col(j).sum(), ysum = y.col(j).sum();
            sm.col(j) = ((ysum / a0 - y.col(j).array() / alpha.col(j).array()) * dlink.col(j).array()).matrix() /
                        static_cast<double>(count);
          }
          policy_.BackwardLogits(sm, &ws, parts[c]);
        }
        return;
      }
      policy::ScaledSoftmax(mu, 1.0, sm);
      losses[c] = -(y.array() * (sm.array().max(1e-300)).log()).sum() / static_cast<double>(count);
      if (grad) {
        sm = (sm - y) / static_cast<double>(count);
        policy_.BackwardLogits(sm, &ws, parts[c]);
      }
    }, kPretrainBlock);
    double loss = 0.0;
    for (int c = 0; c < chunks; ++c) loss += losses[c];
    if (grad) {
      grad->setZero(policy_.num_params());
      for (int c = 0; c < chunks; ++c) *grad += parts[c];
    }
    return loss;
  };
  st.initial_loss = loss_and_grad(0, S, nullptr);
  constexpr Eigen::Index kBatch = 1024;
  const Eigen::Index batch = std::min(S, kBatch), blocks = S / batch;
  Adam adam(policy_.num_params());
  Eigen::VectorXd theta = policy_.params(), grad;
  for (int it = 0; it < o_.pretrain_iterations; ++it) {
    loss_and_grad((it % blocks) * batch, batch, &grad);
    adam.Step(theta, grad, o_.pretrain_learning_rate);
    policy_.set_params(theta);
  }
  st.final_loss = o_.pretrain_iterations > 0 ? loss_and_grad(0, S, nullptr) : st.initial_loss;
  pretrain_ = st;
  return st;
}

// Long (about 190 lines) on purpose: one REINFORCE iteration is a rollout, returns and baselines,
// the gradient over the stored batch and the Adam step, sharing the workspaces of the batch (the
// stored activations, per-chunk environments and policy workspaces); its phases are commented
// in order below.
IterationStats Trainer::Iterate(int it, Eigen::VectorXd* gradient_only) {
  const auto start = std::chrono::steady_clock::now();
  const int m = sys_.m(), k = policy_.k(), N = N_, T = T_;
  const double gamma = sys_.spec().discount;
  const int K = std::max(1, o_.iterations - 1);
  const double frac = std::min(1.0, static_cast<double>(it) / K);
  IterationStats st;
  st.iteration = it;
  st.exploration_std = std::exp(std::log(o_.std_initial) + (std::log(o_.std_final) - std::log(o_.std_initial)) * frac);
  st.learning_rate = o_.final_learning_rate +
                     0.5 * (o_.learning_rate - o_.final_learning_rate) * (1.0 + std::cos(M_PI * frac));
  const double sigma = st.exploration_std;
  const policy::GaussianSoftmaxHead& head = policy_.head();
  // With channel.channels < m: the scheduling head (Plackett-Luce choice of N plants, Gaussian
  // logits of their power split); its choices are kept per stored sample for the gradient.
  const policy::SchedulingHead* sched = policy_.scheduling_head();
  // With learner.policy.head = dirichlet: y ~ Dir(alpha(mu)), p = p_max y; Z_ then stores log y
  // and sigma is not used.
  const policy::DirichletHead* dir = policy_.dirichlet();
  // With learner.policy.head = water-fill: the same Gaussian logits a, water-filled on the
  // observed fading (gains exp(a)) instead of the softmax.
  const bool water_fill = policy_.water_fill();
  auto finite = [](double v) { return std::isfinite(v) ? v : 0.0; };

  // Rollouts. Episode e of iteration it is global episode it * N + e of the training streams.
  // Columns of the stored batch are chunk-major: chunk [first, first + n) holds steps t at
  // columns first * T + t * n + (0..n-1), so a chunk's whole history is one contiguous block.
  const std::uint64_t first_global = static_cast<std::uint64_t>(it) * N;
  const Eigen::Index cols = Eigen::Index{N} * T;
  const int chunks = NumChunks(N);
  if (envs_.empty()) {
    for (int c = 0; c < chunks; ++c) envs_.emplace_back(sys_, std::min(kChunk, N - c * kChunk));
    rollout_ws_.resize(chunks);
    const int blocks = NumChunks(static_cast<int>(cols), kGradBlock);
    gradient_ws_.resize(blocks);
    parts_.assign(blocks, Eigen::VectorXd::Zero(policy_.num_params()));
    W_.resize(cols);
    Z_.resize(k, cols);
    R_.resize(N, T);  // stage cost r_{t+1}
    L_.resize(N, T);  // log ||x_obs,t||^2
    A_.resize(N, T);  // advantages
    if (sched) C_.resize(sched->channels(), cols);
    if (o_.average_power > 0) Pw_.resize(N, T);  // sum_i p_i per step
    const std::vector<int>& sizes = policy_.network().layer_sizes();
    const Eigen::Index per = k / policy_.network().output_dim();  // network columns per sample
    const bool single = policy_.network().precision() == policy::MlpPrecision::kFloat32;
    if (policy_.deep_set()) {
      // Deep set: the logits and the observations; the gradient phase runs the forward pass again.
      act_.assign(1, Matrix(k, cols));
      X_.resize(sys_.state_dim(), cols);
      H_.resize(policy_.fading_rows(), cols);
    } else {
      act_.resize(sizes.size());
      act_f_.resize(single ? sizes.size() : 0);
      for (std::size_t l = 0; l < sizes.size(); ++l) {
        if (!single || l + 1 == sizes.size()) act_[l].resize(sizes[l], cols * per);
        if (single) act_f_[l].resize(sizes[l], cols * per);
      }
    }
    if (critic_) F_.resize(critic_->feature_dim(), cols);
    if (o_.ac.algorithm == Algorithm::kPpo) {
      X_.resize(sys_.state_dim(), cols);
      H_.resize(policy_.fading_rows(), cols);
    }
  }
  const bool deep_set = policy_.deep_set() != nullptr;
  const Eigen::Index per = deep_set ? 1 : k / policy_.network().output_dim();
  Matrix &Z = Z_, &R = R_, &L = L_;
  std::vector<unsigned char> diverged(N, 0);
  // Paired rollouts: columns 2j and 2j + 1 are two copies of environment episode
  // (first_global + first) / 2 + j (the same initial state and scale, fading, observation noise,
  // packet draws and process noise); their policy streams stay those of their own columns.
  const bool paired = o_.baseline == Baseline::kPaired;
  ForChunks(N, o_.threads, [&](int c, int first, int n) {
    Environment& env = envs_[c];
    if (paired) {
      const std::uint64_t pair0 = (first_global + first) / 2;
      // With an odd batch the last episode has no partner (its baseline is the others' mean).
      const Vector pair_scales = InitialScales(train_seed_, pair0, (n + 1) / 2, o_.initial_scale_min, o_.initial_scale_max);
      Vector scales(n);
      for (int e = 0; e < n; ++e) scales[e] = pair_scales[e / 2];
      env.Reset(train_seed_, pair0, n, &scales, 2);
    } else {
      const Vector scales = InitialScales(train_seed_, first_global + first, n, o_.initial_scale_min, o_.initial_scale_max);
      env.Reset(train_seed_, first_global + first, n, &scales);
    }
    policy::LearnedPolicyWorkspace& ws = rollout_ws_[c];
    Matrix a(k, n), p(m, n), alpha(dir ? k : 0, n);
    policy::Mlp::ActivationSink sink;
    std::vector<random::EpisodeKey> policy_keys(n);
    for (int e = 0; e < n; ++e) policy_keys[e] = random::EpisodeKey(train_seed_, Purpose::kPolicy, first_global + first + e);
    // With the time input the policy's fading input gains a row: the time to go.
    const bool timed = policy_.config().time_input;
    const Eigen::Index mk = Eigen::Index{m} * (1 + sys_.layout().fading_memory);
    Matrix timed_h(timed ? mk + 1 : 0, n);
    for (int t = 0; t < T; ++t) {
      env.Observe();
      const Eigen::Index col = Eigen::Index{first} * T + Eigen::Index{t} * n;
      if (timed) {
        timed_h.topRows(mk) = env.policy_fading();
        timed_h.row(mk).setConstant(policy_.TimeToGo(t));
      }
      const Eigen::Ref<const Matrix> h_in = timed ? Eigen::Ref<const Matrix>(timed_h) : env.policy_fading();
      auto z = Z.middleCols(col, n);  // Dirichlet head: log y of the draws, filled below
      if (!dir) random::Normals(policy_keys.data(), t, n, k, z.data(), z.outerStride());
      // The network writes this step's activations straight into their columns of the store.
      sink.d.clear();
      sink.f.clear();
      for (Matrix& layer : act_) {
        if (layer.size() == 0) sink.d.emplace_back(nullptr, 0, 0);  // float32: only the output is double
        else sink.d.emplace_back(layer.data() + col * per * layer.rows(), layer.rows(), n * per);
      }
      for (Eigen::MatrixXf& layer : act_f_) sink.f.emplace_back(layer.data() + col * per * layer.rows(), layer.rows(), n * per);
      const Matrix& mu = deep_set ? policy_.Logits(env.x_obs(), h_in, &ws) : policy_.Logits(env.x_obs(), h_in, &ws, &sink);
      if (critic_) critic_->Features(env.x_obs(), env.h_obs(), t, F_.middleCols(col, n));
      if (deep_set) act_[0].middleCols(col, n) = mu;
      if (X_.size() > 0) {
        X_.middleCols(col, n) = env.x_obs();
        H_.middleCols(col, n) = h_in;
      }
      if (!dir) {
        a = mu + sigma * z;
        for (int e = 0; e < n; ++e) {
          if (!a.col(e).allFinite()) a.col(e).setZero();  // diverged episode: any allocation will do
        }
      }
      if (dir) {
        // y ~ Dir(alpha(u)) per episode from its policy stream at step t; a diverged episode's
        // outputs may not be finite: any allocation will do (u = 0), its weight is zero.
        dir->Alpha(mu.unaryExpr(finite), alpha);
        for (int e = 0; e < n; ++e) {
          RandomStream rs(policy_keys[e], static_cast<std::uint64_t>(t));
          policy::SampleLogDirichlet(alpha.col(e), rs, z.col(e));
        }
        dir->Power(z, p);
      } else if (sched) {
        // Gumbel top-N from unit exponentials of the policy stream at step t + 2^32 (disjoint
        // from the normals z at step t).
        Matrix E(m, n);
        random::Exponentials(policy_keys.data(), static_cast<std::uint64_t>(t) + (std::uint64_t{1} << 32), n, m, E.data(),
                             E.outerStride());
        auto c_store = C_.middleCols(col, n);
        sched->Choose(mu.unaryExpr(finite), E, c_store);
        sched->Power(a, c_store, p);
      } else if (water_fill) {
        policy::WaterFillPower(a, env.h_obs(), sys_.spec().p_max, p);
      } else {
        head.Power(a, p);
      }
      if (o_.average_power > 0) Pw_.block(first, t, n, 1) = p.colwise().sum().transpose();
      for (int e = 0; e < n; ++e) {
        const double s2 = env.x_obs().col(e).squaredNorm();
        L(first + e, t) = std::log(std::max(s2, 1e-300));
      }
      env.Step(p);
      R.block(first, t, n, 1) = env.stage_cost();
    }
    for (int e = 0; e < n; ++e) diverged[first + e] = env.diverged(e) ? 1 : 0;
  });

  // Training cost of the batch (raw discounted cost) for the log.
  std::vector<double> disc;
  disc.reserve(N);
  for (int e = 0; e < N; ++e) {
    if (diverged[e]) {
      ++st.diverged;
      continue;
    }
    double c = 0.0, g = 1.0;
    for (int t = 0; t < T; ++t, g *= gamma) c += g * R(e, t);
    disc.push_back(c);
  }
  if (!disc.empty()) {
    double s = 0.0;
    for (double v : disc) s += v;
    st.mean_cost = s / disc.size();
    double ss = 0.0;
    for (double v : disc) ss += (v - st.mean_cost) * (v - st.mean_cost);
    st.std_cost = disc.size() > 1 ? std::sqrt(ss / (disc.size() - 1)) : 0.0;
  } else {
    st.mean_cost = st.std_cost = std::numeric_limits<double>::infinity();
  }

  // Average-power constraint: the batch's mean power per step, and the dual variable of this
  // iteration's Lagrangian.
  const bool constrained = o_.average_power > 0;
  if (constrained) {
    st.dual = dual_;
    double sum = 0.0;
    for (int e = 0; e < N; ++e)
      if (!diverged[e]) sum += Pw_.row(e).sum();
    st.mean_power = N > st.diverged ? sum / (static_cast<double>(N - st.diverged) * T)
                                    : std::numeric_limits<double>::quiet_NaN();
  }

  // Returns-to-go G_t = sum_{j>=t} gamma^{j-t} c_{j+1}, minus the state-scale baseline, then the
  // per-step batch mean and (optionally) normalisation. Diverged episodes get zero weight. With a
  // constraint, c_{j+1} is the Lagrangian signal c + lambda (sum_i p_i,j - average_power).
  Matrix& A = A_;
  A.setZero();
  for (int e = 0; e < N; ++e) {
    if (diverged[e]) continue;
    double g = 0.0, b = 0.0;
    for (int t = T - 1; t >= 0; --t) {
      double c = o_.returns == ReturnKind::kLogCost ? std::log(std::max(R(e, t), 1e-300)) : R(e, t);
      if (constrained) c += dual_ * (Pw_(e, t) - o_.average_power);
      g = c + gamma * g;
      b = L(e, t) + gamma * b;
      A(e, t) = g - ((o_.returns == ReturnKind::kLogCost && o_.state_scale_baseline) ? b : 0.0);
    }
  }
  const int alive = N - st.diverged;
  if (o_.returns == ReturnKind::kScaledCost && alive > 0) {
    // G_t / (||x_obs,t||^2 + median over the live episodes of ||x_obs,t||^2).
    std::vector<double> sq;
    sq.reserve(alive);
    for (int t = 0; t < T; ++t) {
      sq.clear();
      for (int e = 0; e < N; ++e)
        if (!diverged[e]) sq.push_back(std::exp(L(e, t)));
      const auto mid = sq.begin() + (sq.size() - 1) / 2;
      std::nth_element(sq.begin(), mid, sq.end());
      const double median = *mid;
      for (int e = 0; e < N; ++e)
        if (!diverged[e]) A(e, t) /= std::exp(L(e, t)) + median + 1e-300;
    }
  }
  if (critic_ && alive > 1) CriticAdvantages(it, diverged, kChunk);
  // Paired rollouts: each member's baseline is its partner's return at the same step, so the
  // pair's advantages are +-(A_2j - A_2j+1) (their mean is exactly 0, and the per-step batch
  // mean below subtracts nothing; unnormalised, each is an unbiased estimate on its own). A pair with a diverged member is left out whole: the other's
  // baseline is gone.
  std::vector<unsigned char> skip = diverged;
  if (paired && N % 2 == 1 && !diverged[N - 1]) {
    // An odd batch: the last episode has no partner; its baseline is the per-step mean of the
    // other live episodes' returns (which do not depend on its exploration either).
    int others = 0;
    for (int e = 0; e + 1 < N; ++e) others += diverged[e] ? 0 : 1;
    for (int t = 0; t < T; ++t) {
      double mean = 0.0;
      for (int e = 0; e + 1 < N; ++e) if (!diverged[e]) mean += A(e, t);
      A(N - 1, t) = others > 0 ? A(N - 1, t) - mean / others : 0.0;
    }
    if (others == 0) skip[N - 1] = 1;
  }
  if (paired) {
    for (int e = 0; e + 1 < N; e += 2) {
      const bool out = diverged[e] || diverged[e + 1];
      skip[e] = skip[e + 1] = out ? 1 : 0;
      for (int t = 0; t < T; ++t) {
        const double d = out ? 0.0 : A(e, t) - A(e + 1, t);
        A(e, t) = d;
        A(e + 1, t) = -d;
      }
    }
  }
  int used = 0;  // episodes with a weight (alive without pairs)
  for (int e = 0; e < N; ++e) used += skip[e] ? 0 : 1;
  if (used > 1) {
    for (int t = 0; t < T; ++t) {
      // Paired: the advantages are already centred (a pair's sum is exactly 0), so nothing is
      // subtracted (an odd batch's unpaired last episode would shift every pair otherwise).
      double mean = 0.0;
      if (!paired) {
        for (int e = 0; e < N; ++e) if (!skip[e]) mean += A(e, t);
        mean /= used;
      }
      double var = 0.0;
      for (int e = 0; e < N; ++e) if (!skip[e]) var += (A(e, t) - mean) * (A(e, t) - mean);
      const double sd = std::sqrt(var / (used - 1));
      const double w = o_.discount_weighting ? std::pow(gamma, t) : 1.0;
      for (int e = 0; e < N; ++e) {
        if (skip[e]) continue;
        double adv = A(e, t) - mean;
        if (o_.normalise_advantages) adv /= (sd + 1e-8);
        A(e, t) = w * adv;
      }
    }
  } else {
    A.setZero();
  }

  // Gradient of the surrogate  (1 / (N T)) sum A log pi(a | s), through the Gaussian head's
  // log-probability gradient and the network, in fixed blocks of stored samples summed in block
  // order. The per-sample weight of column first * T + t * n + e (chunk-major) is A(first+e, t).
  const double norm = 1.0 / (static_cast<double>(std::max(used, 1)) * T);
  for (int c = 0; c < chunks; ++c) {
    const int first = c * kChunk, n = std::min(kChunk, N - first);
    for (int t = 0; t < T; ++t)
      for (int e = 0; e < n; ++e) W_[Eigen::Index{first} * T + Eigen::Index{t} * n + e] = norm * A(first + e, t);
  }
  if (o_.ac.algorithm == Algorithm::kPpo) {
    WCS_CHECK(gradient_only == nullptr, "Trainer::Iterate: PPO takes several steps per iteration, not one gradient");
    PpoUpdate(it, diverged, kChunk, sigma, st);
    if (constrained) dual_ = DualUpdate(dual_, o_.dual_step, st.mean_power, o_.average_power);
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return st;
  }
  std::vector<Eigen::VectorXd>& parts = parts_;
  for (auto& g : parts) g.setZero();
  const Matrix log_std = Matrix::Constant(k, 1, std::log(sigma));
  ForChunks(static_cast<int>(cols), o_.threads, [&](int c, int col, int len) {
    // The rollout's activations of these samples (no second forward pass).
    policy::LearnedPolicyWorkspace& ws = gradient_ws_[c];
    policy::Mlp::ActivationViews acts;
    policy::Mlp::ActivationViewsF acts_f;
    if (deep_set) {
      // The forward pass again, for this block's activations (the stored mu is used below).
      policy_.Logits(X_.middleCols(col, len), H_.middleCols(col, len), &ws);
    } else if (act_f_.empty()) {
      for (const Matrix& layer : act_) acts.emplace_back(layer.data() + col * per * layer.rows(), layer.rows(), len * per);
    } else {
      for (const Eigen::MatrixXf& layer : act_f_)
        acts_f.emplace_back(layer.data() + col * per * layer.rows(), layer.rows(), len * per);
    }
    const Eigen::Map<const Matrix> mu(act_.back().data() + col * per * act_.back().rows(), k, len);
    Matrix a(k, len), dmu(k, len), dls(k, 1);
    Vector w = W_.segment(col, len);
    if (dir) {
      // The exact Dirichlet log-density gradient d/du_i = w (psi(alpha_0) - psi(alpha_i) + log y_i)
      // alpha'(u_i); diverged episodes (zero weight) get u = 0, log y = log(1/k) so nothing
      // non-finite leaks in.
      a = Z.middleCols(col, len);
      Matrix u = mu;
      for (Eigen::Index j = 0; j < len; ++j)
        if (w[j] == 0.0 || !a.col(j).allFinite() || !mu.col(j).allFinite()) {
          w[j] = 0.0;
          a.col(j).setConstant(-std::log(static_cast<double>(k)));
          u.col(j).setZero();
        }
      dir->LogProbGradient(a, u, w, dmu);
      policy_.BackwardLogits(dmu, &ws, parts[c], acts.empty() ? nullptr : &acts, acts_f.empty() ? nullptr : &acts_f);
      return;
    }
    head.Sample(mu, log_std, Z.middleCols(col, len), a);
    // Diverged episodes carry zero weight; their (possibly non-finite) samples must not leak in.
    for (Eigen::Index j = 0; j < len; ++j)
      if (w[j] == 0.0 || !a.col(j).allFinite() || !mu.col(j).allFinite()) {
        w[j] = 0.0;
        a.col(j) = mu.col(j).allFinite() ? Vector(mu.col(j)) : Vector::Zero(k);
      }
    if (sched) sched->LogProbGradient(C_.middleCols(col, len), a, mu.unaryExpr(finite), sigma, w, dmu);
    else head.LogProbGradient(a, mu.unaryExpr(finite), log_std, w, dmu, dls);
    policy_.BackwardLogits(dmu, &ws, parts[c], acts.empty() ? nullptr : &acts, acts_f.empty() ? nullptr : &acts_f);
  }, kGradBlock);
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(policy_.num_params());
  for (const auto& g : parts) grad += g;
  st.grad_norm = grad.norm();
  if (gradient_only) {  // the estimate alone: no step, no dual update
    *gradient_only = std::move(grad);
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return st;
  }
  if (std::isfinite(st.grad_norm) && st.grad_norm > 0) {
    if (o_.grad_clip > 0 && st.grad_norm > o_.grad_clip) grad *= o_.grad_clip / st.grad_norm;
    Eigen::VectorXd theta = policy_.params();
    adam_.Step(theta, grad, st.learning_rate);
    policy_.set_params(theta);
  } else {
    st.skipped = 1;  // never a NaN step: the parameters and the optimiser stay as they are
  }
  if (constrained) dual_ = DualUpdate(dual_, o_.dual_step, st.mean_power, o_.average_power);
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return st;
}

std::vector<IterationStats> Trainer::Run(const std::function<void(const IterationStats&)>& progress) {
  Prepare();
  std::vector<IterationStats> out;
  out.reserve(o_.iterations);
  for (int k = 0; k < o_.iterations; ++k) {
    out.push_back(Iterate(k));
    if (progress) progress(out.back());
  }
  return out;
}

}  // namespace wcs::rl
