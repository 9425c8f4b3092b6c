#include "wcs/rl/scenario.h"

#include <cmath>

#include <Eigen/Eigenvalues>

#include "wcs/common/check.h"

namespace wcs::rl {

const char* ToString(Dynamics d) {
  switch (d) {
    case Dynamics::kLinear: return "linear";
    case Dynamics::kNonlinear: return "nonlinear";
    case Dynamics::kLinearised: return "linearised";
  }
  return "?";
}

const char* ToString(LossAction a) {
  switch (a) {
    case LossAction::kOperatingPoint: return "operating-point";
    case LossAction::kHold: return "hold";
  }
  return "?";
}

namespace {

void RequireShape(const std::string& plant, const char* field, const Matrix& M, Eigen::Index rows,
                  Eigen::Index cols) {
  WCS_REQUIRE(M.rows() == rows && M.cols() == cols,
              "plant '" << plant << "': " << field << " must be " << rows << "x" << cols << ", got "
                        << M.rows() << "x" << M.cols());
  WCS_REQUIRE(M.allFinite(), "plant '" << plant << "': " << field << " must be finite");
}

void RequirePsd(const std::string& plant, const char* field, const Matrix& M, bool definite) {
  const double scale = std::max(1.0, M.norm());
  WCS_REQUIRE((M - M.transpose()).norm() <= 1e-12 * scale,
              "plant '" << plant << "': " << field << " must be symmetric");
  const double lo = Eigen::SelfAdjointEigenSolver<Matrix>(M).eigenvalues().minCoeff();
  if (definite) {
    WCS_REQUIRE(lo > 0, "plant '" << plant << "': " << field << " must be positive definite (smallest eigenvalue " << lo << ")");
  } else {
    WCS_REQUIRE(lo >= -1e-12 * scale, "plant '" << plant << "': " << field
                                                << " must be positive semidefinite (a covariance or weight; smallest eigenvalue " << lo << ")");
  }
}

}  // namespace

void PlantSpec::Validate() const {
  WCS_REQUIRE(!name.empty(), "every plant needs a name");
  WCS_REQUIRE(plant != nullptr, "plant '" << name << "' has no model");
  const int n = plant->state_dim(), q = plant->input_dim();
  RequireShape(name, "controller.Q", controller_Q, n, n);
  RequireShape(name, "controller.R", controller_R, q, q);
  RequirePsd(name, "controller.Q", controller_Q, false);
  RequirePsd(name, "controller.R", controller_R, true);
  if (K) RequireShape(name, "controller.K", *K, q, n);
  RequireShape(name, "process_noise", process_noise, n, n);
  RequirePsd(name, "process_noise", process_noise, false);
  RequireShape(name, "initial_state", initial_covariance, n, n);
  RequirePsd(name, "initial_state", initial_covariance, false);
  RequireShape(name, "cost", cost_Q, n, n);
  RequirePsd(name, "cost", cost_Q, false);
  WCS_REQUIRE(std::isfinite(fading_rate) && fading_rate > 0,
              "plant '" << name << "': fading_rate must be > 0, got " << fading_rate);
  const Vector f0 = plant->Evaluate(plant->x_op(), plant->u_op());
  WCS_REQUIRE(f0.allFinite() && f0.norm() <= 1e-9 * std::max(1.0, plant->x_op().norm()),
              "plant '" << name << "': the operating point is not an equilibrium, |f(x*, u*)| = " << f0.norm());
}

void ScenarioSpec::Validate() const {
  WCS_REQUIRE(std::isfinite(sample_period) && sample_period > 0,
              "sample_period must be > 0 s, got " << sample_period);
  WCS_REQUIRE(std::isfinite(p_max) && p_max > 0, "power_budget must be > 0, got " << p_max);
  WCS_REQUIRE(!plants.empty(), "plants: at least one plant is needed");
  for (std::size_t i = 0; i < plants.size(); ++i) {
    plants[i].Validate();
    for (std::size_t j = 0; j < i; ++j)
      WCS_REQUIRE(plants[i].name != plants[j].name, "plant name '" << plants[i].name << "' is used twice");
    if (dynamics == Dynamics::kLinear)
      WCS_REQUIRE(plants[i].plant->is_linear(),
                  "plant '" << plants[i].name << "' (model " << plants[i].plant->model()
                            << ") is nonlinear: use dynamics nonlinear or linearised, not linear");
  }
  WCS_REQUIRE(std::isfinite(observation_state_variance) && observation_state_variance >= 0,
              "observation.state_variance must be >= 0, got " << observation_state_variance);
  WCS_REQUIRE(std::isfinite(observation_fading_variance) && observation_fading_variance >= 0,
              "observation.fading_variance must be >= 0, got " << observation_fading_variance);
  WCS_REQUIRE(discount > 0 && discount <= 1, "discount must be in (0, 1], got " << discount);
  WCS_REQUIRE(train_episodes > 0, "train.episodes must be > 0, got " << train_episodes);
  WCS_REQUIRE(train_horizon > 0, "train.horizon must be > 0, got " << train_horizon);
  WCS_REQUIRE(test_episodes > 0, "test.episodes must be > 0, got " << test_episodes);
  WCS_REQUIRE(test_horizon > 0, "test.horizon must be > 0, got " << test_horizon);
  integrator.Validate();
}

}  // namespace wcs::rl
