#pragma once
// The shared wireless medium: fading, packet success and observation noise at the access point.

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace wcs::channel {

/// Packet success probability q(h, p) = 1 - exp(-h p) (the paper's law), for h, p >= 0.
/// Computed as -expm1(-h p) to keep accuracy at small h p. Negative products give 0.
inline double SuccessProbability(double h, double p) {
  const double hp = h * p;
  return hp > 0.0 ? -std::expm1(-hp) : 0.0;
}

/// One packet outcome from a unit-exponential draw e1 ~ Exp(1): it arrives iff e1 < h p, an
/// event of probability 1 - exp(-h p) = SuccessProbability(h, p). Comparing with an exponential
/// avoids a uniform draw plus expm1 per packet; for a fixed draw more power never loses a packet
/// that less power delivered (the coupling common random numbers rely on).
inline bool PacketArrives(double h, double p, double e1) {
  const double hp = h * p;
  return (hp > 0.0) & (e1 < hp);  // no branch: the outcome is a coin flip, a branch mispredicts
}

/// Channel description for m plants.
struct ChannelSpec {
  std::vector<double> fading_rate;      ///< lambda_i > 0: h_i ~ Exp(lambda_i), mean 1/lambda_i
  double observation_state_variance = 0.0;   ///< variance of x_obs - x (per state entry)
  double observation_fading_variance = 0.0;  ///< variance of h_obs - h

  /// Throws wcs::InputError naming the field when a value is out of range.
  void Validate() const;
};

/// Expected success probability over Exp(lambda) fading at power p: E[1 - e^{-hp}] = p/(lambda+p).
inline double MeanSuccessProbability(double lambda, double p) { return p / (lambda + p); }

}  // namespace wcs::channel
