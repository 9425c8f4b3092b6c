#pragma once
// The model-based myopic-optimal allocation: a baseline beyond the paper that knows the plants.

#include <cstddef>
#include <vector>

#include "wcs/policy/policy.h"

namespace wcs::policy {

/// What the myopic allocation knows of plant i: its discretised dynamics and controller, through
/// the one matrix it needs,
///   M_i = A' Q A - (A - B K)' Q (A - B K)   (n_i x n_i),
/// so that D_i(x) = d' M_i d, d = x_obs - x*, is the expected next stage cost with the loop open
/// minus with the loop closed (the process-noise terms cancel).
struct MyopicPlant {
  Matrix M;
};

/// Builds M from (A, B, K, Q) of the discretised plant.
MyopicPlant MakeMyopicPlant(const Matrix& A, const Matrix& B, const Matrix& K, const Matrix& Q);

/// The myopic gain of every plant, D_i(x_obs) = d' M_i d with d = x_obs,i - x*_i: what closing
/// loop i now saves in expected next stage cost. A building block for allocation rules of one's
/// own (a max-weight rule gives all power to the plant with the largest h_i D_i);
/// rl::MakeMyopicGain builds it from a System.
class MyopicGain {
 public:
  MyopicGain(const SystemLayout& layout, std::vector<MyopicPlant> plants);
  /// D (m x N) for the observed states x_obs (state_dim x N): D(i, e) = D_i(column e).
  void Compute(const Eigen::Ref<const Matrix>& x_obs, Eigen::Ref<Matrix> D) const;
  /// D_i(column e of x_obs) into d[0..m).
  void Column(const Eigen::Ref<const Matrix>& x_obs, Eigen::Index e, double* d) const;
  const SystemLayout& layout() const { return layout_; }
  int m() const { return layout_.m(); }

 private:
  SystemLayout layout_;
  std::vector<MyopicPlant> plants_;
};

/// Maximises the one-step expected cost reduction sum_i q(h_i, p_i) D_i subject to sum p = p_max,
/// p >= 0, with q(h, p) = 1 - exp(-h p) and h the observed fading clamped at 0. The objective is
/// concave; its KKT conditions give water-filling,
///   p_i = max(0, ln(h_i D_i / nu) / h_i),
/// with the level nu > 0 such that the powers sum to p_max. With L_i = ln(h_i D_i) sorted in
/// decreasing order, the first k plants are active and ln nu = (sum_{j<=k} L_j / h_j - p_max) /
/// sum_{j<=k} 1 / h_j for the largest k whose L_k exceeds that level: a sort and one pass
/// (O(m log m)). Plants with h_i D_i <= 0 get nothing; when no plant gains anything the power
/// is split equally.
class MyopicOptimalPolicy : public AllocationPolicy {
 public:
  explicit MyopicOptimalPolicy(MyopicGain gain);
  std::string name() const override { return "myopic-optimal"; }
  using AllocationPolicy::Allocate;
  void Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const override;

  const MyopicGain& gain() const { return gain_; }

  /// The water-filling solution for one instant: gains g_i = D_i (>= 0 used), fading h_i.
  /// Writes p (m entries). Exposed for tests.
  static void WaterFill(const double* h, const double* D, int m, double p_max, double* p);

  /// WaterFill of every column of the m x n blocks h and D (column-major, column strides ldh and
  /// ldd) into p (m x n, stride ldp), bit for bit the same as WaterFill column by column. With
  /// m <= 32 on the avx2 and avx512 targets (wcs/common/simd.h) the columns run side by side in
  /// the vector lanes (policy/water_fill_kernels.cc): the libm logarithms one at a time, the
  /// ranking, the level search and the powers in vectors; a column whose closed form meets a
  /// non-finite intermediate is redone by WaterFill (its bisection). Otherwise WaterFill per column.
  static void WaterFillColumns(const double* h, std::ptrdiff_t ldh, const double* D, std::ptrdiff_t ldd, int m, int n,
                               double p_max, double* p, std::ptrdiff_t ldp);

  /// The same solution with the level found by bisection on log nu to 1e-15 (the previous
  /// method): kept as an independent reference for tests and as the fallback when the closed
  /// form meets a non-finite intermediate (fading so small that 1 / h overflows).
  static void WaterFillBisection(const double* h, const double* D, int m, double p_max, double* p);

 private:
  MyopicGain gain_;
};

}  // namespace wcs::policy
