#include "wcs/rl/scenario.h"

#include "wcs/channel/channel.h"

#include <cmath>
#include <iomanip>
#include <sstream>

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

const char* ToString(Estimator e) {
  switch (e) {
    case Estimator::kNone: return "none";
    case Estimator::kKalman: return "kalman";
  }
  return "?";
}

namespace {

std::string Num(double v) { return ShortestNumber(v); }

void RequireShape(const std::string& key, const Matrix& M, Eigen::Index rows, Eigen::Index cols,
                  const std::string& context) {
  WCS_REQUIRE_AT(key, M.rows() == rows && M.cols() == cols,
                 "expected a " << rows << "x" << cols << " matrix (" << context << "), got " << M.rows() << "x" << M.cols());
  WCS_REQUIRE_AT(key, M.allFinite(), "expected finite entries");
}

// Symmetric, and positive semidefinite (or definite); `noun` says what the matrix is.
void RequireWeight(const std::string& key, const Matrix& M, bool definite, const std::string& noun) {
  const double scale = std::max(1.0, M.norm());
  for (Eigen::Index r = 0; r < M.rows(); ++r)
    for (Eigen::Index c = r + 1; c < M.cols(); ++c)
      WCS_REQUIRE_AT(key, !(std::abs(M(r, c) - M(c, r)) > 1e-12 * scale),
                     "expected a symmetric matrix (" << noun << "), got entry [" << r << "][" << c << "] = " << Num(M(r, c))
                                                     << " but [" << c << "][" << r << "] = " << Num(M(c, r)));
  const double lo = Eigen::SelfAdjointEigenSolver<Matrix>(M).eigenvalues().minCoeff();
  std::ostringstream got;
  if (M.size() == 1) got << Num(M(0, 0));
  else got << "smallest eigenvalue " << std::setprecision(6) << lo;
  if (definite)
    WCS_REQUIRE_AT(key, lo > 0, (M.size() == 1 ? "expected a number > 0" : "expected a positive definite matrix")
                                    << " (" << noun << "), got " << got.str());
  else
    WCS_REQUIRE_AT(key, lo >= -1e-12 * scale,
                   (M.size() == 1 ? "expected a number >= 0" : "expected a positive semidefinite matrix")
                       << " (" << noun << "), got " << got.str());
}

std::string States(const std::string& name, int n, const char* what) {
  return "plant '" + name + "' has " + std::to_string(n) + " " + what + (n == 1 ? "" : "s");
}

}  // namespace

// The rules below are the only place each is written: the scenario reader checks syntax and
// types and maps the key path of an error thrown here to the file and line of the value.
void PlantSpec::Validate() const {
  WCS_REQUIRE_AT("name", !name.empty(), "expected a non-empty name");
  WCS_REQUIRE_AT("model", plant != nullptr, "plant '" << name << "' has no model");
  const int n = plant->state_dim(), q = plant->input_dim();
  const std::string ctx_n = States(name, n, "state"), ctx_q = States(name, q, "input");
  RequireShape("controller.Q", controller_Q, n, n, ctx_n);
  RequireShape("controller.R", controller_R, q, q, ctx_q);
  RequireWeight("controller.Q", controller_Q, false, "the LQR state weight");
  RequireWeight("controller.R", controller_R, true, "the LQR input weight");
  if (K) RequireShape("controller.K", *K, q, n, "q x n: " + ctx_q + " and " + std::to_string(n) + (n == 1 ? " state" : " states"));
  RequireShape("process_noise", process_noise, n, n, ctx_n);
  RequireWeight("process_noise", process_noise, false, "a covariance");
  RequireShape("initial_state", initial_covariance, n, n, ctx_n);
  RequireWeight("initial_state", initial_covariance, false, "a covariance");
  RequireShape("cost", cost_Q, n, n, ctx_n);
  RequireWeight("cost", cost_Q, false, "a weight");
  WCS_REQUIRE_AT("fading_rate", std::isfinite(fading_rate) && fading_rate > 0,
                 "expected a number > 0 (the rate lambda of h ~ Exp(lambda)), got " << Num(fading_rate));
  if (input_limits.size() != 0) {
    RequireShape("input_limits", input_limits, q, 2, "one row [lo, hi] per input: " + ctx_q);
    const Vector u0 = plant->u_op();
    for (int j = 0; j < q; ++j) {
      const double lo = input_limits(j, 0), hi = input_limits(j, 1);
      const std::string which = q == 1 ? "" : " of input " + std::to_string(j);
      WCS_REQUIRE_AT("input_limits", lo < hi,
                     "expected limits [lo, hi] with lo < hi" << which << ", got [" << Num(lo) << ", " << Num(hi) << "]");
      WCS_REQUIRE_AT("input_limits", lo <= u0[j] && u0[j] <= hi,
                     "expected limits [lo, hi] containing the operating input u* = " << Num(u0[j]) << which << ", got ["
                                                                                      << Num(lo) << ", " << Num(hi) << "]");
    }
  }
  const Vector f0 = plant->Evaluate(plant->x_op(), plant->u_op());
  WCS_REQUIRE_AT("", f0.allFinite() && f0.norm() <= 1e-9 * std::max(1.0, plant->x_op().norm()),
                 "plant '" << name << "': the operating point is not an equilibrium, |f(x*, u*)| = " << f0.norm());
}

