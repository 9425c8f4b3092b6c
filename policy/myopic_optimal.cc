#include "wcs/policy/myopic_optimal.h"

#include <vector>

#include <algorithm>
#include <cmath>

#include "wcs/common/check.h"
#include "wcs/common/simd.h"
#include "policy/water_fill_targets.h"

namespace wcs::policy {

MyopicPlant MakeMyopicPlant(const Matrix& A, const Matrix& B, const Matrix& K, const Matrix& Q) {
  const Matrix Acl = A - B * K;
  MyopicPlant mp;
  mp.M = A.transpose() * Q * A - Acl.transpose() * Q * Acl;
  mp.M = 0.5 * (mp.M + mp.M.transpose());
  return mp;
}

MyopicGain::MyopicGain(const SystemLayout& layout, std::vector<MyopicPlant> plants)
    : layout_(layout), plants_(std::move(plants)) {
  WCS_CHECK(static_cast<int>(plants_.size()) == layout_.m(),
            "myopic gain: expected " << layout_.m() << " plants, got " << plants_.size());
  for (int i = 0; i < layout_.m(); ++i)
    WCS_CHECK(plants_[i].M.rows() == layout_.plants[i].dim && plants_[i].M.cols() == layout_.plants[i].dim,
              "myopic gain: M of plant " << i << " has the wrong size");
}

void MyopicGain::Column(const Eigen::Ref<const Matrix>& x_obs, Eigen::Index e, double* d) const {
  for (int i = 0; i < layout_.m(); ++i) {
    const PlantSlot& s = layout_.plants[i];
    if (s.dim == 1) {
      const double x = x_obs(s.offset, e) - s.x_op[0];
      d[i] = plants_[i].M(0, 0) * x * x;
    } else {
      const auto x = x_obs.col(e).segment(s.offset, s.dim) - s.x_op;
      d[i] = x.dot(plants_[i].M * x);
    }
  }
}

void MyopicGain::Compute(const Eigen::Ref<const Matrix>& x_obs, Eigen::Ref<Matrix> D) const {
  WCS_CHECK(x_obs.rows() == layout_.state_dim && D.rows() == layout_.m() && D.cols() == x_obs.cols(),
            "myopic gain: expected x_obs " << layout_.state_dim << " x N and D " << layout_.m() << " x N, got "
                                           << x_obs.rows() << " x " << x_obs.cols() << " and " << D.rows() << " x "
                                           << D.cols());
  std::vector<double> d(layout_.m());
  for (Eigen::Index e = 0; e < x_obs.cols(); ++e) {
    Column(x_obs, e, d.data());
    for (int i = 0; i < layout_.m(); ++i) D(i, e) = d[i];
  }
}

MyopicOptimalPolicy::MyopicOptimalPolicy(MyopicGain gain) : gain_(std::move(gain)) {}

void MyopicOptimalPolicy::WaterFillBisection(const double* h, const double* D, int m, double p_max, double* p) {
  // Active plants have w_i = h_i D_i > 0; for level nu the power is ln(w_i / nu) / h_i where
  // w_i > nu. S(nu) = sum of those is continuous and strictly decreasing from +inf (nu -> 0) to
  // 0 (nu = max w), so S(nu) = p_max has one root, bracketed in log space.
  double wmax = 0.0;
  for (int i = 0; i < m; ++i) {
    const double w = (h[i] > 0 && D[i] > 0) ? h[i] * D[i] : 0.0;
    wmax = std::max(wmax, w);
  }
  if (!(wmax > 0) || !std::isfinite(wmax)) {
    for (int i = 0; i < m; ++i) p[i] = p_max / m;
    return;
  }
  // log(h_i D_i) once per instant, not once per bisection step (the bisection's logarithms were
  // 90% of the evaluation's time; same values, so the same result to the bit).
  constexpr int kStack = 64;
  double log_w_stack[kStack];
  std::vector<double> log_w_heap(m > kStack ? m : 0);
  double* log_w = m > kStack ? log_w_heap.data() : log_w_stack;
  for (int i = 0; i < m; ++i) log_w[i] = (h[i] > 0 && D[i] > 0) ? std::log(h[i] * D[i]) : 0.0;
  auto total = [&](double log_nu) {
    double s = 0.0;
    for (int i = 0; i < m; ++i) {
      if (h[i] > 0 && D[i] > 0) {
        const double gap = log_w[i] - log_nu;
        if (gap > 0) s += gap / h[i];
      }
    }
    return s;
  };
  // Upper end: nu = wmax gives S = 0. Lower end: shrink until S >= p_max.
  double hi = std::log(wmax), lo = hi - 1.0;
  while (total(lo) < p_max) lo -= 2.0 * (hi - lo);
  for (int it = 0; it < 200 && hi - lo > 1e-15 * std::max(1.0, std::abs(hi)); ++it) {
    const double mid = 0.5 * (lo + hi);
    (total(mid) > p_max ? lo : hi) = mid;
  }
  const double log_nu = 0.5 * (lo + hi);
  double s = 0.0;
  for (int i = 0; i < m; ++i) {
    double v = 0.0;
    if (h[i] > 0 && D[i] > 0) v = std::max(0.0, (log_w[i] - log_nu) / h[i]);
    p[i] = v;
    s += v;
  }
  // Remove the bisection's last rounding so the budget is met exactly (to rounding).
  if (s > 0) for (int i = 0; i < m; ++i) p[i] *= p_max / s;
}

void MyopicOptimalPolicy::WaterFill(const double* h, const double* D, int m, double p_max, double* p) {
  constexpr int kStack = 64, kRankMax = 32;
  int idx_stack[kStack];
  double log_w_stack[kStack];
  thread_local std::vector<int> idx_heap;
  thread_local std::vector<double> log_w_heap;
  if (m > kStack) {
    idx_heap.resize(m);
    log_w_heap.resize(m);
  }
  int* idx = m > kStack ? idx_heap.data() : idx_stack;
  double* log_w = m > kStack ? log_w_heap.data() : log_w_stack;
  int k = 0;  // candidates: h_i > 0 and D_i > 0
  for (int i = 0; i < m; ++i) {
    p[i] = 0.0;
    if (h[i] > 0 && D[i] > 0) {
      log_w[i] = std::log(h[i] * D[i]);
      idx[k++] = i;
    }
  }
  if (k == 0) {
    for (int i = 0; i < m; ++i) p[i] = p_max / m;
    return;
  }
  // Decreasing L; ties by index so the order (and the result) is deterministic. For small k each
  // candidate's place is counted without branches (the data are random, so a sort's branches
  // mispredict); it is the same order: idx[] is increasing, so "ties by index" is "by position".
  if (k <= kRankMax) {
    double L[kRankMax];
    int order[kRankMax];
    for (int j = 0; j < k; ++j) L[j] = log_w[idx[j]];
    for (int a = 0; a < k; ++a) {
      int rank = 0;
      for (int b = 0; b < k; ++b) rank += (L[b] > L[a]) | ((L[b] == L[a]) & (b < a));
      order[rank] = idx[a];
    }
    for (int j = 0; j < k; ++j) idx[j] = order[j];
  } else {
    std::sort(idx, idx + k, [&](int a, int b) { return log_w[a] > log_w[b] || (log_w[a] == log_w[b] && a < b); });
  }
  // Levels relative to the largest L (finite differences even when the logs are large):
  // level_j = L_top + (sum (L_i - L_top) / h_i - p_max) / sum 1 / h_i over the first j.
  const double top = log_w[idx[0]];
  double s = 0.0, r = 0.0, level = 0.0;
  int active = 0;
  for (int j = 0; j < k; ++j) {
    const int i = idx[j];
    s += (log_w[i] - top) / h[i];
    r += 1.0 / h[i];
    level = top + (s - p_max) / r;
    active = j + 1;
    if (j + 1 < k && !(log_w[idx[j + 1]] > level)) break;  // the next plant gets nothing
  }
  if (!std::isfinite(level) || !std::isfinite(s) || !std::isfinite(r)) {
    WaterFillBisection(h, D, m, p_max, p);
    return;
  }
  double sum = 0.0;
  for (int j = 0; j < active; ++j) {
    const int i = idx[j];
    p[i] = std::max(0.0, (log_w[i] - level) / h[i]);
    sum += p[i];
  }
  if (!(sum > 0) || !std::isfinite(sum)) {
    WaterFillBisection(h, D, m, p_max, p);
    return;
  }
  // Remove rounding so the budget is met exactly (to rounding).
  const double scale = p_max / sum;
  for (int j = 0; j < active; ++j) p[idx[j]] *= scale;
}

void MyopicOptimalPolicy::WaterFillColumns(const double* h, std::ptrdiff_t ldh, const double* D, std::ptrdiff_t ldd,
                                           int m, int n, double p_max, double* p, std::ptrdiff_t ldp) {
#if WCS_SIMD_KERNELS
  const simd::Target target = m <= water_fill::kMaxPlants ? simd::Active() : simd::Target::kScalar;
  if (target != simd::Target::kScalar) {
    constexpr int kBlock = 256;  // columns per kernel call (the redo list lives on the stack)
    int redo[kBlock];
    for (int e0 = 0; e0 < n; e0 += kBlock) {
      const int cols = n - e0 < kBlock ? n - e0 : kBlock;
      const double* hb = h + e0 * ldh;
      const double* db = D + e0 * ldd;
      double* pb = p + e0 * ldp;
      const int again = target == simd::Target::kAvx512
                            ? water_fill::avx512::WaterFillColumns(hb, ldh, db, ldd, m, cols, p_max, pb, ldp, redo)
                            : water_fill::avx2::WaterFillColumns(hb, ldh, db, ldd, m, cols, p_max, pb, ldp, redo);
      for (int j = 0; j < again; ++j) {
        const std::ptrdiff_t e = redo[j];
        WaterFill(hb + e * ldh, db + e * ldd, m, p_max, pb + e * ldp);
      }
    }
    return;
  }
#endif
  for (int e = 0; e < n; ++e) WaterFill(h + e * ldh, D + e * ldd, m, p_max, p + e * ldp);
}

void MyopicOptimalPolicy::Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const {
  const Eigen::Ref<const Matrix>& x_obs = obs.x;
  const Eigen::Ref<const Matrix>& h_obs = obs.h;
  const int m = gain_.m();
  const Eigen::Index N = x_obs.cols();
  WCS_CHECK(x_obs.rows() == gain_.layout().state_dim && h_obs.rows() == m && p.rows() == m && p.cols() == N,
            "myopic-optimal: wrong shapes");
  // D of every column, then the water-filling of all columns at once. The observed fading goes
  // in unclamped: WaterFill uses h_i only where h_i > 0, so clamping at 0 changes nothing.
  thread_local std::vector<double> gains;
  if (gains.size() < static_cast<std::size_t>(m) * N) gains.resize(static_cast<std::size_t>(m) * N);
  for (Eigen::Index e = 0; e < N; ++e) gain_.Column(x_obs, e, gains.data() + e * m);
  WaterFillColumns(h_obs.data(), h_obs.outerStride(), gains.data(), m, m, static_cast<int>(N), gain_.layout().p_max,
                   p.data(), p.outerStride());
}

}  // namespace wcs::policy
