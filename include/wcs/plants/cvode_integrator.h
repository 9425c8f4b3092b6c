#pragma once
// RAII wrapper over SUNDIALS CVODE that integrates one plant over one sample interval with the
// input held constant (zero-order hold).

#include <memory>
#include <string>
#include <vector>

#include "wcs/plants/plant.h"

namespace wcs::plants {

/// Integrator settings. Tolerances are CVODE's: the local error in each component is kept below
/// rtol |x_j| + atol.
struct IntegratorOptions {
  enum class Method { kBdf, kAdams };
  double rtol = 1e-8;
  double atol = 1e-10;
  long max_steps = 20000;  ///< internal steps allowed per sample interval
  Method method = Method::kBdf;

  /// Throws wcs::InputError naming the field when a setting is out of range.
  void Validate() const;
};

/// Counters summed over every call of Integrate().
struct IntegratorStats {
  long steps = 0;
  long rhs_evals = 0;
  long jac_evals = 0;
  long error_test_fails = 0;
  long nonlinear_fails = 0;
};

/// Integrates dx/dt = f(x, u) for one plant with u held over an interval. Owns one SUNContext,
/// the state vector, the dense matrix and linear solver and the CVODE memory, which it reuses
/// (CVodeReInit) for every interval: no allocation after construction. Move-only; one instance
/// per thread.
class CvodeIntegrator {
 public:
  /// `label` names the plant in error messages. `plant` must outlive the integrator.
  CvodeIntegrator(const Plant& plant, std::string label, IntegratorOptions options = {});
  ~CvodeIntegrator();
  CvodeIntegrator(CvodeIntegrator&&) noexcept;
  CvodeIntegrator& operator=(CvodeIntegrator&&) noexcept;
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  /// Advances x (n entries, in place) from time t0 to t0 + dt with the input u (q entries) held.
  /// Throws wcs::NumericalError naming the plant, the time reached and CVODE's flag on failure.
  void Integrate(double t0, double dt, const double* u, double* x);

  const IntegratorStats& stats() const { return stats_; }
  const Plant& plant() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  IntegratorStats stats_;
};

/// Integrates many plants as ONE ODE system over an interval: `copies` columns (episodes) of the
/// stacked state of `plants` (column-major, state_dim rows per column, inputs likewise), so that
/// CVODE's per-step overhead is paid once for all of them. The Newton systems are block-diagonal
/// and solved with SUNDIALS' band solver (half-bandwidth max n_i - 1) for BDF; Adams uses
/// fixed-point iteration (no linear solve; for non-stiff plants).
///
/// Error control: CVODE's weighted RMS norm over the whole vector would let one plant's error hide
/// among thousands of others, so the weights are scaled by sqrt(size / n_max): the norm is then at
/// least the root-sum-square of the per-plant RMS errors, and every plant meets rtol |x| + atol at
/// least as strictly as when integrated on its own. Columns marked in `skip` are left untouched.
/// Results depend on which columns are integrated together (adaptive steps are shared), never on
/// threads: callers batch over fixed work units.
///
/// Cost (a batch is thousands of states, so the per-entry work dominates): the state vector
/// carries its own vector kernels (linear sums, scalings, the fused multi-vector operations and
/// the norm), compiled with the project's flags instead of SUNDIALS' generic serial ones, which
/// CVODE's internal vectors inherit as clones. Plants that are exactly PendulumPlant are evaluated
/// all columns at once with a vector sine (glibc's libmvec where linked) instead of one virtual
/// Rhs per plant and column; the kernel is checked against PendulumPlant::Rhs at construction and
/// any other plant (subclasses included) goes through its own Rhs. Adams caps the growth of the
/// first step after each re-initialisation (CVodeSetEtaMaxFirstStep), which avoids error-test
/// failures during the order climb.
class CvodeBatchIntegrator {
 public:
  /// `plants` in stacked order (each must outlive the integrator).
  CvodeBatchIntegrator(std::vector<const Plant*> plants, int copies, std::string label, IntegratorOptions options = {});
  ~CvodeBatchIntegrator();
  CvodeBatchIntegrator(CvodeBatchIntegrator&&) noexcept;
  CvodeBatchIntegrator& operator=(CvodeBatchIntegrator&&) noexcept;

  /// Advances columns c < columns of x (state_dim x copies) with u (input_dim x copies) held, for
  /// every c with skip[c] == 0. Throws wcs::NumericalError on failure, leaving x unchanged.
  void Integrate(double t0, double dt, const double* u, double* x, const unsigned char* skip, int columns);

  /// The first interval after this estimates CVODE's initial step afresh; later intervals start
  /// with that step. Call at the start of every fixed work unit (results must not depend on what
  /// a thread integrated before).
  void ForgetHistory();

  const IntegratorStats& stats() const { return stats_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  IntegratorStats stats_;
};

}  // namespace wcs::plants
