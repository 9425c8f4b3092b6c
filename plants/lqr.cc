#include "wcs/plants/lqr.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "wcs/common/check.h"

namespace wcs::plants {

namespace {

double SpectralRadius(const Matrix& M) {
  return M.eigenvalues().cwiseAbs().maxCoeff();
}

Matrix DareRhs(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R, const Matrix& P) {
  const Matrix BtP = B.transpose() * P;
  const Matrix S = R + BtP * B;
  return A.transpose() * P * A - (BtP * A).transpose() * S.ldlt().solve(BtP * A) + Q;
}

}  // namespace

LqrSolution SolveDiscreteLqr(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                             const std::string& label) {
  const Eigen::Index n = A.rows(), q = B.cols();
  WCS_REQUIRE(A.cols() == n, "plant '" << label << "': A must be square, got " << n << "x" << A.cols());
  WCS_REQUIRE(B.rows() == n, "plant '" << label << "': B must have " << n << " rows, got " << B.rows());
  WCS_REQUIRE(Q.rows() == n && Q.cols() == n,
              "plant '" << label << "': controller Q must be " << n << "x" << n << ", got " << Q.rows() << "x" << Q.cols());
  WCS_REQUIRE(R.rows() == q && R.cols() == q,
              "plant '" << label << "': controller R must be " << q << "x" << q << ", got " << R.rows() << "x" << R.cols());
  WCS_REQUIRE((Q - Q.transpose()).norm() <= 1e-12 * std::max(1.0, Q.norm()),
              "plant '" << label << "': controller Q must be symmetric");
  WCS_REQUIRE((R - R.transpose()).norm() <= 1e-12 * std::max(1.0, R.norm()),
              "plant '" << label << "': controller R must be symmetric");
  WCS_REQUIRE(Eigen::SelfAdjointEigenSolver<Matrix>(Q).eigenvalues().minCoeff() >= -1e-12 * std::max(1.0, Q.norm()),
              "plant '" << label << "': controller Q must be positive semidefinite");
  Eigen::LLT<Matrix> Rllt(R);
  WCS_REQUIRE(Rllt.info() == Eigen::Success, "plant '" << label << "': controller R must be positive definite");

  // Structured doubling: A_0 = A, G_0 = B R^{-1} B', H_0 = Q;
  //   W = I + G H,  A+ = A W^{-1} A,  G+ = G + A W^{-1} G A',  H+ = H + A' H W^{-1} A.
  // H_k increases monotonically to the stabilising solution P.
  const Matrix I = Matrix::Identity(n, n);
  Matrix Ak = A, Gk = B * Rllt.solve(B.transpose()), Hk = Q;
  LqrSolution sol;
  constexpr int kMaxIterations = 200;
  bool converged = false;
  for (int it = 1; it <= kMaxIterations; ++it) {
    Eigen::PartialPivLU<Matrix> W(I + Gk * Hk);
    const Matrix WinvA = W.solve(Ak);
    const Matrix WinvG = W.solve(Gk);
    const Matrix Hnext = Hk + Ak.transpose() * Hk * WinvA;
    const Matrix Gnext = Gk + Ak * WinvG * Ak.transpose();
    Ak = Ak * WinvA;
    const double change = (Hnext - Hk).norm();
    Hk = 0.5 * (Hnext + Hnext.transpose());
    Gk = 0.5 * (Gnext + Gnext.transpose());
    sol.iterations = it;
    if (!Hk.allFinite()) break;
    if (change <= 1e-14 * std::max(1.0, Hk.norm())) {
      converged = true;
      break;
    }
  }
  WCS_REQUIRE(converged && Hk.allFinite(),
              "plant '" << label << "': the discrete Riccati equation has no stabilising solution "
                        "(is (A, B) stabilisable and (A, Q) detectable?)");

  auto gain = [&](const Matrix& P) {
    const Matrix BtP = B.transpose() * P;
    return Matrix((R + BtP * B).ldlt().solve(BtP * A));
  };
  // One Newton-Hewer step: solve the Lyapunov equation of the closed loop for P exactly
  // (vectorised, fine for the small n of a plant), which removes the doubling's rounding drift.
  Matrix K = gain(Hk);
  Matrix P = Hk;
  if (n <= 12) {
    const Matrix Acl = A - B * K;
    const Matrix Qcl = Q + K.transpose() * R * K;
    const Eigen::Index nn = n * n;
    Matrix L = Matrix::Identity(nn, nn);  // I - kron(Acl', Acl') acting on vec(P), column-major
    for (Eigen::Index a = 0; a < n; ++a)
      for (Eigen::Index b = 0; b < n; ++b)
        L.block(b * n, a * n, n, n) -= Acl(a, b) * Acl.transpose();
    Eigen::Map<const Vector> qvec(Qcl.data(), nn);
    const Vector pvec = L.partialPivLu().solve(qvec);
    Matrix Pn = Eigen::Map<const Matrix>(pvec.data(), n, n);
    Pn = 0.5 * (Pn + Pn.transpose());
    if (Pn.allFinite() && (DareRhs(A, B, Q, R, Pn) - Pn).norm() <= (DareRhs(A, B, Q, R, P) - P).norm()) {
      P = Pn;
      K = gain(P);
    }
  }
  sol.P = P;
  sol.K = K;
  const Matrix residual = DareRhs(A, B, Q, R, P) - P;
  // Scaled by the largest term of the equation as well as by P: for a strongly unstable plant
  // A'PA and the correction term are ~||A||^2 ||P|| and cancel, so even the exact P rounded to
  // double leaves a residual of eps ||A'PA||, which can exceed ||P|| by orders of magnitude.
  const double scale = std::max({1.0, P.norm(), (A.transpose() * P * A).norm()});
  sol.residual = residual.norm() / scale;
  sol.closed_loop_spectral_radius = SpectralRadius(A - B * K);
  WCS_REQUIRE(sol.closed_loop_spectral_radius < 1.0,
              "plant '" << label << "': LQR closed loop is not stable (spectral radius "
                        << sol.closed_loop_spectral_radius << "); is (A, B) stabilisable?");
  WCS_REQUIRE(sol.residual < 1e-8, "plant '" << label << "': the Riccati solution is inaccurate (relative residual "
                                            << sol.residual << ")");
  return sol;
}

}  // namespace wcs::plants
