#pragma once
// The wireless control system as an environment: m plants with their local controllers, the
// shared fading channel, observation noise, batched over N episodes (one column per episode).

#include <cstdint>
#include <memory>
#include <vector>

#include "wcs/channel/channel.h"
#include "wcs/common/random.h"

#include "wcs/plants/cvode_integrator.h"
#include "wcs/plants/discretisation.h"
#include "wcs/plants/linearisation.h"
#include "wcs/policy/policy.h"
#include "wcs/rl/scenario.h"

namespace wcs::rl {

/// Everything constant about one plant once the scenario is resolved: its linearisation,
/// discretisation, controller gain and noise factors.
struct PlantModel {
  std::string name;
  std::shared_ptr<const plants::Plant> plant;
  int n = 0, q = 0;             ///< state and input dimensions
  int offset = 0;               ///< first row in the stacked state
  int input_offset = 0;         ///< first row in the stacked input
  Vector x_op, u_op;            ///< operating point (x*, u*)
  plants::Linearisation linearisation;   ///< (Ac, Bc) at (x*, u*); exact for linear plants
  plants::Discretisation discretisation; ///< x+ - x* = A (x - x*) + B (u - u*)
  Matrix K;                     ///< u = u* - K (x - x*), q x n
  Matrix W_factor;              ///< L with L L' = W (process noise)
  Matrix S0_factor;             ///< L with L L' = S0 (initial state)
  Matrix cost_Q;                ///< stage cost weight
  double fading_rate = 1.0;     ///< lambda of this plant's fading (also in System::channel())
  /// Actuator saturation (PlantSpec::input_limits): q x 2 rows [lo, hi], or empty (no limits).
  Matrix input_limits;
  /// Steady-state Kalman filter of x_obs = x + v, v ~ N(0, r I), r = observation.state_variance
  /// (ScenarioSpec::estimator == kKalman only; empty otherwise). kalman_P (n x n) is the prior
  /// (predicted) error covariance, the stabilising solution of the filter DARE
  ///   P = A P A' - A P (P + r I)^{-1} P A' + W,
  /// and kalman_gain = P (P + r I)^{-1} (n x n) the measurement update's gain.
  Matrix kalman_P, kalman_gain;
};

/// The constant model of a scenario (Pinocchio's "Model"): built once, shared by all threads.
class System {
 public:
  /// Validates the spec, builds the channel (the plants' fading rates, the observation
  /// variances), then linearises, discretises (CVODE) and computes the LQR gains.
  /// Throws wcs::InputError for an invalid spec or an unstabilisable plant.
  explicit System(ScenarioSpec spec);

  const ScenarioSpec& spec() const { return spec_; }
  /// The shared channel: fading, observation noise and packet law of all m plants.
  const channel::Channel& channel() const { return channel_; }
  const std::vector<PlantModel>& plants() const { return plants_; }
  const policy::SystemLayout& layout() const { return layout_; }
  int m() const { return static_cast<int>(plants_.size()); }
  int state_dim() const { return state_dim_; }
  int input_dim() const { return input_dim_; }

 private:
  ScenarioSpec spec_;
  channel::Channel channel_;
  std::vector<PlantModel> plants_;
  policy::SystemLayout layout_;
  int state_dim_ = 0;
  int input_dim_ = 0;
};

/// A batch of episodes in progress (the mutable "Data"): states and every buffer a step needs,
/// allocated once. One per thread. Episode e of the batch is global episode first_episode + e,
/// whose random draws depend only on (seed, purpose, global episode, step).
///
/// A step is Observe() then Step(p); the channel's laws and draws are System::channel()'s
/// (channel::Channel), the environment keeps their buffers:
///   Observe: h_t ~ Exp(lambda) (DrawFading), h_obs = h_t + v_h (ObserveFading),
///            x_obs = x_t + v_x (DrawStateNoise, ObserveStates).
///   Step:    packets arrive iff e1 < h p, e1 ~ Exp(1) (DrawPacketExponentials, PacketArrives),
///            w.p. 1 - exp(-h p); controllers act; plants advance over Ts; process noise is
///            added; stage_cost() is r_{t+1} = sum_i (x_i - x*_i)' Q_i (x_i - x*_i).
/// With the channel model options (spec().channel, docs/channel-models.md) the fading is
/// Channel::DrawFading's (Gauss-Markov state and shadowing kept in the batch's Keys, set by
/// Reset) and the packets follow Channel::Outcomes' law (SINR threshold, expression,
/// interference).
class Environment {
 public:
  /// A read-only view of the first size() columns of a batch buffer.
  using Columns = Eigen::Block<const Matrix, Eigen::Dynamic, Eigen::Dynamic, true>;

