#pragma once
// Two allocation policies of one's own, written against the installed wcs headers only: the
// extension point wcs::policy::AllocationPolicy (wcs/policy/policy.h) and the registry that
// makes them available by name (wcs/rl/policy_registry.h). Shared by compare_policies.cc and
// wcs_with_my_policies.cc.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "wcs/policy/myopic_optimal.h"
#include "wcs/policy/policy.h"
#include "wcs/rl/environment.h"
#include "wcs/rl/policy_registry.h"

namespace my_policies {

using wcs::policy::Matrix;
using wcs::policy::Observation;

/// One at a time, by turns: at step t every episode gives all the power p_max to plant (t mod m)
/// and nothing to the others, whatever is observed.
class OneAtATimePolicy : public wcs::policy::AllocationPolicy {
 public:
  explicit OneAtATimePolicy(const wcs::policy::SystemLayout& layout) : m_(layout.m()), p_max_(layout.p_max) {}
  std::string name() const override { return "one-at-a-time"; }
  using AllocationPolicy::Allocate;
  void Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const override {
    p.setZero();
    p.row(obs.step % m_).setConstant(p_max_);
  }

 private:
  int m_;
  double p_max_;
};

/// All-to-best: all the power p_max to the plant with the largest weight w_i = h_i D_i, with
/// h_i = max(0, h_obs_i) (observation noise may make h_obs negative) and D_i the myopic gain of
/// plant i (wcs::policy::MyopicGain: the expected next stage cost saved by closing loop i now).
/// Ties go to the lowest plant index. When no weight is positive (every h_i D_i = 0, e.g. all
/// states observed at equilibrium or all fading observed <= 0), nothing favours any plant and
/// the power is split equally, p_i = p_max / m, as the built-in policies do. A NaN weight never
/// wins.
class AllToBestPolicy : public wcs::policy::AllocationPolicy {
 public:
  explicit AllToBestPolicy(wcs::policy::MyopicGain gain) : gain_(std::move(gain)) {}
  std::string name() const override { return "all-to-best"; }
  using AllocationPolicy::Allocate;
  void Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const override {
    const int m = gain_.m();
    const double p_max = gain_.layout().p_max;
    std::vector<double> D(static_cast<std::size_t>(m));  // one buffer per call, not per column
    for (Eigen::Index e = 0; e < obs.episodes(); ++e) {
      gain_.Column(obs.x, e, D.data());
      int best = -1;
      double best_w = 0.0;  // only a positive weight wins
      for (int i = 0; i < m; ++i) {
        const double h = obs.h(i, e) > 0.0 ? obs.h(i, e) : 0.0;
        const double w = h * D[static_cast<std::size_t>(i)];
        if (w > best_w) {  // strict: the lowest index keeps a tie; false for NaN
          best_w = w;
          best = i;
        }
      }
      if (best < 0) {
        p.col(e).setConstant(p_max / m);
      } else {
        p.col(e).setZero();
        p(best, e) = p_max;
      }
    }
  }

 private:
  wcs::policy::MyopicGain gain_;
};

/// Registers both policies in wcs::rl::PolicyRegistry::Global() under their names, after the
/// built-in ones. Call once, before anything looks policies up.
inline void RegisterMyPolicies() {
  auto& registry = wcs::rl::PolicyRegistry::Global();
  registry.Register("one-at-a-time", "all power to plant (t mod m) at step t", [](const wcs::rl::System& s) {
    return std::make_unique<OneAtATimePolicy>(s.layout());
  });
  registry.Register("all-to-best", "all power to the plant with the largest h_i D_i (myopic gain)",
                    [](const wcs::rl::System& s) { return std::make_unique<AllToBestPolicy>(wcs::rl::MakeMyopicGain(s)); });
}

}  // namespace my_policies
