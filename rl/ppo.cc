#include "wcs/rl/ppo.h"

#include <algorithm>
#include <cmath>

#include "wcs/common/check.h"

namespace wcs::rl {

double PpoSurrogate(const policy::LearnedPolicy& policy, const Eigen::Ref<const Matrix>& x_obs,
                    const Eigen::Ref<const Matrix>& h_obs, const Eigen::Ref<const Matrix>& a,
                    const Eigen::Ref<const Matrix>& mu_old, double sigma, const Eigen::Ref<const Vector>& w,
                    double clip, policy::LearnedPolicyWorkspace* ws, Eigen::Ref<Vector>* grad, int* clipped) {
  const policy::GaussianSoftmaxHead& head = policy.head();
  const Eigen::Index S = x_obs.cols();
  const int k = policy.k();
  WCS_CHECK(a.rows() == k && a.cols() == S && mu_old.rows() == k && mu_old.cols() == S && w.size() == S,
            "PpoSurrogate: shapes");
  const Matrix& mu = policy.Logits(x_obs, h_obs, ws);
  const Matrix log_std = Matrix::Constant(k, 1, std::log(sigma));
  Vector lp_new(S), lp_old(S);
  head.LogProb(a, mu, log_std, lp_new);
  head.LogProb(a, mu_old, log_std, lp_old);
  Vector gw(S);
  double loss = 0.0;
  int cut = 0;
  for (Eigen::Index j = 0; j < S; ++j) {
    const double r = std::exp(lp_new[j] - lp_old[j]);
    const double rc = std::min(std::max(r, 1.0 - clip), 1.0 + clip);
    loss += std::max(r * w[j], rc * w[j]);
    const bool flat = (w[j] > 0 && r < 1.0 - clip) || (w[j] < 0 && r > 1.0 + clip);
    cut += flat ? 1 : 0;
    gw[j] = flat ? 0.0 : w[j] * r;
  }
  if (clipped) *clipped = cut;
  if (grad) {
    Matrix dmu(k, S), dls(k, 1);
    head.LogProbGradient(a, mu, log_std, gw, dmu, dls);
    policy.BackwardLogits(dmu, ws, *grad);
  }
  return loss;
}

}  // namespace wcs::rl
