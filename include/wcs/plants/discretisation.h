#pragma once
// Zero-order-hold discretisation of linear continuous-time dynamics.

#include "wcs/plants/cvode_integrator.h"
#include "wcs/plants/plant.h"

namespace wcs::plants {

/// The exact sampled-data model of dx/dt = Ac x + Bc u with u held over each period:
///   x_{k+1} = A x_k + B u_k,   A = e^{Ac Ts},   B = (integral_0^Ts e^{Ac s} ds) Bc.
/// A is n x n, B is n x q, Ts in seconds.
struct Discretisation {
  Matrix A;
  Matrix B;
  double Ts = 0.0;
};

/// Tolerances used for discretisation: far tighter than for trajectories, since (A, B) are
/// computed once and reused for every step.
IntegratorOptions DiscretisationIntegratorOptions();

/// Discretises by integrating the augmented system d/dt [x; u] = [[Ac, Bc], [0, 0]] [x; u] with
/// CVODE over one period from each unit initial condition: column j of the result is
/// e^{M Ts} e_j, whose top block gives the j-th column of [A B]. `label` names the plant in
/// errors.
Discretisation DiscretiseZoh(const Matrix& Ac, const Matrix& Bc, double Ts,
                             const std::string& label = "plant",
                             IntegratorOptions options = DiscretisationIntegratorOptions());

}  // namespace wcs::plants
