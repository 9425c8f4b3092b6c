#include "policy/myopic_optimal.h"

#include <vector>

#include <algorithm>
#include <cmath>

#ifdef __AVX512F__
#include <immintrin.h>
#endif

#include "common/check.h"

namespace wcs::policy {

MyopicPlant MakeMyopicPlant(const Matrix& A, const Matrix& B, const Matrix& K, const Matrix& Q) {
  const Matrix Acl = A - B * K;
  MyopicPlant mp;
  mp.M = A.transpose() * Q * A - Acl.transpose() * Q * Acl;
  mp.M = 0.5 * (mp.M + mp.M.transpose());
  return mp;
}

MyopicOptimalPolicy::MyopicOptimalPolicy(const SystemLayout& layout, std::vector<MyopicPlant> plants)
    : layout_(layout), plants_(std::move(plants)) {
  WCS_CHECK(static_cast<int>(plants_.size()) == layout_.m(),
            "myopic-optimal: expected " << layout_.m() << " plants, got " << plants_.size());
  for (int i = 0; i < layout_.m(); ++i)
    WCS_CHECK(plants_[i].M.rows() == layout_.plants[i].dim && plants_[i].M.cols() == layout_.plants[i].dim,
              "myopic-optimal: M of plant " << i << " has the wrong size");
}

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
  // Scratch: per plant L_i = ln(h_i D_i) and the candidates' indices; per place j of the order,
  // L, h, the prefix sums and the level. On the stack for up to 64 plants.
  constexpr int kStack = 64, kRankMax = 32;
  constexpr int kArrays = 7;
  double stack[kArrays * kStack];
  int idx_stack[kStack];
  thread_local std::vector<double> heap;
  thread_local std::vector<int> idx_heap;
  double* buf = stack;
  int* idx = idx_stack;
  if (m > kStack) {
    heap.resize(static_cast<std::size_t>(kArrays) * m);
    idx_heap.resize(m);
    buf = heap.data();
    idx = idx_heap.data();
  }
  const int cap = m > kStack ? m : kStack;
  double* log_w = buf;
  double* Ls = buf + cap;      // L in decreasing order
  double* hs = buf + 2 * cap;  // h in that order
  double* S = buf + 3 * cap;   // S_j = sum_{i <= j} (L_i - L_top) / h_i
  double* R = buf + 4 * cap;   // R_j = sum_{i <= j} 1 / h_i
  double* level_of = buf + 5 * cap;
  double* v = buf + 6 * cap;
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
#ifdef __AVX512F__
  if (k <= 16) {
    // The same count, 16 candidates per compare: lanes b with L_b > L_a, or L_b == L_a and b < a.
    alignas(64) double L[16];
    int order[16];
    for (int j = 0; j < k; ++j) L[j] = log_w[idx[j]];
    const unsigned valid = (1u << k) - 1u;
    const __m512d lo = _mm512_maskz_load_pd(static_cast<__mmask8>(valid), L);
    const __m512d hi = _mm512_maskz_load_pd(static_cast<__mmask8>(valid >> 8), L + 8);
    for (int a = 0; a < k; ++a) {
      const __m512d la = _mm512_set1_pd(L[a]);
      const unsigned before = (1u << a) - 1u;
      const unsigned gt = _mm512_mask_cmp_pd_mask(static_cast<__mmask8>(valid), lo, la, _CMP_GT_OQ) |
                          (unsigned{_mm512_mask_cmp_pd_mask(static_cast<__mmask8>(valid >> 8), hi, la, _CMP_GT_OQ)} << 8);
      const unsigned eq = _mm512_mask_cmp_pd_mask(static_cast<__mmask8>(before), lo, la, _CMP_EQ_OQ) |
                          (unsigned{_mm512_mask_cmp_pd_mask(static_cast<__mmask8>(before >> 8), hi, la, _CMP_EQ_OQ)} << 8);
      order[__builtin_popcount(gt | eq)] = idx[a];
    }
    for (int j = 0; j < k; ++j) idx[j] = order[j];
  } else
#endif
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
  for (int j = 0; j < k; ++j) {
    Ls[j] = log_w[idx[j]];
    hs[j] = h[idx[j]];
  }
  // The level if the first j + 1 plants are active, relative to the largest L (finite differences
  // even when the logs are large): level_j = L_top + (S_j - p_max) / R_j. The active set is the
  // first j + 1 where the next plant's L does not exceed level_j (all k if none). The prefix sums
  // run in order; the divisions are independent of each other (no division in a carried chain).
  const double top = Ls[0];
  for (int j = 0; j < k; ++j) S[j] = (Ls[j] - top) / hs[j];  // the terms first, in vector divisions
  for (int j = 0; j < k; ++j) R[j] = 1.0 / hs[j];
  double s = 0.0, r = 0.0;
  for (int j = 0; j < k; ++j) {
    s += S[j];
    r += R[j];
    S[j] = s;
    R[j] = r;
  }
  for (int j = 0; j < k; ++j) level_of[j] = top + (S[j] - p_max) / R[j];
  int active = k;
  for (int j = 0; j + 1 < k; ++j) {
    if (!(Ls[j + 1] > level_of[j])) {  // the next plant gets nothing
      active = j + 1;
      break;
    }
  }
  const double level = level_of[active - 1];
  if (!std::isfinite(level) || !std::isfinite(S[active - 1]) || !std::isfinite(R[active - 1])) {
    WaterFillBisection(h, D, m, p_max, p);
    return;
  }
  for (int j = 0; j < active; ++j) v[j] = std::max(0.0, (Ls[j] - level) / hs[j]);
  double sum = 0.0;
  for (int j = 0; j < active; ++j) sum += v[j];
  if (!(sum > 0) || !std::isfinite(sum)) {
    WaterFillBisection(h, D, m, p_max, p);
    return;
  }
  // Remove rounding so the budget is met exactly (to rounding).
  const double scale = p_max / sum;
  for (int j = 0; j < active; ++j) p[idx[j]] = v[j] * scale;
}

void MyopicOptimalPolicy::Allocate(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs,
                                   Eigen::Ref<Matrix> p) const {
  const int m = layout_.m();
  const Eigen::Index N = x_obs.cols();
  WCS_CHECK(x_obs.rows() == layout_.state_dim && h_obs.rows() == m && p.rows() == m && p.cols() == N,
            "myopic-optimal: wrong shapes");
  constexpr int kStackPlants = 64;
  double hbuf[kStackPlants], dbuf[kStackPlants], pbuf[kStackPlants];
  std::vector<double> hv, dv, pv;  // only for systems larger than the stack buffers
  double* hh = hbuf;
  double* dd = dbuf;
  double* pp = pbuf;
  if (m > kStackPlants) {
    hv.resize(m);
    dv.resize(m);
    pv.resize(m);
    hh = hv.data();
    dd = dv.data();
    pp = pv.data();
  }
  for (Eigen::Index e = 0; e < N; ++e) {
    for (int i = 0; i < m; ++i) {
      const PlantSlot& s = layout_.plants[i];
      hh[i] = std::max(0.0, h_obs(i, e));
      if (s.dim == 1) {
        const double d = x_obs(s.offset, e) - s.x_op[0];
        dd[i] = plants_[i].M(0, 0) * d * d;
      } else {
        const auto d = x_obs.col(e).segment(s.offset, s.dim) - s.x_op;
        dd[i] = d.dot(plants_[i].M * d);
      }
    }
    WaterFill(hh, dd, m, layout_.p_max, pp);
    for (int i = 0; i < m; ++i) p(i, e) = pp[i];
  }
}

}  // namespace wcs::policy