  Environment(const System& system, int capacity);

  /// Starts `n` episodes (n <= capacity) at global index `first_episode`, drawing x_0 ~ N(x*, S0).
  /// If `initial_scale` is given (n entries), episode e starts at x* + s_e (x_0 - x*).
  /// With repeat = r > 1, r consecutive columns are copies of one episode's randomness (column e
  /// is global episode first_episode + e / r: the same x_0, fading, observation noise, packet
  /// draws and process noise), common random numbers for the paired rollouts of the trainer
  /// (learner.baseline = paired); their trajectories part only where their allocations do.
  void Reset(std::uint64_t seed, std::uint64_t first_episode, int n,
             const Vector* initial_scale = nullptr, int repeat = 1);
  /// Draws this step's fading and observation noise.
  void Observe();
  /// Applies the allocation p (m x n, columns = episodes) and advances one sample period.
  void Step(const Eigen::Ref<const Matrix>& p);

  int step() const { return t_; }
  int size() const { return n_; }
  std::uint64_t seed() const { return seed_; }
  std::uint64_t first_episode() const { return first_; }
  /// What a policy sees at this step (after Observe): x_obs, h_obs, the step and the episodes.
  /// With observation.fading_memory = K > 0 it carries the K earlier fading observations
  /// (h_past()).
  policy::Observation observation() const {
    return memory_ > 0 ? policy::Observation(x_obs(), h_obs(), h_past(), t_, first_, seed_)
                       : policy::Observation(x_obs(), h_obs(), t_, first_, seed_);
  }
  /// Current true states, state_dim x n (a view into the batch's storage).
  Columns x() const { return x_.leftCols(n_); }
  Columns x_obs() const { return x_obs_.leftCols(n_); }
  Columns h() const { return h_.leftCols(n_); }
  Columns h_obs() const { return h_obs_.leftCols(n_); }
  /// The K = observation.fading_memory earlier fading observations, K m x n: rows j m .. j m + m - 1
  /// hold h_obs of step t - 1 - j, or of step 0 while t - 1 - j < 0 (policy::Observation::h_past).
  /// 0 x n without memory.
  Eigen::Ref<const Matrix> h_past() const { return h_mem_.bottomRows(h_mem_.rows() - h_obs_.rows()).leftCols(n_); }
  /// [h_obs; h_past] ((1 + K) m x n), the fading input of a learned policy
  /// (policy::LearnedPolicy::Logits); h_obs without memory.
  Eigen::Ref<const Matrix> policy_fading() const {
    if (memory_ == 0) return h_obs_.leftCols(n_);
    return h_mem_.leftCols(n_);
  }
  /// 1 where plant i's packet arrived in the last Step, else 0 (m x n).
  Columns success() const { return success_.leftCols(n_); }
  /// Inputs the plants applied in the last Step (input_dim x n).
  Columns u_applied() const { return u_applied_.leftCols(n_); }
  /// r_{t} of the last Step per episode; +inf for diverged episodes.
  Eigen::VectorBlock<const Vector> stage_cost() const { return cost_.head(n_); }
  /// True for episodes whose state became non-finite or exceeded the divergence bound; they are
  /// no longer stepped.
  bool diverged(int e) const { return diverged_[e] != 0; }
  /// The Kalman filter's estimate x_hat that the controllers used in the last Step
  /// (Estimator::kKalman only; zeros otherwise): state_dim x n.
  Columns x_hat() const { return x_hat_.leftCols(n_); }
  /// Per episode since Reset: how many applied input entries of plants with input_limits were
  /// clipped, and how many were applied (steps while the episode was live, times the inputs
  /// of plants with limits). Both 0 without limits.
  long long clipped_inputs(int e) const { return clipped_[e]; }
  long long limited_inputs(int e) const { return limited_[e]; }
  /// True when some plant has input_limits.
  bool has_input_limits() const { return limited_per_step_ > 0; }
  /// Integrator statistics summed over all plants (nonlinear mode).
  plants::IntegratorStats integrator_stats() const;

