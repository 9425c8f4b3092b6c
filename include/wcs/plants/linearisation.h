#pragma once
// Linearisation of a plant about a point.

#include "wcs/plants/plant.h"

namespace wcs::plants {

/// dx/dt ~= Ac (x - x0) + Bc (u - u0) near (x0, u0): Ac = df/dx (n x n), Bc = df/du (n x q).
struct Linearisation {
  Matrix Ac;
  Matrix Bc;
  bool analytic = false;  ///< true when the plant's own Jacobian was used
};

/// Linearises at (x0, u0): with the plant's analytic Jacobian where it has one, otherwise by
/// central differences with step h_j = eps^(1/3) max(1, |z_j|) in each coordinate z_j of (x, u)
/// (truncation and rounding errors both O(eps^(2/3)), about 4e-11 relative).
Linearisation Linearise(const Plant& plant, const Vector& x0, const Vector& u0);

/// Central differences always, for checking analytic Jacobians.
Linearisation LineariseNumerically(const Plant& plant, const Vector& x0, const Vector& u0);

/// Linearises at the plant's operating point (x*, u*).
inline Linearisation Linearise(const Plant& plant) {
  return Linearise(plant, plant.x_op(), plant.u_op());
}

}  // namespace wcs::plants
