#pragma once
// The model-free learned allocation: a neural network from observations to the logits of a
// Gaussian-softmax policy. It knows only the shape of the system (how many plants, their state
// dimensions, p_max) and fixed input scalings estimated from data: no plant parameter, gain or
// channel law.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <optional>

#include "wcs/policy/deep_set.h"
#include "wcs/policy/dirichlet.h"
#include "wcs/policy/gaussian_softmax.h"
#include "wcs/policy/mlp.h"
#include "wcs/policy/policy.h"
#include "wcs/policy/scheduling_head.h"

namespace wcs::policy {

/// How observations become network inputs.
enum class InputFeatures {
  /// [x_obs; h_obs], then the fixed normalisation.
  kRaw,
  /// Scale-invariant: with s = ||x_obs||_2 over all plants, per state entry x_j / s (|x_j| / s
  /// for scalar plants, whose sign carries no information for the allocation), then log s, then
  /// h_obs as is; then the fixed normalisation.
  kScaleInvariant,
};

/// Network layout.
enum class Architecture {
  /// One MLP from all plants' features to the m (or m + 1) logits.
  kCentral,
  /// One small MLP shared by all plants: plant i's logit from its own features (its scale-
  /// invariant state entries, the global log-scale, its h_obs) and a learned embedding e_i.
  /// Permutation-equivariant apart from the embeddings; needs all plants of one state dimension.
  kPerPlant,
  /// Permutation-equivariant with parameters independent of m (policy/deep_set.h): plant i's
  /// features [x_i / s (|x_i| / s for scalar plants), log s, h_i] with s the RMS state
  /// ||x_obs||_2 / sqrt(m) (scale-invariant features; raw: [x_i; h_i]), phi per plant, a mean
  /// pool, rho on [own features, pool] to plant i's logit, and optionally an unused-power logit
  /// from the pool. Needs all plants of one state dimension; a policy trained at one m runs at
  /// any other.
  kDeepSet,
};

/// The distribution of the action given the network's k outputs u (docs/training.md, "Policy heads").
enum class PolicyHead {
  /// Gaussian logits a ~ N(u, sigma^2 I), p = p_max softmax(a) (GaussianSoftmaxHead); sigma is the
  /// learner's scheduled exploration std. Mean action p_max softmax(u).
  kGaussianSoftmax,
  /// y ~ Dir(alpha), alpha = softplus(u) + 1e-3, p = p_max y (DirichletHead). Mean action
  /// p_max alpha / alpha_0.
  kDirichlet,
  /// Gaussian logits a ~ N(u, sigma^2 I) as kGaussianSoftmax, p = the water-filling allocation
  /// with gains exp(a) on the observed fading (WaterFillPower, water_fill_head.h). Mean action
  /// WaterFillPower(u, h_obs). Not with the unused-power logit nor the scheduling head.
  kWaterFill,
};

/// What Allocate returns.
enum class ActionMode {
  kMean,    ///< the head's mean action (deterministic; the default)
  kSample,  ///< a draw of the head (set_action)
};

const char* ToString(PolicyHead h);
/// "gaussian-softmax", "dirichlet" or "water-fill"; false for any other name.
bool ParsePolicyHead(const std::string& name, PolicyHead* h);
const char* ToString(ActionMode a);
/// "mean" or "sample"; false for any other name.
bool ParseActionMode(const std::string& name, ActionMode* a);

const char* ToString(InputFeatures f);
const char* ToString(Architecture a);
/// The architecture named by ToString ("central", "per-plant" or "deep-set"); false for any other name.
bool ParseArchitecture(const std::string& name, Architecture* a);
/// "float64" or "float32".
const char* ToString(MlpPrecision p);

/// Size caps of a policy network (docs/reliability.md), checked before anything is allocated:
/// at most kMaxHiddenLayers hidden layers of at most kMaxLayerWidth units, and at most
/// kMaxPolicyParams parameters in all (80 MB of doubles; a checkpoint holds three such vectors).
inline constexpr int kMaxHiddenLayers = 16;
inline constexpr int kMaxLayerWidth = 4096;
inline constexpr long long kMaxPolicyParams = 10000000;

/// The floor of the log-fading feature: observed fadings at or below it (a noisy observation
/// can be <= 0) enter as ln(kLogFadingFloor).
inline constexpr double kLogFadingFloor = 1e-6;
/// The floor of the log-state feature (a scalar plant's state feature at or below it enters as
/// ln(kLogStateFloor)).
inline constexpr double kLogStateFloor = 1e-6;

struct LearnedPolicyConfig {
  Architecture architecture = Architecture::kCentral;
  InputFeatures features = InputFeatures::kScaleInvariant;
  std::vector<int> hidden = {64, 64};
  int embedding_dim = 4;            ///< per-plant architecture only
  bool unused_power_logit = false;  ///< central and deep-set architectures
  /// The action distribution. Dirichlet and water-fill: not with the scheduling head (channels < m);
  /// water-fill: not with the unused-power logit.
  PolicyHead head = PolicyHead::kGaussianSoftmax;
  /// Deep-set architecture only: rho also sees each plant's neighbourhood pool over the
  /// interference graph, W = G / (mean row sum of G) (DeepSetNetwork, graph_pool); needs a
  /// scenario whose plants interfere (`policy.graph: interference`).
  bool interference_graph = false;
  /// Per-plant and deep-set architectures: each plant's features end with its open-loop growth
  /// (PlantSlot::growth, log of the spectral radius of its discretised A), a constant that tells
  /// the shared network which plant it sees, as the per-plant embedding does, but defined for
  /// plants it was not trained on (`policy.plant_growth`).
  bool plant_growth = false;
  /// Time input (`policy.time_input`): the network also sees the fraction of the horizon still to
  /// go, (time_horizon - t) / time_horizon at step t (every plant's features end with it in the
  /// per-plant and deep-set architectures), so the policy can act differently near the end of a
  /// finite-horizon run, as the optimal one does. time_horizon is the training horizon, set by the
  /// trainer (studies::RunTrainJob) and recorded in the policy file; at other steps the feature
  /// extrapolates (negative past the horizon).
  bool time_input = false;
  int time_horizon = 0;  ///< >= 1 with time_input, else 0
  /// Log fading (`policy.log_fading`): every observed fading entry (and its remembered past
  /// values) enters the network as ln(max(h_obs, kLogFadingFloor)) instead of h_obs, so that the
  /// ratio of two plants' channels, which decides where power buys most success (1 - e^{-h p} is
  /// about h p for a weak channel), is a difference of inputs. Then the fixed normalisation.
  bool log_fading = false;
  /// Log state (`policy.log_state`): every scalar plant's state feature (|x_i| / s with the
  /// scale-invariant features, x_i with the raw ones) enters the network as
  /// ln(max(that, kLogStateFloor)), so that the log of the myopic gain, ln D_i = 2 ln |x_i| +
  /// const, which the water-fill head takes as its logits, is linear in the input. The entries
  /// of vector plants, whose signs matter, are left as they are. Then the fixed normalisation.
  bool log_state = false;
  /// Arithmetic of the network's passes (parameters and optimiser stay double; see MlpPrecision).
  MlpPrecision precision = MlpPrecision::kFloat64;

