#pragma once
// Allocation policies: maps from the access point's observations to a power allocation, evaluated
// on a whole batch of episodes at once.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace wcs::policy {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

/// Where plant i's state sits in the stacked state vector, and what a policy may know of it.
struct PlantSlot {
  std::string name;
  int offset = 0;  ///< first row of this plant in the stacked state
  int dim = 0;     ///< n_i
  Vector x_op;     ///< equilibrium x*_i
  Matrix Q;        ///< cost weight Q_i (n_i x n_i), used by the control-aware heuristic's norm
  /// log of the spectral radius of the plant's discretised open-loop A_i (alpha Ts for a scalar
  /// plant dx/dt = alpha x + beta u): how fast the plant grows per sample period without
  /// control. A feature of the learned policy with `policy.plant_growth` (0 where unknown).
  double growth = 0.0;
};

/// The shape of the system as the access point sees it: m plants with stacked states.
struct SystemLayout {
  std::vector<PlantSlot> plants;
  int state_dim = 0;   ///< sum of n_i
  double p_max = 0.0;  ///< power budget, sum p_i <= p_max
  /// Orthogonal channels N: at most N plants get p_i > 0 per instant; 0 means every plant may.
  int channels = 0;
  /// K earlier fading observations every Observation carries (Observation::h_past, K m rows).
  int fading_memory = 0;
  /// The interference gains G (m x m, G_ij: from plant j's transmitter to plant i's receiver,
  /// zero diagonal) when plants interfere (channel.interference); empty otherwise.
  Matrix interference;
  int m() const { return static_cast<int>(plants.size()); }
  /// True when fewer channels than plants restrict who transmits (0 < channels < m).
  bool scheduled() const { return channels > 0 && channels < m(); }
  /// The number of plants that may transmit per instant: channels, or m when unrestricted.
  int max_transmitting() const { return scheduled() ? channels : m(); }
};

/// What the access point knows at one sample instant of a batch of N episodes (one column per
/// episode): the observed states and fading, and where the batch is, for policies that depend on
/// time (round-robin by turns) or draw random numbers reproducibly (from
/// random::RandomStream(seed, random::Purpose::kPolicy, first_episode + e, step)).
struct Observation {
  Observation(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs, int step_ = 0,
              std::uint64_t first_episode_ = 0, std::uint64_t seed_ = 0)
      : x(x_obs), h(h_obs), step(step_), first_episode(first_episode_), seed(seed_), h_past(NoPast()) {}
  /// With the earlier fading observations (layout.fading_memory = K > 0): h_past is K m x N.
  Observation(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs,
              const Eigen::Ref<const Matrix>& h_past_, int step_, std::uint64_t first_episode_, std::uint64_t seed_)
      : x(x_obs), h(h_obs), step(step_), first_episode(first_episode_), seed(seed_), h_past(h_past_) {}

  Eigen::Ref<const Matrix> x;      ///< x_obs, state_dim x N (plants stacked in scenario order)
  Eigen::Ref<const Matrix> h;      ///< h_obs, m x N (may be negative: observation noise)
  int step = 0;                    ///< t of every episode of the batch, 0-based
  std::uint64_t first_episode = 0; ///< global index of the episode in column 0
  std::uint64_t seed = 0;          ///< the run's seed
  /// The K earlier fading observations (SystemLayout::fading_memory), K m x N: rows j m .. j m +
  /// m - 1 hold h_obs of step t - 1 - j. Before the first step of an episode (t - 1 - j < 0) they
  /// repeat h_obs at step 0. 0 x 0 when the layout keeps no memory.
  Eigen::Ref<const Matrix> h_past;
  Eigen::Index episodes() const { return x.cols(); }

 private:
  static const Matrix& NoPast() {
    static const Matrix empty;
    return empty;
  }
};

/// A batched allocation policy, the extension point for allocation rules of one's own
/// (docs/library.md): implement name() and Allocate(const Observation&, p), register a factory
/// with rl::PolicyRegistry, and the policy runs wherever a built-in one does.
///
/// p (output) is m x N with p >= 0 and every column summing to at most p_max. Implementations
/// are constant (one instance is shared by every thread) and should not allocate per column.
class AllocationPolicy {
 public:
  virtual ~AllocationPolicy() = default;
  /// The name results are reported under.
  virtual std::string name() const = 0;
  virtual void Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const = 0;

  /// Allocate(Observation(x_obs, h_obs), p): the allocation at step 0 of episodes from 0. A class
  /// that overrides Allocate and calls this form on itself adds `using AllocationPolicy::Allocate;`.
  void Allocate(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs,
                Eigen::Ref<Matrix> p) const {
    Allocate(Observation(x_obs, h_obs), p);
  }
};

/// The channel rule (docs/scheduling.md): with layout.scheduled() (0 < N = channels < m), at most
/// N entries of every column of p may be > 0. Throws std::logic_error (WCS_CHECK: a policy bug,
/// not a user error) naming `who` (the policy), the column and the count when a column breaks it;
/// does nothing for an unscheduled layout.
void CheckChannels(const SystemLayout& layout, const Eigen::Ref<const Matrix>& p, const std::string& who);

}  // namespace wcs::policy
