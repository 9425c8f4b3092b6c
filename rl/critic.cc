#include "wcs/rl/critic.h"

#include <algorithm>
#include <cmath>

#include "wcs/common/check.h"

namespace wcs::rl {

const char* ToString(Algorithm a) {
  switch (a) {
    case Algorithm::kReinforce: return "reinforce";
    case Algorithm::kActorCritic: return "actor-critic";
    case Algorithm::kPpo: return "ppo";
  }
  return "?";
}

void ActorCriticOptions::Validate() const {
  WCS_REQUIRE(gae_lambda >= 0 && gae_lambda <= 1, "learner.gae_lambda must be in [0, 1], got " << gae_lambda);
  WCS_REQUIRE(!critic_hidden.empty() && critic_hidden.size() <= 16,
              "learner.critic_hidden: expected 1 to 16 hidden layers, got " << critic_hidden.size());
  for (int h : critic_hidden)
    WCS_REQUIRE(h > 0 && h <= 4096, "learner.critic_hidden: layer sizes must be in [1, 4096], got " << h);
  WCS_REQUIRE(critic_learning_rate > 0 && std::isfinite(critic_learning_rate),
              "learner.critic_learning_rate must be > 0, got " << critic_learning_rate);
  WCS_REQUIRE(critic_epochs >= 0, "learner.critic_epochs must be >= 0, got " << critic_epochs);
  WCS_REQUIRE(critic_minibatches >= 1, "learner.critic_minibatches must be >= 1, got " << critic_minibatches);
  WCS_REQUIRE(ppo_epochs >= 1, "learner.ppo_epochs must be >= 1, got " << ppo_epochs);
  WCS_REQUIRE(ppo_minibatches >= 1, "learner.ppo_minibatches must be >= 1, got " << ppo_minibatches);
  WCS_REQUIRE(ppo_clip > 0 && std::isfinite(ppo_clip), "learner.ppo_clip must be > 0, got " << ppo_clip);
}

void Gae(const Eigen::Ref<const Matrix>& u, const Eigen::Ref<const Matrix>& V, double gamma, double lambda,
         Matrix* A) {
  WCS_CHECK(u.rows() == V.rows() && u.cols() == V.cols(), "Gae: u and V must have the same shape");
  const Eigen::Index N = u.rows(), T = u.cols();
  A->resize(N, T);
  for (Eigen::Index e = 0; e < N; ++e) {
    double next_a = 0.0, next_v = 0.0;
    for (Eigen::Index t = T - 1; t >= 0; --t) {
      const double delta = u(e, t) + gamma * next_v - V(e, t);
      next_a = delta + gamma * lambda * next_a;
      (*A)(e, t) = next_a;
      next_v = V(e, t);
    }
  }
}

Critic::Critic(const policy::SystemLayout& layout, int horizon, const std::vector<int>& hidden)
    : layout_(layout),
      horizon_(std::max(1, horizon)),
      net_(policy::Mlp::LayerSizes(layout.state_dim + layout.m() + 2, 1, hidden)) {
  offset_ = Vector::Zero(feature_dim());
  scale_ = Vector::Ones(feature_dim());
}

void Critic::Initialize(std::uint64_t seed) {
  policy::MlpInit init;
  init.seed = seed;
  init.last_layer_scale = 0.01;
  net_.Initialize(init);
}

void Critic::Features(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs, int t,
                      Eigen::Ref<Matrix> f) const {
  const int n = layout_.state_dim, m = layout_.m();
  WCS_CHECK(x_obs.rows() == n && h_obs.rows() == m && f.rows() == feature_dim() && f.cols() == x_obs.cols(),
            "Critic::Features: shapes");
  const double to_go = static_cast<double>(horizon_ - t) / horizon_;
  for (Eigen::Index e = 0; e < x_obs.cols(); ++e) {
    auto col = f.col(e);
    const double s = std::max(x_obs.col(e).norm(), 1e-12);
    for (const policy::PlantSlot& p : layout_.plants)
      for (int j = 0; j < p.dim; ++j) {
        const double v = x_obs(p.offset + j, e) / s;
        col[p.offset + j] = p.dim == 1 ? std::abs(v) : v;
      }
    col[n] = std::log(s);
    col.segment(n + 1, m) = h_obs.col(e);
    col[n + 1 + m] = to_go;
    if (!col.allFinite()) col.setZero();  // a diverged episode (weight 0 downstream)
  }
}

void Critic::Fit(const Eigen::Ref<const Matrix>& f, const Eigen::Ref<const Vector>& y, const Eigen::Ref<const Vector>& w) {
  const int d = feature_dim();
  double n = 0.0, ym = 0.0;
  Vector mean = Vector::Zero(d);
  for (Eigen::Index c = 0; c < f.cols(); ++c) {
    if (w[c] == 0.0) continue;
    n += 1.0;
    mean += f.col(c);
    ym += y[c];
  }
  WCS_REQUIRE(n > 1, "critic: fewer than two samples of finite episodes in the first batch");
  mean /= n;
  ym /= n;
  Vector var = Vector::Zero(d);
  double yv = 0.0;
  for (Eigen::Index c = 0; c < f.cols(); ++c) {
    if (w[c] == 0.0) continue;
    var += (f.col(c) - mean).array().square().matrix();
    yv += (y[c] - ym) * (y[c] - ym);
  }
  offset_ = mean;
  scale_ = (var / (n - 1)).array().sqrt().max(1e-6).matrix();
  target_offset_ = ym;
  target_scale_ = std::max(std::sqrt(yv / (n - 1)), 1e-6);
  fitted_ = true;
}

void Critic::set_normalisation(Vector offset, Vector scale, double target_offset, double target_scale) {
  WCS_REQUIRE(offset.size() == feature_dim() && scale.size() == feature_dim(),
              "critic normalisation: expected " << feature_dim() << " features, got " << offset.size() << " and "
                                                << scale.size());
  WCS_REQUIRE(offset.allFinite() && scale.allFinite() && (scale.array() > 0).all() && std::isfinite(target_offset) &&
                  std::isfinite(target_scale) && target_scale > 0,
              "critic normalisation: expected finite offsets and finite scales > 0");
  offset_ = std::move(offset);
  scale_ = std::move(scale);
  target_offset_ = target_offset;
  target_scale_ = target_scale;
  fitted_ = true;
}

void Critic::Values(const Eigen::Ref<const Matrix>& f, policy::MlpWorkspace* ws, Eigen::Ref<Vector> v) const {
  const Matrix in = (f.colwise() - offset_).array().colwise() / scale_.array();
  const Matrix& out = net_.Forward(in, ws);
  v = (target_offset_ + target_scale_ * out.row(0).array()).matrix().transpose();
}

double Critic::Loss(const Eigen::Ref<const Matrix>& f, const Eigen::Ref<const Vector>& y, const Eigen::Ref<const Vector>& w,
                    policy::MlpWorkspace* ws, Eigen::VectorXd* grad) const {
  const Matrix in = (f.colwise() - offset_).array().colwise() / scale_.array();
  const Matrix& out = net_.Forward(in, ws);
  Matrix dy(1, f.cols());
  double loss = 0.0;
  for (Eigen::Index c = 0; c < f.cols(); ++c) {
    const double r = w[c] == 0.0 ? 0.0 : out(0, c) - (y[c] - target_offset_) / target_scale_;
    loss += 0.5 * w[c] * r * r;
    dy(0, c) = w[c] * r;
  }
  if (grad) net_.Backward(dy, ws, *grad, nullptr, /*accumulate=*/true);
  return loss;
}

}  // namespace wcs::rl
