#pragma once
// Allocation policies: maps from the access point's observations to a power allocation, evaluated
// on a whole batch of episodes at once.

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
};

/// The shape of the system as the access point sees it: m plants with stacked states.
struct SystemLayout {
  std::vector<PlantSlot> plants;
  int state_dim = 0;   ///< sum of n_i
  double p_max = 0.0;  ///< power budget, sum p_i <= p_max
  int m() const { return static_cast<int>(plants.size()); }
};

/// A batched allocation policy. Columns are episodes: x_obs is state_dim x N, h_obs is m x N and
/// p (output) is m x N with p >= 0 and every column summing to at most p_max. Implementations are
/// constant (thread-safe) and must not allocate per column.
class AllocationPolicy {
 public:
  virtual ~AllocationPolicy() = default;
  virtual std::string name() const = 0;
  virtual void Allocate(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs,
                        Eigen::Ref<Matrix> p) const = 0;
};

/// Names of the built-in baselines, for help texts and validation.
std::vector<std::string> BaselineNames();

/// Makes a baseline by name ("equal", "control-aware"); throws wcs::InputError for other names.
std::unique_ptr<AllocationPolicy> MakeBaseline(const std::string& name, const SystemLayout& layout);

}  // namespace wcs::policy
