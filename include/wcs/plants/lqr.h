#pragma once
// Discrete-time LQR through the discrete algebraic Riccati equation.

#include "wcs/plants/plant.h"

namespace wcs::plants {

/// Solution of the DARE  P = A'PA - A'PB (R + B'PB)^{-1} B'PA + Q  and the gain
/// K = (R + B'PB)^{-1} B'PA, so that u = -K x minimises sum x'Qx + u'Ru for x+ = A x + B u.
struct LqrSolution {
  Matrix P;               ///< n x n, symmetric positive semidefinite
  Matrix K;               ///< q x n
  double residual = 0.0;  ///< ||DARE(P) - P||_F / max(1, ||P||_F, ||A'PA||_F)
  double closed_loop_spectral_radius = 0.0;  ///< rho(A - B K), < 1
  int iterations = 0;
};

/// Solves the DARE with the structured doubling algorithm (Chu, Fan, Lin and Wang, 2004), which
/// converges quadratically and needs no initial stabilising gain, followed by one Newton (Hewer)
/// refinement step. Q (n x n) must be symmetric positive semidefinite and R (q x q) symmetric
/// positive definite. Throws wcs::InputError when (A, B) is not stabilisable, weights are
/// invalid, or the iteration does not converge; `label` names the plant in the message.
LqrSolution SolveDiscreteLqr(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                             const std::string& label = "plant");

}  // namespace wcs::plants
