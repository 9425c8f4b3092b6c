#include "wcs/policy/deep_set.h"

#include <cmath>

#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::policy {

std::vector<int> DeepSetNetwork::PhiSizes(int feature_dim, const std::vector<int>& hidden) {
  return Mlp::LayerSizes(feature_dim, hidden.back(), hidden);
}

std::vector<int> DeepSetNetwork::RhoSizes(int feature_dim, const std::vector<int>& hidden, bool graph_pool) {
  return Mlp::LayerSizes(feature_dim + hidden.back() * (graph_pool ? 2 : 1), 1, hidden);
}

long long DeepSetNetwork::NumParams(int feature_dim, const std::vector<int>& hidden, bool unused_power_logit,
                                    bool graph_pool) {
  auto count = [](const std::vector<int>& s) {
    long long n = 0;
    for (std::size_t l = 1; l < s.size(); ++l) n += static_cast<long long>(s[l]) * (s[l - 1] + 1);
    return n;
  };
  return count(PhiSizes(feature_dim, hidden)) + count(RhoSizes(feature_dim, hidden, graph_pool)) +
         (unused_power_logit ? hidden.back() + 1 : 0);
}

DeepSetNetwork::DeepSetNetwork(int feature_dim, const std::vector<int>& hidden, bool unused_power_logit,
                               bool graph_pool)
    : phi_(PhiSizes(feature_dim, hidden)),
      rho_(RhoSizes(feature_dim, hidden, graph_pool)),
      omega_(std::vector<int>{hidden.back(), 1}),
      unused_(unused_power_logit),
      graph_(graph_pool) {}

void DeepSetNetwork::set_params(const Eigen::Ref<const Vector>& theta) {
  WCS_CHECK(theta.size() == num_params(), "deep set: expected " << num_params() << " parameters, got " << theta.size());
  phi_.set_params(theta.head(phi_.num_params()));
  rho_.set_params(theta.segment(phi_.num_params(), rho_.num_params()));
  if (unused_) omega_.set_params(theta.tail(omega_.num_params()));
}

Vector DeepSetNetwork::params() const {
  Vector theta(num_params());
  theta.head(phi_.num_params()) = phi_.params();
  theta.segment(phi_.num_params(), rho_.num_params()) = rho_.params();
  if (unused_) theta.tail(omega_.num_params()) = omega_.params();
  return theta;
}

void DeepSetNetwork::set_precision(MlpPrecision precision) {
  phi_.set_precision(precision);
  rho_.set_precision(precision);
  omega_.set_precision(precision);
}

void DeepSetNetwork::Initialize(std::uint64_t seed) {
  MlpInit init;
  init.seed = random::Mix64(seed ^ 0x7068690000000000ULL);  // "phi"
  phi_.Initialize(init);
  init.seed = random::Mix64(seed ^ 0x72686f0000000000ULL);  // "rho"
  init.last_layer_scale = 0.01;
  rho_.Initialize(init);
  init.seed = random::Mix64(seed ^ 0x6f6d656761000000ULL);  // "omega"
  omega_.Initialize(init);
}

void DeepSetNetwork::Forward(const Eigen::Ref<const Matrix>& in, int m, DeepSetWorkspace* ws, Matrix* logits,
                             const Matrix* graph) const {
  const int F = feature_dim(), P = pooled_dim();
  WCS_CHECK(m > 0 && in.rows() == F && in.cols() % m == 0, "deep set: input shape");
  WCS_CHECK(graph_ == (graph != nullptr) && (!graph || (graph->rows() == m && graph->cols() == m)),
            "deep set: the graph pool needs an m x m graph, and only it");
  const Eigen::Index N = in.cols() / m;
  const Matrix& y = phi_.Forward(in, &ws->phi);
  ws->pooled.resize(P, N);
  for (Eigen::Index e = 0; e < N; ++e) ws->pooled.col(e) = y.middleCols(e * m, m).rowwise().sum() / m;
  ws->rho_in.resize(F + P * (graph_ ? 2 : 1), N * m);
  ws->rho_in.topRows(F) = in;
  for (Eigen::Index e = 0; e < N; ++e) ws->rho_in.block(F, e * m, P, m).colwise() = ws->pooled.col(e);
  // n_{e,i} = sum_j W_ij phi_{e,j}: the P x m block of sample e times W'.
  if (graph_)
    for (Eigen::Index e = 0; e < N; ++e) ws->rho_in.block(F + P, e * m, P, m).noalias() = y.middleCols(e * m, m) * graph->transpose();
  const Matrix& z = rho_.Forward(ws->rho_in, &ws->rho);
  logits->resize(m + (unused_ ? 1 : 0), N);
  logits->topRows(m) = Eigen::Map<const Matrix>(z.data(), m, N);
  if (unused_) {
    const Matrix& u = omega_.Forward(ws->pooled, &ws->omega);
    logits->row(m) = u.row(0).array() + std::log(static_cast<double>(m));
  }
}

void DeepSetNetwork::Backward(const Eigen::Ref<const Matrix>& dmu, int m, DeepSetWorkspace* ws,
                              Eigen::Ref<Vector> grad, const Matrix* graph) const {
  WCS_CHECK(graph_ == (graph != nullptr), "deep set: the graph pool needs its graph, and only it");
  WCS_CHECK(grad.size() == num_params(), "deep set: gradient has the wrong size");
  const int F = feature_dim(), P = pooled_dim();
  const Eigen::Index N = dmu.cols();
  WCS_CHECK(dmu.rows() == m + (unused_ ? 1 : 0) && ws->rho_in.cols() == N * m, "deep set: dmu shape");
  const Eigen::Index n_phi = phi_.num_params(), n_rho = rho_.num_params();
  // rho: dL/dz for column e m + i is dmu(i, e).
  const Matrix dz = Eigen::Map<const Matrix>(Matrix(dmu.topRows(m)).data(), 1, N * m);
  rho_.Backward(dz, &ws->rho, grad.segment(n_phi, n_rho), &ws->d_rho_in, /*accumulate=*/true);
  // The pooled input is shared by the m columns of a sample: its gradient is their sum.
  ws->d_pooled.resize(P, N);
  for (Eigen::Index e = 0; e < N; ++e) ws->d_pooled.col(e) = ws->d_rho_in.block(F, e * m, P, m).rowwise().sum();
  if (unused_) {
    omega_.Backward(dmu.row(m), &ws->omega, grad.tail(omega_.num_params()), &ws->d_omega_in, /*accumulate=*/true);
    ws->d_pooled += ws->d_omega_in;
  }
  // g_e = (1/m) sum_i phi_{e,i}: each phi column receives d_pooled / m.
  ws->d_phi.resize(P, N * m);
  for (Eigen::Index e = 0; e < N; ++e) ws->d_phi.middleCols(e * m, m).colwise() = ws->d_pooled.col(e) / m;
  // n = phi W' per sample: dL/dphi += dL/dn W.
  if (graph_)
    for (Eigen::Index e = 0; e < N; ++e) ws->d_phi.middleCols(e * m, m).noalias() += ws->d_rho_in.block(F + P, e * m, P, m) * *graph;
  phi_.Backward(ws->d_phi, &ws->phi, grad.head(n_phi), nullptr, /*accumulate=*/true);
}

}  // namespace wcs::policy