  /// Takes this step's random draws from `leader` (another Environment of the same System and
  /// capacity, Reset with the same seed and episodes) instead of drawing them: common random
  /// numbers without drawing them again, for several policies run side by side. The leader must
  /// Observe (and Step) before its followers at every step. nullptr: draw again.
  void FollowDraws(const Environment* leader) { leader_ = leader; }

  /// States whose magnitude exceeds this are treated as diverged.
  static constexpr double kDivergenceBound = 1e100;

 private:
  const System& sys_;
  int capacity_;
  int n_ = 0;
  int t_ = 0;
  std::uint64_t seed_ = 0;
  std::uint64_t first_ = 0;
  int repeat_ = 1;  // columns per episode (Reset)
  std::uint64_t Episode(int column) const { return first_ + static_cast<std::uint64_t>(column / repeat_); }
  Matrix x_, x_obs_, h_, h_obs_, success_, u_cmd_, u_applied_, u_last_, dx_, next_;
  Matrix packet_draw_;   // this step's Exp(1) packet draws, m x n
  Matrix obs_noise_x_;   // this step's standard normal observation noise of the states, nx x n
  Matrix process_noise_; // this step's standard normal process noise, nx x n
  const Environment* leader_ = nullptr;  // FollowDraws
  int observed_ = -1;  // the step of the last Observe
  void CheckLeader(bool stepped) const;
  // Draws this step's packets and process noise (or finds the leader's); returns the packet draws.
  const Matrix& PacketAndNoiseDraws();
  // Every plant scalar and discrete-time dynamics: Step takes StepScalarDiscrete with these
  // per-plant coefficients (-K, x*, u*, A, B, W's factor, Q).
  bool scalar_discrete_ = false;
  struct {
    std::vector<double> kneg, x0, u0, a, b, w, q;
  } scalar_;
  void StepScalarDiscrete(const Eigen::Ref<const Matrix>& p);
  // Step-independent parts of the per-episode stream keys, set by Reset (hoisted out of the
  // step loop; the streams are the same as RandomStream(seed, purpose, episode, step)): the
  // channel's four purposes, and the process noise.
  channel::Keys keys_;
  std::vector<random::EpisodeKey> key_noise_;
  Vector cost_;
  std::vector<unsigned char> diverged_;
  std::vector<plants::CvodeIntegrator> integrators_;  // one per plant, nonlinear mode only
  // Nonlinear mode: all plants of all columns as one ODE system (the fast path); on failure the
  // step is redone plant by plant with integrators_, which names the culprit.
  std::unique_ptr<plants::CvodeBatchIntegrator> batch_;
  std::vector<unsigned char> skip_;
  // Control-side options (docs/model.md): saturation counts, the Kalman filter's estimate and
  // prediction, the packet in flight under channel.delay = 1 (its command and whether it arrives).
  int limited_per_step_ = 0;
  std::vector<long long> clipped_, limited_;
  Matrix x_hat_, x_pred_, pending_cmd_, pending_ok_;
  // observation.fading_memory: K, and [h_obs; h_obs(t-1); ...; h_obs(t-K)], (1 + K) m x capacity
  // (m x capacity without memory, unused).
  int memory_ = 0;
  Matrix h_mem_;
  // observation.fading_delay: D, and the true fading [h(t); h(t-1); ...; h(t-D)], (1 + D) m x
  // capacity (0 x 0 without a delay).
  int fading_delay_ = 0;
  Matrix h_hist_;
  void KalmanUpdate();
  void KalmanPredict();
  void Saturate();
};

}  // namespace wcs::rl
