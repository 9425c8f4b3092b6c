#include "wcs/rl/environment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "wcs/channel/channel.h"
#include "wcs/common/check.h"
#include "wcs/common/random.h"
#include "wcs/common/simd.h"
#include "wcs/plants/lqr.h"
#include "rl/scalar_step.h"

namespace wcs::rl {

using random::Purpose;
using random::RandomStream;

namespace {

// L with L L' = S for a symmetric positive semidefinite S (singular allowed: zero noise).
Matrix PsdFactor(const Matrix& S) {
  Eigen::SelfAdjointEigenSolver<Matrix> es(S);
  const Vector d = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return es.eigenvectors() * d.asDiagonal();
}

// The channel of a scenario, built after the whole spec is validated (so that errors name the
// plant and field as ScenarioSpec::Validate words them).
channel::Channel ValidatedChannel(const ScenarioSpec& spec) {
  spec.Validate();
  std::vector<double> rates;
  for (const PlantSpec& ps : spec.plants) rates.push_back(ps.fading_rate);
  if (spec.channel.IsPaperChannel())
    return channel::Channel(std::move(rates), spec.observation_state_variance, spec.observation_fading_variance);
  return channel::Channel(std::move(rates), spec.observation_state_variance, spec.observation_fading_variance,
                          spec.channel, spec.p_max);
}

// log of the spectral radius of A (PlantSlot::growth); a nilpotent A gets log(1e-300).
double OpenLoopGrowth(const Matrix& A) {
  double r = 0.0;
  if (A.rows() == 1) r = std::abs(A(0, 0));
  else if (A.rows() > 1) r = Eigen::EigenSolver<Matrix>(A, false).eigenvalues().cwiseAbs().maxCoeff();
  return std::log(std::max(r, 1e-300));
}

}  // namespace

System::System(ScenarioSpec spec) : spec_(std::move(spec)), channel_(ValidatedChannel(spec_)) {
  const double Ts = spec_.sample_period;
  layout_.p_max = spec_.p_max;
  layout_.channels = spec_.channels;
  layout_.fading_memory = spec_.fading_memory;
  layout_.interference = spec_.channel.interference;
  for (std::size_t i = 0; i < spec_.plants.size(); ++i) {
    const PlantSpec& ps = spec_.plants[i];
    PlantModel pm;
    pm.name = ps.name;
    pm.plant = ps.plant;
    pm.n = ps.plant->state_dim();
    pm.q = ps.plant->input_dim();
    pm.offset = state_dim_;
    pm.input_offset = input_dim_;
    pm.x_op = ps.plant->x_op();
    pm.u_op = ps.plant->u_op();
    // Errors name the plant by its key path ("plants[i]") for the scenario reader to locate. A
    // model CVODE cannot discretise (e.g. g = 1e130) depends only on the scenario's constants:
    // bad input, not a numerical failure of a run.
    try {
      pm.linearisation = plants::Linearise(*ps.plant);
      pm.discretisation = plants::DiscretiseZoh(pm.linearisation.Ac, pm.linearisation.Bc, Ts, ps.name);
      if (ps.K) {
        pm.K = *ps.K;
      } else {
        pm.K = plants::SolveDiscreteLqr(pm.discretisation.A, pm.discretisation.B, ps.controller_Q,
                                        ps.controller_R, ps.name)
                   .K;
      }
    } catch (const InputError& e) {
      throw e.Under("plants[" + std::to_string(i) + "]");
    } catch (const NumericalError& e) {
      throw InputError("plants[" + std::to_string(i) + "]",
                       std::string(e.what()) + " (the plant's constants cannot be discretised)");
    }
    pm.input_limits = ps.input_limits;
    if (spec_.estimator == Estimator::kKalman) {
      // The filter DARE is the LQR DARE of the dual system (A', I, W, r I): its P is the prior
      // error covariance (docs/model.md, "Estimator").
      const double r = spec_.observation_state_variance;
      const Matrix R = r * Matrix::Identity(pm.n, pm.n);
      try {
        pm.kalman_P = plants::SolveDiscreteLqr(pm.discretisation.A.transpose(), Matrix::Identity(pm.n, pm.n),
                                               ps.process_noise, R, ps.name + " (Kalman filter)")
                          .P;
      } catch (const InputError& e) {
        throw e.Under("plants[" + std::to_string(i) + "]");
      }
      pm.kalman_gain = (pm.kalman_P + R).transpose().ldlt().solve(pm.kalman_P.transpose()).transpose();
    }
    pm.W_factor = PsdFactor(ps.process_noise);
    pm.S0_factor = PsdFactor(ps.initial_covariance);
    pm.cost_Q = ps.cost_Q;
    pm.fading_rate = ps.fading_rate;
    state_dim_ += pm.n;
    input_dim_ += pm.q;
    layout_.plants.push_back({pm.name, pm.offset, pm.n, pm.x_op, pm.cost_Q, OpenLoopGrowth(pm.discretisation.A)});
    plants_.push_back(std::move(pm));
  }
  layout_.state_dim = state_dim_;
}

Environment::Environment(const System& system, int capacity)
    : sys_(system), capacity_(capacity), keys_(capacity > 0 ? capacity : 1) {
  WCS_CHECK(capacity > 0, "batch capacity must be > 0");
  const int nx = sys_.state_dim(), nu = sys_.input_dim(), m = sys_.m();
  x_.setZero(nx, capacity);
  x_obs_.setZero(nx, capacity);
  next_.setZero(nx, capacity);
  dx_.setZero(nx, capacity);
  h_.setZero(m, capacity);
  packet_draw_.setZero(m, capacity);
  obs_noise_x_.setZero(nx, capacity);
  process_noise_.setZero(nx, capacity);
  h_obs_.setZero(m, capacity);
  memory_ = sys_.spec().fading_memory;
  h_mem_.setZero(memory_ > 0 ? (1 + memory_) * m : m, memory_ > 0 ? capacity : 0);
  fading_delay_ = sys_.spec().fading_delay;
  h_hist_.setZero(fading_delay_ > 0 ? (1 + fading_delay_) * m : 0, fading_delay_ > 0 ? capacity : 0);
  success_.setZero(m, capacity);
  u_cmd_.setZero(nu, capacity);
  u_applied_.setZero(nu, capacity);
  u_last_.setZero(nu, capacity);
  cost_.setZero(capacity);
  diverged_.assign(capacity, 0);
  key_noise_.resize(capacity);
  clipped_.assign(capacity, 0);
  limited_.assign(capacity, 0);
  for (const PlantModel& pm : sys_.plants())
    if (pm.input_limits.size() != 0) limited_per_step_ += pm.q;
  const bool kalman = sys_.spec().estimator == Estimator::kKalman;
  x_hat_.setZero(kalman ? nx : 0, kalman ? capacity : 0);
  x_pred_.setZero(kalman ? nx : 0, kalman ? capacity : 0);
  const bool delay = sys_.spec().channel_delay > 0;
  pending_cmd_.setZero(delay ? nu : 0, delay ? capacity : 0);
  pending_ok_.setZero(delay ? m : 0, delay ? capacity : 0);
  // The options of the control side take the general path, and so do success laws other than
  // the paper's (the fast all-scalar path inlines 1 - exp(-h p)).
  scalar_discrete_ = sys_.spec().dynamics != Dynamics::kNonlinear && limited_per_step_ == 0 && !kalman && !delay &&
                     sys_.channel().model().success == channel::SuccessModel::kExponential;
  for (const PlantModel& pm : sys_.plants()) {
    scalar_discrete_ = scalar_discrete_ && pm.n == 1 && pm.q == 1;
    if (pm.n != 1 || pm.q != 1) continue;
    scalar_.kneg.push_back(-pm.K(0, 0));
    scalar_.x0.push_back(pm.x_op[0]);
    scalar_.u0.push_back(pm.u_op[0]);
    scalar_.a.push_back(pm.discretisation.A(0, 0));
    scalar_.b.push_back(pm.discretisation.B(0, 0));
    scalar_.w.push_back(pm.W_factor(0, 0));
    scalar_.q.push_back(pm.cost_Q(0, 0));
  }
  if (sys_.spec().dynamics == Dynamics::kNonlinear) {
    std::vector<const plants::Plant*> models;
    for (const PlantModel& pm : sys_.plants()) {
      integrators_.emplace_back(*pm.plant, pm.name, sys_.spec().integrator);
      models.push_back(pm.plant.get());
    }
    batch_ = std::make_unique<plants::CvodeBatchIntegrator>(models, capacity, "the batch of " + std::to_string(capacity) +
                                                            " episodes", sys_.spec().integrator);
    skip_.assign(capacity, 0);
  }
}

plants::IntegratorStats Environment::integrator_stats() const {
  plants::IntegratorStats total;
  for (const auto& integ : integrators_) {
    const auto& s = integ.stats();
    total.steps += s.steps;
    total.rhs_evals += s.rhs_evals;
    total.jac_evals += s.jac_evals;
    total.error_test_fails += s.error_test_fails;
    total.nonlinear_fails += s.nonlinear_fails;
  }
  if (batch_) {
    const auto& s = batch_->stats();
    total.steps += s.steps;
    total.rhs_evals += s.rhs_evals;
    total.jac_evals += s.jac_evals;
    total.error_test_fails += s.error_test_fails;
    total.nonlinear_fails += s.nonlinear_fails;
  }
  return total;
}

void Environment::Reset(std::uint64_t seed, std::uint64_t first_episode, int n,
                        const Vector* initial_scale, int repeat) {
  WCS_CHECK(n > 0 && n <= capacity_, "batch of " << n << " episodes does not fit capacity " << capacity_);
  WCS_CHECK(initial_scale == nullptr || initial_scale->size() == n,
            "initial_scale: expected " << n << " entries, got " << initial_scale->size());
  n_ = n;
  t_ = 0;
  observed_ = -1;
  seed_ = seed;
  first_ = first_episode;
  WCS_CHECK(repeat >= 1, "Environment::Reset: repeat must be >= 1, got " << repeat);
  repeat_ = repeat;
  if (batch_) batch_->ForgetHistory();
  const int nx = sys_.state_dim();
  Vector z(nx);
  keys_.Reset(seed, first_, n, repeat);
  sys_.channel().StartEpisodes(keys_, n);
  for (int e = 0; e < n; ++e) key_noise_[e] = random::EpisodeKey(seed, Purpose::kProcessNoise, Episode(e));
  for (int e = 0; e < n; ++e) {
    RandomStream(seed, Purpose::kInitialState, Episode(e), 0).Normals(z.data(), nx);
    const double s = initial_scale ? (*initial_scale)[e] : 1.0;
    for (const PlantModel& pm : sys_.plants()) {
      x_.col(e).segment(pm.offset, pm.n) = pm.x_op + s * (pm.S0_factor * z.segment(pm.offset, pm.n));
      u_last_.col(e).segment(pm.input_offset, pm.q) = pm.u_op;
    }
    diverged_[e] = 0;
    clipped_[e] = limited_[e] = 0;
    for (const PlantModel& pm : sys_.plants()) {
      if (x_pred_.size() != 0) x_pred_.col(e).segment(pm.offset, pm.n) = pm.x_op;  // the prior mean of x_0
      if (pending_cmd_.size() != 0) pending_cmd_.col(e).segment(pm.input_offset, pm.q) = pm.u_op;
    }
    if (pending_ok_.size() != 0) pending_ok_.col(e).setZero();  // no packet in flight at k = 0
  }
  cost_.head(n).setZero();
  success_.leftCols(n).setZero();
  u_applied_.leftCols(n) = u_last_.leftCols(n);
}

void Environment::Observe() {
  const channel::Channel& ch = sys_.channel();
  const int m = sys_.m();
  // Fading memory: the blocks move one step back (block j holds step t - j) before this step's
  // observation lands in block 0; at step 0 every block is step 0's. The same for the true
  // fading under a fading delay.
  const bool new_step = t_ > 0 && observed_ != t_;
  if (memory_ > 0 && new_step)
    for (int j = memory_; j >= 1; --j) h_mem_.middleRows(j * m, m).leftCols(n_) = h_mem_.middleRows((j - 1) * m, m).leftCols(n_);
  if (fading_delay_ > 0 && new_step)
    for (int j = fading_delay_; j >= 1; --j)
      h_hist_.middleRows(j * m, m).leftCols(n_) = h_hist_.middleRows((j - 1) * m, m).leftCols(n_);
  observed_ = t_;
  // The channel draws all episodes' numbers of a purpose at once (the numbers one scalar call
  // per entry gives). Fading and its observation do not depend on the state: a follower copies
  // them; the state's observation noise it takes from the leader's buffer.
  if (leader_ != nullptr) {
    CheckLeader(false);
    h_.leftCols(n_) = leader_->h_.leftCols(n_);
    h_obs_.leftCols(n_) = leader_->h_obs_.leftCols(n_);
  } else {
    ch.DrawFading(keys_, t_, n_, h_);
    if (fading_delay_ > 0) {
      // The observation is of the fading D steps back (of step 0 while t < D), with this step's
      // observation noise; the packets below see h_, the current fading.
      h_hist_.topRows(m).leftCols(n_) = h_.leftCols(n_);
      if (t_ == 0)
        for (int j = 1; j <= fading_delay_; ++j) h_hist_.middleRows(j * m, m).leftCols(n_) = h_.leftCols(n_);
      ch.ObserveFading(keys_, t_, h_hist_.middleRows(fading_delay_ * m, m).leftCols(n_), h_obs_.leftCols(n_));
    } else {
      ch.ObserveFading(keys_, t_, h_.leftCols(n_), h_obs_.leftCols(n_));
    }
    ch.DrawStateNoise(keys_, t_, n_, obs_noise_x_);
  }
  const Matrix& noise = leader_ != nullptr ? leader_->obs_noise_x_ : obs_noise_x_;
  ch.ObserveStates(x_.leftCols(n_), noise.leftCols(n_), x_obs_.leftCols(n_));
  if (memory_ > 0) {
    h_mem_.topRows(m).leftCols(n_) = h_obs_.leftCols(n_);
    if (t_ == 0)
      for (int j = 1; j <= memory_; ++j) h_mem_.middleRows(j * m, m).leftCols(n_) = h_obs_.leftCols(n_);
  }
}

const Matrix& Environment::PacketAndNoiseDraws() {
  if (leader_ != nullptr) {
    CheckLeader(true);
    return leader_->packet_draw_;
  }
  sys_.channel().DrawPacketExponentials(keys_, t_, n_, packet_draw_);
  random::Normals(key_noise_.data(), t_, n_, sys_.state_dim(), process_noise_.data(), sys_.state_dim());
  return packet_draw_;
}

void Environment::CheckLeader(bool stepped) const {
  // The leader's draws of step t_ are in its buffers from its Observe of step t_ until its next
  // Observe; its Step of t_ (which draws the packets and noise) must come before ours.
  WCS_CHECK(&leader_->sys_ == &sys_ && leader_->capacity_ == capacity_ && leader_->n_ == n_ &&
                leader_->first_ == first_ && leader_->repeat_ == repeat_ && leader_->seed_ == seed_ && leader_->observed_ == t_ &&
                (!stepped || leader_->t_ == t_ + 1),
            "FollowDraws: the leader is not at the same episodes and step");
}

// Long (about 150 lines) on purpose: the hot path of every simulation. The stages of one sample
// period (commands, packets, dynamics by mode, process noise, cost, divergence) share the batch
// buffers and run over all episodes in turn; keeping them in one function keeps that order and
// the buffer reuse visible. The all-scalar linear case takes StepScalarDiscrete instead.
void Environment::Step(const Eigen::Ref<const Matrix>& p) {
  const int m = sys_.m(), nx = sys_.state_dim();
  WCS_CHECK(p.rows() == m && p.cols() == n_, "allocation must be " << m << "x" << n_ << ", got " << p.rows() << "x" << p.cols());
  const ScenarioSpec& spec = sys_.spec();
  const auto& pms = sys_.plants();
  policy::CheckChannels(sys_.layout(), p, "the allocation");

  if (scalar_discrete_) {
    StepScalarDiscrete(p);
    return;
  }
  const bool kalman = spec.estimator == Estimator::kKalman;
  if (kalman) KalmanUpdate();
  const Matrix& xc = kalman ? x_hat_ : spec.controller_uses_observation ? x_obs_ : x_;
  const int nu = sys_.input_dim();
  // Scalar plants (n = q = 1) take loops over their row with scalar coefficients: Eigen's
  // dynamic-size products of 1 x 1 matrices were a sixth of a step's instructions (callgrind).
  auto scalar = [](const PlantModel& pm) { return pm.n == 1 && pm.q == 1; };

  // Commanded inputs for every plant and episode: u = u* - K (x_c - x*).
  for (const PlantModel& pm : pms) {
    if (scalar(pm)) {
      const double k = -pm.K(0, 0), x0 = pm.x_op[0], u0 = pm.u_op[0];
      const double* xr = xc.data() + pm.offset;
      double* ur = u_cmd_.data() + pm.input_offset;
      for (int e = 0; e < n_; ++e) ur[Eigen::Index{e} * nu] = k * (xr[Eigen::Index{e} * nx] - x0) + u0;
      continue;
    }
    auto d = dx_.block(pm.offset, 0, pm.n, n_);
    d = xc.block(pm.offset, 0, pm.n, n_).colwise() - pm.x_op;
    auto u = u_cmd_.block(pm.input_offset, 0, pm.q, n_);
    u.noalias() = -pm.K * d;
    u.colwise() += pm.u_op;
  }
  // Packets: success with probability q(h, p); a lost packet applies u* or holds the last input.
  // The draw is taken whatever the allocation, so policies compared on common random numbers
  // see the same draws.
  const Matrix& packet_draw = PacketAndNoiseDraws();
  // With channel.delay = 1 the plants apply the packet sent at the previous step (if it arrived):
  // `arrived` and `sent` are the packet in flight; this step's packet goes in flight below.
  sys_.channel().Outcomes(keys_, h_.leftCols(n_), p, packet_draw.leftCols(n_), success_.leftCols(n_));
  const bool delay = spec.channel_delay > 0;
  const Matrix& arrived = delay ? pending_ok_ : success_;
  const Matrix& sent = delay ? pending_cmd_ : u_cmd_;
  for (int e = 0; e < n_; ++e) {
    for (int i = 0; i < m; ++i) {
      const PlantModel& pm = pms[i];
      const bool ok = arrived(i, e) != 0.0;
      if (pm.q == 1) {  // selects instead of branches and segment copies (outcomes are coin flips)
        const Eigen::Index j = Eigen::Index{e} * nu + pm.input_offset;
        const double cmd = sent.data()[j], last = u_last_.data()[j];
        const double lost = spec.loss_action == LossAction::kHold ? last : pm.u_op[0];
        u_applied_.data()[j] = ok ? cmd : lost;
        u_last_.data()[j] = ok ? cmd : last;
        continue;
      }
      auto applied = u_applied_.col(e).segment(pm.input_offset, pm.q);
      if (ok) {
        applied = sent.col(e).segment(pm.input_offset, pm.q);
        u_last_.col(e).segment(pm.input_offset, pm.q) = applied;
      } else if (spec.loss_action == LossAction::kHold) {
        applied = u_last_.col(e).segment(pm.input_offset, pm.q);
      } else {
        applied = pm.u_op;
      }
    }
  }
  if (delay) {
    pending_ok_.leftCols(n_) = success_.leftCols(n_);
    pending_cmd_.leftCols(n_) = u_cmd_.leftCols(n_);
  }
  if (limited_per_step_ > 0) Saturate();
  // Dynamics over one sample period.
  if (spec.dynamics == Dynamics::kNonlinear) {
    const double t0 = t_ * spec.sample_period;
    for (int e = 0; e < n_; ++e) skip_[e] = diverged_[e];
    bool batched = true;
    try {
      batch_->Integrate(t0, spec.sample_period, u_applied_.data(), x_.data(), skip_.data(), n_);
    } catch (const NumericalError&) {
      batched = false;  // x_ is unchanged: redo plant by plant below, which names the failing plant
    }
    for (int i = 0; i < m && !batched; ++i) {
      const PlantModel& pm = pms[i];
      for (int e = 0; e < n_; ++e) {
        if (diverged_[e]) continue;
        double* xe = x_.col(e).data() + pm.offset;
        try {
          integrators_[i].Integrate(t0, spec.sample_period, u_applied_.col(e).data() + pm.input_offset, xe);
        } catch (const NumericalError& err) {
          std::ostringstream os;
          os << err.what() << " (episode " << Episode(e) << ", step " << t_ << ")";
          throw NumericalError(os.str());
        }
      }
    }
  } else {
    for (const PlantModel& pm : pms) {
      if (scalar(pm)) {
        const double a = pm.discretisation.A(0, 0), b = pm.discretisation.B(0, 0), x0 = pm.x_op[0], u0 = pm.u_op[0];
        const double* xr = x_.data() + pm.offset;
        const double* ur = u_applied_.data() + pm.input_offset;
        double* nr = next_.data() + pm.offset;
        for (int e = 0; e < n_; ++e) {
          const Eigen::Index ix = Eigen::Index{e} * nx;
          nr[ix] = (a * (xr[ix] - x0) + b * (ur[Eigen::Index{e} * nu] - u0)) + x0;
        }
        continue;
      }
      auto d = dx_.block(pm.offset, 0, pm.n, n_);
      auto nb = next_.block(pm.offset, 0, pm.n, n_);
      d = x_.block(pm.offset, 0, pm.n, n_).colwise() - pm.x_op;
      nb.noalias() = pm.discretisation.A * d;
      auto du = u_cmd_.block(pm.input_offset, 0, pm.q, n_);  // u_cmd_ is free now: reuse it
      du = u_applied_.block(pm.input_offset, 0, pm.q, n_).colwise() - pm.u_op;
      nb.noalias() += pm.discretisation.B * du;
      nb.colwise() += pm.x_op;
    }
    for (int e = 0; e < n_; ++e)
      if (!diverged_[e]) x_.col(e) = next_.col(e);
  }
  // Process noise at the sample instant: standard normal draws in dx_, shaped by W's factor.
  dx_.leftCols(n_) = (leader_ != nullptr ? leader_->process_noise_ : process_noise_).leftCols(n_);
  for (int e = 0; e < n_; ++e)
    if (diverged_[e]) dx_.col(e).setZero();
  cost_.head(n_).setZero();
  for (const PlantModel& pm : pms) {
    if (pm.n == 1) {
      const double w = pm.W_factor(0, 0), q = pm.cost_Q(0, 0), x0 = pm.x_op[0];
      double* xr = x_.data() + pm.offset;
      const double* dr = dx_.data() + pm.offset;
      double* cost = cost_.data();
      for (int e = 0; e < n_; ++e) {
        const Eigen::Index ix = Eigen::Index{e} * nx;
        xr[ix] += w * dr[ix];
        const double d = xr[ix] - x0;
        cost[e] += d * (q * d);
      }
      continue;
    }
    auto xb = x_.block(pm.offset, 0, pm.n, n_);
    auto d = dx_.block(pm.offset, 0, pm.n, n_);
    auto qd = next_.block(pm.offset, 0, pm.n, n_);
    qd.noalias() = pm.W_factor * d;
    xb += qd;
    // Stage cost r = sum_i (x_i - x*_i)' Q_i (x_i - x*_i) of the new state.
    d = xb.colwise() - pm.x_op;
    qd.noalias() = pm.cost_Q * d;
    cost_.head(n_) += d.cwiseProduct(qd).colwise().sum().transpose();
  }
  for (int e = 0; e < n_; ++e) {
    if (diverged_[e]) {
      cost_[e] = std::numeric_limits<double>::infinity();
      continue;
    }
    const auto xe = x_.col(e);
    if (!std::isfinite(cost_[e]) || !xe.allFinite() || xe.cwiseAbs().maxCoeff() > kDivergenceBound) {
      diverged_[e] = 1;
      cost_[e] = std::numeric_limits<double>::infinity();
    }
  }
  if (kalman) KalmanPredict();
  ++t_;
}

// Actuator saturation: every applied input of a plant with limits clipped to [lo, hi], and the
// clipped entries of live episodes counted. The held input u_last_ stays as received (clipping
// it again gives the same value).
void Environment::Saturate() {
  const int nu = sys_.input_dim();
  for (int e = 0; e < n_; ++e) {
    if (diverged_[e]) continue;
    double* u = u_applied_.data() + Eigen::Index{e} * nu;
    long long clipped = 0;
    for (const PlantModel& pm : sys_.plants()) {
      if (pm.input_limits.size() == 0) continue;
      for (int j = 0; j < pm.q; ++j) {
        double& v = u[pm.input_offset + j];
        const double c = std::min(std::max(v, pm.input_limits(j, 0)), pm.input_limits(j, 1));
        clipped += c != v ? 1 : 0;
        v = c;
      }
    }
    clipped_[e] += clipped;
    limited_[e] += limited_per_step_;
  }
}

// The filter's measurement update of step t: x_hat = x_pred + L (x_obs - x_pred).
void Environment::KalmanUpdate() {
  for (const PlantModel& pm : sys_.plants()) {
    auto d = dx_.block(pm.offset, 0, pm.n, n_);
    auto xp = x_pred_.block(pm.offset, 0, pm.n, n_);
    auto xh = x_hat_.block(pm.offset, 0, pm.n, n_);
    d = x_obs_.block(pm.offset, 0, pm.n, n_) - xp;
    xh = xp;
    xh.noalias() += pm.kalman_gain * d;
  }
}

// The filter's prediction of x_{t+1} with the input the plant applied (the controller knows it:
// docs/model.md, "Estimator"): x_pred = x* + A (x_hat - x*) + B (u - u*).
void Environment::KalmanPredict() {
  for (const PlantModel& pm : sys_.plants()) {
    auto d = next_.block(pm.offset, 0, pm.n, n_);
    auto xp = x_pred_.block(pm.offset, 0, pm.n, n_);
    auto du = u_cmd_.block(pm.input_offset, 0, pm.q, n_);  // free at the end of a step
    d = x_hat_.block(pm.offset, 0, pm.n, n_).colwise() - pm.x_op;
    du = u_applied_.block(pm.input_offset, 0, pm.q, n_).colwise() - pm.u_op;
    xp.noalias() = pm.discretisation.A * d;
    xp.noalias() += pm.discretisation.B * du;
    xp.colwise() += pm.x_op;
  }
}

// Every plant scalar (n = q = 1) and discrete-time dynamics (linear or linearised): the loops of
// rl/scalar_step.h, compiled for the target in use. Bit for bit the general path's arithmetic
// (the same expressions, each episode's cost summed in plant order) on every target.
void Environment::StepScalarDiscrete(const Eigen::Ref<const Matrix>& p) {
  const int m = sys_.m();
  const ScenarioSpec& spec = sys_.spec();
  const bool hold = spec.loss_action == LossAction::kHold;
  const Matrix& packet_draw = PacketAndNoiseDraws();
  const Matrix& process_noise = leader_ != nullptr ? leader_->process_noise_ : process_noise_;
  const Matrix& xc = spec.controller_uses_observation ? x_obs_ : x_;
  const scalar_step::Plants plants{m, hold, scalar_.kneg.data(), scalar_.x0.data(), scalar_.u0.data(),
                                   scalar_.a.data(), scalar_.b.data(), scalar_.w.data(), scalar_.q.data()};
  const scalar_step::Batch batch{n_, x_.data(), xc.data(), h_.data(), p.data(), p.outerStride(),
                                 packet_draw.data(), process_noise.data(), success_.data(), u_applied_.data(),
                                 u_last_.data(), u_cmd_.data(), next_.data(), diverged_.data(), cost_.data()};
  switch (simd::Active()) {
#if WCS_SIMD_KERNELS
    case simd::Target::kAvx512: scalar_step::avx512::Step(plants, batch); break;
    case simd::Target::kAvx2: scalar_step::avx2::Step(plants, batch); break;
#endif
    default: scalar_step::Episodes(plants, batch); break;  // the library's baseline
  }
  for (int e = 0; e < n_; ++e) {
    if (diverged_[e]) {
      cost_[e] = std::numeric_limits<double>::infinity();
      continue;
    }
    const auto xe = x_.col(e);
    if (!std::isfinite(cost_[e]) || !xe.allFinite() || xe.cwiseAbs().maxCoeff() > kDivergenceBound) {
      diverged_[e] = 1;
      cost_[e] = std::numeric_limits<double>::infinity();
    }
  }
  ++t_;
}

}  // namespace wcs::rl