  /// Throws wcs::InputError "policy.hidden: ..." etc. for values out of range (and beyond the caps).
  void Validate() const;
};

/// Per-thread buffers of a LearnedPolicy evaluation (sized on first use, reused after).
struct LearnedPolicyWorkspace {
  Matrix features;   ///< raw features before normalisation
  Matrix net_in;     ///< network input
  MlpWorkspace mlp;
  Matrix logits;     ///< k x N
  Matrix dnet;       ///< gradient w.r.t. the network output
  Matrix dinput;     ///< gradient w.r.t. the network input (per-plant embeddings)
  DeepSetWorkspace deep_set;  ///< deep-set architecture
};

/// theta = [network parameters; embeddings (m x embedding_dim, column-major)], one vector for the
/// optimiser. Allocation for evaluation is the mean action p = p_max softmax(mu) (Dirichlet head:
/// p = p_max alpha / alpha_0; water-fill head: WaterFillPower(mu, h_obs)), or with
/// set_action(kSample, ...) a draw of the head.
class LearnedPolicy : public AllocationPolicy {
 public:
  LearnedPolicy(const SystemLayout& layout, LearnedPolicyConfig config);

  std::string name() const override { return "learned"; }
  using AllocationPolicy::Allocate;
  void Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const override;

  const LearnedPolicyConfig& config() const { return config_; }
  const GaussianSoftmaxHead& head() const { return head_; }
  /// The Dirichlet head (config().head == kDirichlet), else null. Its k() equals k().
  const DirichletHead* dirichlet() const { return dirichlet_ ? &*dirichlet_ : nullptr; }
  /// True with the water-fill head (config().head == kWaterFill): Gaussian logits as
  /// head(), their allocation by WaterFillPower on the observed fading instead of the softmax.
  bool water_fill() const { return config_.head == PolicyHead::kWaterFill; }