void ScenarioSpec::Validate() const {
  WCS_REQUIRE_AT("sample_period", std::isfinite(sample_period) && sample_period > 0,
                 "expected a number > 0 (s), got " << Num(sample_period));
  WCS_REQUIRE_AT("power_budget", std::isfinite(p_max) && p_max > 0, "expected a number > 0, got " << Num(p_max));
  WCS_REQUIRE_AT("plants", !plants.empty(), "expected at least one plant, got none");
  for (std::size_t i = 0; i < plants.size(); ++i) {
    const std::string at = "plants[" + std::to_string(i) + "]";
    try {
      plants[i].Validate();
    } catch (const InputError& e) {
      throw e.Under(at);
    }
    for (std::size_t j = 0; j < i; ++j)
      WCS_REQUIRE_AT(at + ".name", plants[i].name != plants[j].name,
                     "expected a unique plant name, got '" << plants[i].name << "' again (first used by plants[" << j << "])");
    if (dynamics == Dynamics::kLinear)
      WCS_REQUIRE_AT(at + ".model", plants[i].plant->is_linear(),
                     (plants[i].plant->model() == "expression"
                          ? "expected a linear model because dynamics is linear, got expressions f that are not affine "
                            "in the states and inputs"
                          : "expected a linear model (scalar or linear) because dynamics is linear, got '" +
                                plants[i].plant->model() + "'")
                         << "; use dynamics: nonlinear or linearised");
  }
  WCS_REQUIRE_AT("observation.state_variance", std::isfinite(observation_state_variance) && observation_state_variance >= 0,
                 "expected a number >= 0, got " << Num(observation_state_variance));
  WCS_REQUIRE_AT("observation.fading_variance", std::isfinite(observation_fading_variance) && observation_fading_variance >= 0,
                 "expected a number >= 0, got " << Num(observation_fading_variance));
  WCS_REQUIRE_AT("observation.fading_memory", fading_memory >= 0 && fading_memory <= kMaxFadingMemory,
                 "expected an integer in [0, " << kMaxFadingMemory << "] (earlier fading observations), got " << fading_memory);
  WCS_REQUIRE_AT("observation.fading_delay", fading_delay >= 0 && fading_delay <= kMaxFadingDelay,
                 "expected an integer in [0, " << kMaxFadingDelay << "] (the age of the observed fading in sample periods), got "
                                               << fading_delay);
  if (estimator == Estimator::kKalman) {
    WCS_REQUIRE_AT("observation.estimator", controller_uses_observation,
                   "expected none because observation.controller_uses_observation is false (the controller sees "
                   "the true state), got kalman");
    WCS_REQUIRE_AT("observation.estimator", observation_state_variance > 0,
                   "expected none because observation.state_variance is 0 (exact observations), got kalman");
  }
  WCS_REQUIRE_AT("channel.delay", channel_delay == 0 || channel_delay == 1,
                 "expected 0 or 1 (sample periods), got " << channel_delay);
  WCS_REQUIRE_AT("channel.channels", channels >= 0 && channels <= static_cast<int>(plants.size()),
                 "expected an integer in [1, " << plants.size() << "] (at most the number of plants), got " << channels);
  // Scheduled plants transmit on orthogonal channels: nobody shares one, so nobody interferes.
  WCS_REQUIRE_AT("channel.interference", channels == 0 || channels == static_cast<int>(plants.size()) ||
                                             channel.interference.size() == 0,
                 "expected no interference gains with channel.channels = " << channels << " < m = " << plants.size()
                     << " (scheduled plants transmit on orthogonal channels), got a gain matrix");
  WCS_REQUIRE_AT("discount", discount > 0 && discount <= 1, "expected a number in (0, 1], got " << Num(discount));
  WCS_REQUIRE_AT("train.episodes", train_episodes > 0, "expected an integer >= 1, got " << train_episodes);
  WCS_REQUIRE_AT("train.horizon", train_horizon > 0, "expected an integer >= 1, got " << train_horizon);
  WCS_REQUIRE_AT("test.episodes", test_episodes > 0, "expected an integer >= 1, got " << test_episodes);
  WCS_REQUIRE_AT("test.horizon", test_horizon > 0, "expected an integer >= 1, got " << test_horizon);
  try {
    integrator.Validate();
  } catch (const InputError& e) {
    throw e.Under("integrator");
  }
  {  // the channel model's own rules (wcs/channel/channel.h)
    std::vector<double> rates;
    for (const PlantSpec& ps : plants) rates.push_back(ps.fading_rate);
    channel::Channel(std::move(rates), observation_state_variance, observation_fading_variance, channel, p_max);
  }
}

}  // namespace wcs::rl
