#pragma once
// Continuous-time plant models dx/dt = f(x, u).

#include <memory>
#include <string>

#include <Eigen/Dense>

namespace wcs::plants {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

/// A continuous-time plant dx/dt = f(x, u) with x in R^n and u in R^q, and an operating point
/// (x*, u*) with f(x*, u*) = 0 about which it is linearised and regulated.
///
/// A plant is a constant description: it holds parameters, never workspace, so one instance may
/// be shared by every thread.
class Plant {
 public:
  virtual ~Plant() = default;

  /// Model name as written in scenario files ("scalar", "pendulum", ...).
  virtual std::string model() const = 0;
  /// n, the state dimension.
  virtual int state_dim() const = 0;
  /// q, the input dimension.
  virtual int input_dim() const = 0;

  /// dx = f(x, u); x has n entries, u has q, dx has n. Must not allocate or throw: it is called
  /// from inside CVODE. Non-finite results are reported by the integrator.
  virtual void Rhs(const double* x, const double* u, double* dx) const = 0;

  /// Rhs for `count` copies of the plant at once (the batched integrator's columns): copy c's
  /// state at x + c x_stride, input at u + c u_stride, derivative to dx + c dx_stride. The
  /// default calls Rhs copy by copy; a plant with a cheaper batched form (expression plants)
  /// overrides it. The same rules as Rhs: no allocation, no throw.
  virtual void RhsBatch(int count, const double* x, int x_stride, const double* u, int u_stride, double* dx,
                        int dx_stride) const;

  /// True when Jacobian() gives the analytic derivatives.
  virtual bool has_jacobian() const { return false; }
  /// Analytic Jacobians at (x, u): dfdx is n x n, dfdu is n x q. Only called when
  /// has_jacobian() is true.
  virtual void Jacobian(const double* x, const double* u, Matrix& dfdx, Matrix& dfdu) const;

  /// True when f is exactly linear, f(x, u) = Ac x + Bc u; then linear() holds Ac and Bc.
  virtual bool is_linear() const { return false; }

  /// Operating point x* (n) and u* (q); zero unless set.
  const Vector& x_op() const { return x_op_; }
  const Vector& u_op() const { return u_op_; }

  /// f(x, u) as a vector, for convenience outside hot loops.
  Vector Evaluate(const Vector& x, const Vector& u) const;

 protected:
  // Derived constructors call this once their dimensions are known.
  void SetOperatingPoint(Vector x_op, Vector u_op);

 private:
  Vector x_op_;
  Vector u_op_;
};

/// dx/dt = Ac x + Bc u. Ac is n x n, Bc is n x q. Operating point (0, 0).
class LinearPlant : public Plant {
 public:
  LinearPlant(Matrix Ac, Matrix Bc);
  std::string model() const override { return "linear"; }
  int state_dim() const override { return static_cast<int>(Ac_.rows()); }
  int input_dim() const override { return static_cast<int>(Bc_.cols()); }
  void Rhs(const double* x, const double* u, double* dx) const override;
  bool has_jacobian() const override { return true; }
  void Jacobian(const double* x, const double* u, Matrix& dfdx, Matrix& dfdu) const override;
  bool is_linear() const override { return true; }
  const Matrix& Ac() const { return Ac_; }
  const Matrix& Bc() const { return Bc_; }

 private:
  Matrix Ac_;
  Matrix Bc_;
};

/// The paper's scalar plant dx/dt = alpha x + beta u (1/s), a LinearPlant with n = q = 1.
class ScalarPlant : public LinearPlant {
 public:
  ScalarPlant(double alpha, double beta);
  std::string model() const override { return "scalar"; }
  double alpha() const { return alpha_; }
  double beta() const { return beta_; }

 private:
  double alpha_;
  double beta_;
};

/// Damped pendulum with torque input, angle measured from the upright position:
///   theta' = omega
///   omega' = (g / l) sin(theta) - b / (m l^2) omega + tau / (m l^2)
/// State x = [theta (rad), omega (rad/s)], input u = [tau (N m)]. Operating point: upright at rest.
struct PendulumParams {
  double g = 9.81;       ///< gravitational acceleration, m/s^2
  double length = 1.0;   ///< l, m
  double mass = 1.0;     ///< m, kg (point mass at the tip)
  double damping = 0.1;  ///< b, N m s/rad
};

class PendulumPlant : public Plant {
 public:
  explicit PendulumPlant(PendulumParams params);
  std::string model() const override { return "pendulum"; }
  int state_dim() const override { return 2; }
  int input_dim() const override { return 1; }
  void Rhs(const double* x, const double* u, double* dx) const override;
  bool has_jacobian() const override { return true; }
  void Jacobian(const double* x, const double* u, Matrix& dfdx, Matrix& dfdu) const override;
  const PendulumParams& params() const { return p_; }

 private:
  PendulumParams p_;
};

/// Cart-pole (Barto, Sutton and Anderson, 1983, with the corrected equations of Florian, 2007,
/// frictionless). State x = [position (m), velocity (m/s), pole angle from upright (rad), angular
/// velocity (rad/s)], input u = [force on the cart (N)]:
///   theta'' = (g sin th - cos th (F + m_p l th'^2 sin th) / M) / (l (4/3 - m_p cos^2 th / M))
///   x''     = (F + m_p l (th'^2 sin th - theta'' cos th)) / M,    M = m_c + m_p
/// Standard parameters: g = 9.8, cart mass 1.0 kg, pole mass 0.1 kg, half pole length 0.5 m.
/// No analytic Jacobian: linearisation uses central differences.
struct CartPoleParams {
  double g = 9.8;
  double cart_mass = 1.0;
  double pole_mass = 0.1;
  double half_length = 0.5;
};

class CartPolePlant : public Plant {
 public:
  explicit CartPolePlant(CartPoleParams params);
  std::string model() const override { return "cartpole"; }
  int state_dim() const override { return 4; }
  int input_dim() const override { return 1; }
  void Rhs(const double* x, const double* u, double* dx) const override;
  const CartPoleParams& params() const { return p_; }

 private:
  CartPoleParams p_;
};

}  // namespace wcs::plants