  /// What Allocate returns from now on: the mean action (the default), or with kSample one draw
  /// of the head per column e from RandomStream(obs.seed, Purpose::kPolicy, obs.first_episode + e,
  /// obs.step), so a seed gives the same draws for any thread count and batch split, and the
  /// channel's and plants' streams (other purposes) are untouched. Gaussian-softmax: logits
  /// a = mu + sigma z with z the stream's first k normals and sigma = `std` (> 0; e.g. the final
  /// exploration std of training, PolicyFileInfo::exploration_std); with the scheduling head the
  /// choice of plants is the Gumbel top-N from the exponentials of step obs.step + 2^32, as in
  /// training. Dirichlet: SampleLogDirichlet from the stream; `std` is not used. Not thread-safe
  /// with a concurrent Allocate: set it before an evaluation.
  void set_action(ActionMode mode, double std = 0.0);
  ActionMode action_mode() const { return action_mode_; }
  double action_std() const { return action_std_; }
  /// The scheduling head when the layout has fewer channels than plants (layout.scheduled()):
  /// the m logits are then Plackett-Luce scores and power logits (SchedulingHead), and Allocate
  /// is its mean action; nullptr otherwise.
  const SchedulingHead* scheduling_head() const { return sched_ ? &*sched_ : nullptr; }
  /// The network of the logits (deep-set: rho, the per-plant output network; see deep_set()).
  const Mlp& network() const { return deep_set_ ? deep_set_->rho() : mlp_; }
  /// The deep-set network (deep-set architecture only, else null).
  const DeepSetNetwork* deep_set() const { return deep_set_ ? &*deep_set_ : nullptr; }
  /// True when the parameters do not depend on m (deep-set): the policy runs on any number of
  /// plants of its state dimension (formats/policy_file.h LoadPolicy).
  bool transfers_across_m() const { return config_.architecture == Architecture::kDeepSet; }
  /// Per-plant state dimension (per-plant and deep-set architectures; -1 when the plants differ).
  int plant_dim() const { return plant_dim_; }
  int m() const { return m_; }
  /// The number of plants the policy was trained with (m() unless set). A deep-set policy's
  /// scale-invariant state features x_ij / s, with s the RMS state, lie in [-sqrt(m), sqrt(m)]
  /// for m plants; run on more plants than it was trained with, they are clipped to
  /// sqrt(trained_plants()), the range the network saw, so that one plant far from the others
  /// does not put its input outside everything the network was trained on. With as many plants
  /// or fewer the clip never acts: training and evaluation at the training size are unchanged.
  int trained_plants() const { return trained_plants_; }
  void set_trained_plants(int m);
  int state_dim() const { return state_dim_; }
  /// K earlier fading observations among the inputs (SystemLayout::fading_memory).
  int fading_memory() const { return layout_.fading_memory; }
  /// Rows of the fading input of Logits/Features: [h_obs; h_past] ((1 + K) m rows), then one row of
  /// TimeToGo(t) with config().time_input.
  int fading_rows() const { return m_ * (1 + layout_.fading_memory) + (config_.time_input ? 1 : 0); }
  /// The time input at step t: (time_horizon - t) / time_horizon (0 without time_input).
  double TimeToGo(int t) const {
    return config_.time_input ? static_cast<double>(config_.time_horizon - t) / config_.time_horizon : 0.0;
  }
  double p_max() const { return p_max_; }
  /// Number of logits k (m, or m + 1 with the unused-power logit).
  int k() const { return head_.k(); }
  /// Number of normalised features (per plant for the per-plant architecture).
  int feature_dim() const { return static_cast<int>(offset_.size()); }

