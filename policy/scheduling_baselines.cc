#include "wcs/policy/scheduling_baselines.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <Eigen/Eigenvalues>

#include "wcs/common/check.h"

namespace wcs::policy {

void TopN(const double* score, int m, int N, int* order, int* chosen) {
  std::iota(order, order + m, 0);
  auto key = [score](int i) { return std::isnan(score[i]) ? -std::numeric_limits<double>::infinity() : score[i]; };
  std::partial_sort(order, order + N, order + m, [&](int a, int b) {
    const double ka = key(a), kb = key(b);
    return ka > kb || (ka == kb && a < b);
  });
  std::copy(order, order + N, chosen);
  std::sort(chosen, chosen + N);
}

RoundRobinPolicy::RoundRobinPolicy(const SystemLayout& layout)
    : m_(layout.m()), n_(layout.max_transmitting()), p_max_(layout.p_max) {
  WCS_CHECK(m_ > 0, "a policy needs at least one plant");
}

void RoundRobinPolicy::Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const {
  WCS_CHECK(p.rows() == m_ && p.cols() == obs.h.cols(), "round-robin: allocation has the wrong shape");
  if (n_ == m_) {
    p.setConstant(p_max_ / m_);
    return;
  }
  p.setZero();
  const long long start = (static_cast<long long>(obs.step) * n_) % m_;
  for (int k = 0; k < n_; ++k) p.row(static_cast<Eigen::Index>((start + k) % m_)).setConstant(p_max_ / n_);
}

LargestFirstPolicy::LargestFirstPolicy(const SystemLayout& layout) : layout_(layout), n_(layout.max_transmitting()) {
  WCS_CHECK(layout.m() > 0, "a policy needs at least one plant");
  for (const PlantSlot& s : layout_.plants) {
    Eigen::SelfAdjointEigenSolver<Matrix> es(s.Q);
    q_sqrt_.push_back(es.operatorSqrt());
  }
}

void LargestFirstPolicy::Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const {
  const Eigen::Ref<const Matrix>& x_obs = obs.x;
  const int m = layout_.m();
  const Eigen::Index N = x_obs.cols();
  WCS_CHECK(x_obs.rows() == layout_.state_dim && p.rows() == m && p.cols() == N && obs.h.cols() == N,
            "largest-x-first: wrong shapes");
  std::vector<double> d(m);
  std::vector<int> order(m), chosen(n_);
  for (Eigen::Index e = 0; e < N; ++e) {
    for (int i = 0; i < m; ++i) {
      const PlantSlot& s = layout_.plants[i];
      d[i] = s.dim == 1 ? std::abs(x_obs(s.offset, e) - s.x_op[0]) * q_sqrt_[i](0, 0)
                        : (q_sqrt_[i] * (x_obs.col(e).segment(s.offset, s.dim) - s.x_op)).norm();
    }
    TopN(d.data(), m, n_, order.data(), chosen.data());
    double total = 0.0;
    for (int c : chosen) total += d[c];
    p.col(e).setZero();
    const bool ok = total > 0.0 && std::isfinite(total);
    for (int c : chosen) p(c, e) = ok ? d[c] * (layout_.p_max / total) : layout_.p_max / n_;
  }
}

MaxWeightPolicy::MaxWeightPolicy(MyopicGain gain) : gain_(std::move(gain)), n_(gain_.layout().max_transmitting()) {
  WCS_CHECK(gain_.m() > 0, "a policy needs at least one plant");
}

void MaxWeightPolicy::Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const {
  const Eigen::Ref<const Matrix>& x_obs = obs.x;
  const Eigen::Ref<const Matrix>& h_obs = obs.h;
  const int m = gain_.m();
  const Eigen::Index N = x_obs.cols();
  WCS_CHECK(x_obs.rows() == gain_.layout().state_dim && h_obs.rows() == m && p.rows() == m && p.cols() == N,
            "max-weight: wrong shapes");
  std::vector<double> h(m), D(m), w(m);
  std::vector<int> order(m), chosen(n_);
  // The chosen plants' fading and gains of every column, then one batched water-filling.
  thread_local std::vector<double> hc, Dc, pc;
  thread_local std::vector<int> picked;
  const std::size_t size = static_cast<std::size_t>(n_) * N;
  if (hc.size() < size) {
    hc.resize(size);
    Dc.resize(size);
    pc.resize(size);
    picked.resize(size);
  }
  for (Eigen::Index e = 0; e < N; ++e) {
    for (int i = 0; i < m; ++i) h[i] = std::max(0.0, h_obs(i, e));
    gain_.Column(x_obs, e, D.data());
    for (int i = 0; i < m; ++i) w[i] = h[i] * D[i];
    TopN(w.data(), m, n_, order.data(), chosen.data());
    for (int k = 0; k < n_; ++k) {
      hc[e * n_ + k] = h[chosen[k]];
      Dc[e * n_ + k] = D[chosen[k]];
      picked[e * n_ + k] = chosen[k];
    }
  }
  MyopicOptimalPolicy::WaterFillColumns(hc.data(), n_, Dc.data(), n_, n_, static_cast<int>(N), gain_.layout().p_max,
                                        pc.data(), n_);
  for (Eigen::Index e = 0; e < N; ++e) {
    p.col(e).setZero();
    for (int k = 0; k < n_; ++k) p(picked[e * n_ + k], e) = pc[e * n_ + k];
  }
}

}  // namespace wcs::policy
