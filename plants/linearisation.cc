#include "wcs/plants/linearisation.h"

#include <cmath>
#include <limits>

#include "wcs/common/check.h"

namespace wcs::plants {

Linearisation LineariseNumerically(const Plant& plant, const Vector& x0, const Vector& u0) {
  const int n = plant.state_dim(), q = plant.input_dim();
  WCS_CHECK(x0.size() == n, "expected x0 of size " << n << ", got " << x0.size());
  WCS_CHECK(u0.size() == q, "expected u0 of size " << q << ", got " << u0.size());
  const double base = std::cbrt(std::numeric_limits<double>::epsilon());
  Linearisation lin;
  lin.Ac.resize(n, n);
  lin.Bc.resize(n, q);
  Vector x = x0, u = u0, fp(n), fm(n);
  for (int j = 0; j < n + q; ++j) {
    double& z = j < n ? x[j] : u[j - n];
    const double z0 = z;
    const double h = base * std::max(1.0, std::abs(z0));
    z = z0 + h;
    plant.Rhs(x.data(), u.data(), fp.data());
    z = z0 - h;
    plant.Rhs(x.data(), u.data(), fm.data());
    z = z0;
    const Vector col = (fp - fm) / (2.0 * h);
    if (j < n) lin.Ac.col(j) = col;
    else lin.Bc.col(j - n) = col;
  }
  lin.analytic = false;
  return lin;
}

Linearisation Linearise(const Plant& plant, const Vector& x0, const Vector& u0) {
  if (!plant.has_jacobian()) return LineariseNumerically(plant, x0, u0);
  Linearisation lin;
  plant.Jacobian(x0.data(), u0.data(), lin.Ac, lin.Bc);
  lin.analytic = true;
  return lin;
}

}  // namespace wcs::plants
