#pragma once
// The water-filling head: Gaussian logits, mapped to a power allocation by water-filling with
// the logits as log gains.

#include <Eigen/Dense>

#include "wcs/policy/policy.h"

namespace wcs::policy {

/// The allocation of the water-filling head (LearnedPolicyConfig::head = PolicyHead::kWaterFill):
/// for each column n, with gains g_i = exp(a_i - max_j a_j) of the logits a = logits.col(n) and
/// the observed fading h = h.col(n) (clamped at 0),
///   p = argmax_p  sum_i g_i (1 - exp(-h_i p_i))   subject to  sum_i p_i = p_max,  p >= 0,
/// solved by MyopicOptimalPolicy::WaterFillColumns:
///   p_i = max(0, (a_i + ln h_i - ln nu) / h_i),  nu such that the powers sum to p_max.
/// The logits play the part of ln D_i, the model-based rule's value of closing loop i
/// (myopic_optimal.h), but are learned from the observations: the head knows the shape of the
/// channel's success curve, 1 - exp(-h p), not the plants. A common shift of a column's logits
/// leaves its allocation unchanged, as with the softmax. Where no plant has h_i > 0 the power is
/// split equally. logits and h are m x N, p is m x N.
/// Throws wcs::NumericalError "water-fill: column n of the logits is not finite" for NaN or inf.
void WaterFillPower(const Eigen::Ref<const Matrix>& logits, const Eigen::Ref<const Matrix>& h, double p_max,
                    Eigen::Ref<Matrix> p);

}  // namespace wcs::policy
