#pragma once
// The typed description of a wireless control system experiment. The core libraries take this
// struct, never a file: only the app layer reads YAML.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "wcs/channel/channel_model.h"
#include "wcs/plants/cvode_integrator.h"
#include "wcs/plants/plant.h"

namespace wcs::rl {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

/// How plants are stepped between sample instants (docs/model.md, "Dynamics modes").
enum class Dynamics {
  kLinear,      ///< the plant is linear; stepped with its exact (A, B)
  kNonlinear,   ///< CVODE integrates f(x, u) over every sample interval
  kLinearised,  ///< the discretised linearisation at (x*, u*), stepped exactly
};

/// What a plant applies when its control packet is lost.
enum class LossAction {
  kOperatingPoint,  ///< u = u*: "the controller does not act" (the paper)
  kHold,            ///< the last input that arrived (u* before the first)
};

/// How a controller that uses observations estimates the state (docs/model.md, "Estimator").
enum class Estimator {
  kNone,    ///< the controller uses the raw observation x_obs = x + v
  kKalman,  ///< a steady-state Kalman filter of x_obs, predicted with the applied input
};

const char* ToString(Dynamics d);
const char* ToString(LossAction a);
const char* ToString(Estimator e);

/// One plant of the system with its controller, noise, cost and channel.
struct PlantSpec {
  std::string name;
  std::shared_ptr<const plants::Plant> plant;  ///< shared, immutable model
  Matrix controller_Q;       ///< LQR state weight Qc (n x n)
  Matrix controller_R;       ///< LQR input weight Rc (q x q)
  std::optional<Matrix> K;   ///< given gain (q x n); when absent, the LQR gain of (A, B, Qc, Rc)
  Matrix process_noise;      ///< W (n x n), covariance of w_k added at each sample instant
  Matrix initial_covariance; ///< x_0 ~ N(x*, S0), S0 n x n
  Matrix cost_Q;             ///< Q (n x n) of the stage cost (x - x*)' Q (x - x*)
  double fading_rate = 1.0;  ///< lambda: h ~ Exp(lambda)
  /// Actuator saturation: q x 2, row j = [lo_j, hi_j]; every applied input is clipped to
  /// lo_j <= u_j <= hi_j (lo_j <= u*_j <= hi_j). Empty (0 x 0): no limits.
  Matrix input_limits;

  /// Throws wcs::InputError naming the plant and the field.
  void Validate() const;
};

/// Upper bound of ScenarioSpec::fading_memory.
inline constexpr int kMaxFadingMemory = 8;
/// Upper bound of ScenarioSpec::fading_delay.
inline constexpr int kMaxFadingDelay = 8;

/// A whole scenario. Defaults are the paper's where it has one.
struct ScenarioSpec {
  std::string name = "scenario";
  double sample_period = 0.1;  ///< Ts, s
  Dynamics dynamics = Dynamics::kLinear;
  double p_max = 1.0;          ///< power budget per sample instant
  std::vector<PlantSpec> plants;
  double observation_state_variance = 0.0;
  double observation_fading_variance = 0.0;
  bool controller_uses_observation = false;  ///< default: controller sees the true state
  /// `observation.fading_memory`: K, the number of earlier fading observations the access point
  /// keeps besides the current one (h_obs at t-1, ..., t-K; policy::Observation::h_past). 0 (the
  /// paper) keeps none. Learned policies take them as inputs (docs/channel-models.md).
  int fading_memory = 0;
  /// `observation.fading_delay`: D, the age in sample periods of the fading the access point
  /// observes (outdated channel state information): h_obs at step t is h of step t - D plus the
  /// observation noise (of step 0 while t < D). 0 (the paper) observes the current fading. The
  /// packets see the current fading whatever D (docs/channel-models.md, "Outdated fading
  /// observations").
  int fading_delay = 0;
  LossAction loss_action = LossAction::kOperatingPoint;
  /// The controller's estimator when controller_uses_observation (kKalman needs it, and
  /// observation_state_variance > 0).
  Estimator estimator = Estimator::kNone;
  /// Packet delay in sample periods: 0, the input computed at k is applied at k; 1, it arrives
  /// and is applied at k + 1 (docs/model.md, "Packet delay").
  int channel_delay = 0;
  /// `channel.channels`: orthogonal channels N, at most N plants transmit (get p > 0) at each
  /// instant (docs/scheduling.md); 0 (the default) means every plant may transmit.
  int channels = 0;
  double discount = 0.95;      ///< gamma of the training cost
  int train_episodes = 300;
  int train_horizon = 10;
  int test_episodes = 2000;
  int test_horizon = 40;
  std::uint64_t seed = 1;
  plants::IntegratorOptions integrator;
  /// The channel model options (fading process, path loss, shadowing, success law,
  /// interference); the default is the paper's channel. Checked by channel::Channel.
  channel::ChannelModel channel;

  /// Throws wcs::InputError naming the field and the broken constraint.
  void Validate() const;
};

}  // namespace wcs::rl
