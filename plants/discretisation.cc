#include "wcs/plants/discretisation.h"

#include "wcs/common/check.h"

namespace wcs::plants {

IntegratorOptions DiscretisationIntegratorOptions() {
  IntegratorOptions o;
  o.method = IntegratorOptions::Method::kAdams;  // non-stiff, high order: cheap at tight tolerance
  o.rtol = 1e-13;
  o.atol = 1e-15;
  o.max_steps = 200000;
  return o;
}

Discretisation DiscretiseZoh(const Matrix& Ac, const Matrix& Bc, double Ts, const std::string& label,
                             IntegratorOptions options) {
  WCS_REQUIRE(Ts > 0, "sample period must be > 0 s, got " << Ts);
  WCS_REQUIRE(Ac.rows() == Ac.cols(), "Ac must be square, got " << Ac.rows() << "x" << Ac.cols());
  WCS_REQUIRE(Bc.rows() == Ac.rows(), "Bc must have " << Ac.rows() << " rows, got " << Bc.rows());
  const Eigen::Index n = Ac.rows(), q = Bc.cols(), na = n + q;
  Matrix M = Matrix::Zero(na, na);
  M.topLeftCorner(n, n) = Ac;
  M.topRightCorner(n, q) = Bc;
  // The augmented system has no input of its own; LinearPlant needs one column, so give it a
  // zero input that is never driven.
  LinearPlant augmented(M, Matrix::Zero(na, 1));
  CvodeIntegrator integrator(augmented, label + " (discretisation)", options);
  Matrix expM(na, na);
  const double zero = 0.0;
  for (Eigen::Index j = 0; j < na; ++j) {
    Vector z = Vector::Unit(na, j);
    integrator.Integrate(0.0, Ts, &zero, z.data());
    expM.col(j) = z;
  }
  Discretisation d;
  d.A = expM.topLeftCorner(n, n);
  d.B = expM.topRightCorner(n, q);
  d.Ts = Ts;
  return d;
}

}  // namespace wcs::plants