  Eigen::Index num_params() const { return theta_.size(); }
  const Vector& params() const { return theta_; }
  void set_params(const Eigen::Ref<const Vector>& theta);

  /// Draws the network weights (He uniform, last layer scaled by 0.01 so the initial allocation
  /// is nearly equal) and the embeddings from `seed`.
  void Initialize(std::uint64_t seed);

  /// Fixed input scaling: every feature f becomes (f - offset) / scale. Set from data with
  /// FitNormalisation (mean and standard deviation of each feature over the samples, std floored
  /// at 1e-6) or directly (e.g. read back from a policy file).
  void FitNormalisation(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs);
  void set_normalisation(Vector offset, Vector scale);
  const Vector& normalisation_offset() const { return offset_; }
  const Vector& normalisation_scale() const { return scale_; }

  /// Logits mu (k x N) for a batch of observations; h_obs is [h_obs; Observation::h_past]
  /// ((1 + K) m x N) with fading memory K = layout.fading_memory (rl::Environment::policy_fading),
  /// then the row of TimeToGo(t) with time_input: fading_rows() rows in all (FitNormalisation
  /// takes the same); kept in ws->logits for BackwardLogits. With
  /// `sink`, the network's activations (its input included) are written there instead of to
  /// ws->mlp (Mlp::ForwardInto; network columns = N, or N x m per plant), for a later
  /// BackwardLogits from those views; the logits are the same to the bit. The deep-set
  /// architecture takes no sink (its three networks keep their activations in ws->deep_set).
  const Matrix& Logits(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs,
                       LearnedPolicyWorkspace* ws, Mlp::ActivationSink* sink = nullptr) const;
  /// Adds dL/dtheta to grad for dL/dmu = dmu (k x N) at the last Logits on ws, or, when
  /// `activations` is given, at the network activations it views (a Logits call's
  /// ws->mlp.activations stored elsewhere; network columns = N, or N x m per plant).
  void BackwardLogits(const Eigen::Ref<const Matrix>& dmu, LearnedPolicyWorkspace* ws, Eigen::Ref<Vector> grad,
                      const Mlp::ActivationViews* activations = nullptr,
                      const Mlp::ActivationViewsF* activations_f = nullptr) const;

 private:
  void Features(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs,
                Matrix* features) const;
  void SyncNetwork();
  /// alpha = the Dirichlet head's link of u; throws wcs::NumericalError "dirichlet: column ..."
  /// for a column of u that is not finite.
  void DirichletAlpha(const Eigen::Ref<const Matrix>& u, Eigen::Ref<Matrix> alpha) const;

  SystemLayout layout_;
  LearnedPolicyConfig config_;
  GaussianSoftmaxHead head_;
  std::optional<DirichletHead> dirichlet_;
  std::optional<SchedulingHead> sched_;
  ActionMode action_mode_ = ActionMode::kMean;
  double action_std_ = 0.0;
  int m_ = 0;
  int trained_plants_ = 0;
  double state_feature_bound_ = 0.0;  // sqrt(trained_plants_) when it is below m_ (deep-set), else 0: no clip
  int state_dim_ = 0;
  int plant_dim_ = 0;  // per-plant architecture: the common state dimension
  double p_max_ = 0.0;
  Mlp mlp_;  // deep-set: unused (a 1 x 1 placeholder); deep_set_ holds the networks
  std::optional<DeepSetNetwork> deep_set_;
  Matrix graph_;  // interference_graph: W (m x m)
  Vector theta_;
  Vector offset_, scale_;
};

}  // namespace wcs::policy
