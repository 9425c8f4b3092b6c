#include <cmath>

#include "wcs/common/check.h"
#include "wcs/plants/plant.h"

namespace wcs::plants {

LinearPlant::LinearPlant(Matrix Ac, Matrix Bc) : Ac_(std::move(Ac)), Bc_(std::move(Bc)) {
  WCS_REQUIRE(Ac_.rows() > 0 && Ac_.rows() == Ac_.cols(),
              "Ac must be square and non-empty, got " << Ac_.rows() << "x" << Ac_.cols());
  WCS_REQUIRE(Bc_.rows() == Ac_.rows(),
              "Bc must have as many rows as Ac (" << Ac_.rows() << "), got " << Bc_.rows());
  WCS_REQUIRE(Bc_.cols() > 0, "Bc must have at least one column (one input)");
  WCS_REQUIRE(Ac_.allFinite() && Bc_.allFinite(), "expected a finite linearisation (Ac, Bc) at the operating point, got a non-finite entry (e.g. a Jacobian that is NaN or infinite there)");
  SetOperatingPoint(Vector::Zero(Ac_.rows()), Vector::Zero(Bc_.cols()));
}

void LinearPlant::Rhs(const double* x, const double* u, double* dx) const {
  const Eigen::Index n = Ac_.rows(), q = Bc_.cols();
  Eigen::Map<Vector>(dx, n).noalias() =
      Ac_ * Eigen::Map<const Vector>(x, n) + Bc_ * Eigen::Map<const Vector>(u, q);
}

void LinearPlant::Jacobian(const double*, const double*, Matrix& dfdx, Matrix& dfdu) const {
  dfdx = Ac_;
  dfdu = Bc_;
}

ScalarPlant::ScalarPlant(double alpha, double beta)
    : LinearPlant(Matrix::Constant(1, 1, alpha), Matrix::Constant(1, 1, beta)),
      alpha_(alpha),
      beta_(beta) {}

PendulumPlant::PendulumPlant(PendulumParams params) : p_(params) {
  WCS_REQUIRE_AT("length", p_.length > 0, "expected a number > 0 (m), got " << ShortestNumber(p_.length));
  WCS_REQUIRE_AT("mass", p_.mass > 0, "expected a number > 0 (kg), got " << ShortestNumber(p_.mass));
  WCS_REQUIRE_AT("damping", p_.damping >= 0, "expected a number >= 0 (N m s/rad), got " << ShortestNumber(p_.damping));
  WCS_REQUIRE_AT("g", std::isfinite(p_.g), "expected a finite number, got " << ShortestNumber(p_.g));
  SetOperatingPoint(Vector::Zero(2), Vector::Zero(1));
}

void PendulumPlant::Rhs(const double* x, const double* u, double* dx) const {
  const double ml2 = p_.mass * p_.length * p_.length;
  dx[0] = x[1];
  dx[1] = p_.g / p_.length * std::sin(x[0]) - p_.damping / ml2 * x[1] + u[0] / ml2;
}

void PendulumPlant::Jacobian(const double* x, const double*, Matrix& dfdx, Matrix& dfdu) const {
  const double ml2 = p_.mass * p_.length * p_.length;
  dfdx.resize(2, 2);
  dfdu.resize(2, 1);
  dfdx << 0.0, 1.0, p_.g / p_.length * std::cos(x[0]), -p_.damping / ml2;
  dfdu << 0.0, 1.0 / ml2;
}

CartPolePlant::CartPolePlant(CartPoleParams params) : p_(params) {
  WCS_REQUIRE_AT("cart_mass", p_.cart_mass > 0, "expected a number > 0 (kg), got " << ShortestNumber(p_.cart_mass));
  WCS_REQUIRE_AT("pole_mass", p_.pole_mass > 0, "expected a number > 0 (kg), got " << ShortestNumber(p_.pole_mass));
  WCS_REQUIRE_AT("half_length", p_.half_length > 0, "expected a number > 0 (m), got " << ShortestNumber(p_.half_length));
  SetOperatingPoint(Vector::Zero(4), Vector::Zero(1));
}

void CartPolePlant::Rhs(const double* x, const double* u, double* dx) const {
  const double total = p_.cart_mass + p_.pole_mass;
  const double th = x[2], thd = x[3];
  const double s = std::sin(th), c = std::cos(th);
  const double temp = (u[0] + p_.pole_mass * p_.half_length * thd * thd * s) / total;
  const double thdd = (p_.g * s - c * temp) /
                      (p_.half_length * (4.0 / 3.0 - p_.pole_mass * c * c / total));
  const double xdd = temp - p_.pole_mass * p_.half_length * thdd * c / total;
  dx[0] = x[1];
  dx[1] = xdd;
  dx[2] = thd;
  dx[3] = thdd;
}

}  // namespace wcs::plants
