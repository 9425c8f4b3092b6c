#pragma once
// Counter-based random streams: every draw is a pure function of (seed, purpose, episode, step,
// index within the step), so results do not depend on thread count or evaluation order, and
// different policies can be given the same draws (common random numbers).

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "channel/ziggurat_tables.h"

namespace wcs::channel {

/// What a stream is for. Each purpose gets independent numbers; the values are part of the
/// reproducibility contract (changing them changes every result), so never renumber.
enum class Purpose : std::uint32_t {
  kInitialState = 1,
  kProcessNoise = 2,
  kFading = 3,
  kPacket = 4,
  kObserveState = 5,
  kObserveFading = 6,
  kPolicy = 7,      ///< exploration noise of a stochastic policy
  kTraining = 8,    ///< anything else the learner draws (initial-state scales, shuffles)
  kTest = 9,        ///< reserved for test code
};

/// SplitMix64 finaliser (Steele, Lea and Flood, 2014): a bijective 64-bit mixer.
inline std::uint64_t Mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// A short stream of draws for one (seed, purpose, episode, step). Cheap to construct (four
/// mixes); generates with SplitMix64 from a key hashed from all four coordinates. Every draw
/// consumes whole 64-bit words and keeps no state besides the counter.
/// The part of a stream's key that does not depend on the step (three of its four mixes), for
/// loops over steps: RandomStream(EpisodeKey(seed, purpose, episode), step) is the same stream
/// as RandomStream(seed, purpose, episode, step).
struct EpisodeKey {
  EpisodeKey() = default;
  EpisodeKey(std::uint64_t seed, Purpose purpose, std::uint64_t episode)
      : value(Mix64(Mix64(Mix64(seed) ^ static_cast<std::uint64_t>(purpose)) ^ episode)) {}
  std::uint64_t value = 0;
};

class RandomStream {
 public:
  RandomStream(std::uint64_t seed, Purpose purpose, std::uint64_t episode, std::uint64_t step)
      : RandomStream(EpisodeKey(seed, purpose, episode), step) {}
  RandomStream(EpisodeKey key, std::uint64_t step) : state_(Mix64(key.value ^ step)) {}

  /// Next 64 random bits.
  std::uint64_t NextU64() {
    state_ += 0x9e3779b97f4a7c15ULL;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

  /// Uniform on the open interval (0, 1), 53 random bits.
  double Uniform() { return (static_cast<double>(NextU64() >> 11) + 0.5) * 0x1.0p-53; }

  /// Standard normal by the 256-layer ziggurat (Marsaglia and Tsang, 2000; the ZIGNOR layout of
  /// Doornik, 2005): one 64-bit draw gives the layer (low 8 bits) and a signed uniform (high 53
  /// bits, disjoint from the layer bits); about 98.8% of draws return after one multiply and one
  /// compare. The wedges use exp, the tail beyond R Marsaglia's method (two logs): both rare.
  /// Tables are fixed constants (channel/ziggurat_tables.h), so the numbers do not depend on
  /// the platform's libm.
  double Normal() { return NormalFrom(NextU64()); }

  /// Unit exponential (mean 1) by the 256-layer ziggurat; the tail beyond R is R + Exp(1) by
  /// memorylessness.
  double Exponential() { return ExponentialFrom(NextU64()); }

  /// Exponential with the given rate (mean 1 / rate).
  double Exponential(double rate) { return Exponential() / rate; }

  /// out[0..n) = n successive Normal() calls (the same numbers, the stream left where those calls
  /// leave it): the form hot loops use, so that a vectorised generator can replace it in one place.
  void Normals(double* out, int n);
  /// out[0..n) = n successive Exponential() calls, in the same way.
  void Exponentials(double* out, int n);

 private:
  // The rest of a Normal() whose first 64-bit draw was `bits` (the ziggurat's loop).
  double NormalFrom(std::uint64_t bits) {
    using namespace ziggurat;
    for (;;) {
      const int i = static_cast<int>(bits & 0xff);
      const double u = (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-52 - 1.0;  // (-1, 1), symmetric
      const double x = u * kNormalX[i];
      if (std::abs(x) < kNormalX[i + 1]) return x;
      if (i == 0) return NormalTail(u < 0);
      if (kNormalF[i + 1] + (kNormalF[i] - kNormalF[i + 1]) * Uniform() < std::exp(-0.5 * x * x)) return x;
      bits = NextU64();
    }
  }

  double ExponentialFrom(std::uint64_t bits) {
    using namespace ziggurat;
    for (;;) {
      const int i = static_cast<int>(bits & 0xff);
      const double u = (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53;  // (0, 1)
      const double x = u * kExpX[i];
      if (x < kExpX[i + 1]) return x;
      if (i == 0) return kExpR - std::log(Uniform());
      if (kExpF[i + 1] + (kExpF[i] - kExpF[i + 1]) * Uniform() < std::exp(-x)) return x;
      bits = NextU64();
    }
  }

  // The normal tail |z| > R (Marsaglia, 1964): x = -ln(U1) / R, accepted when -2 ln(U2) >= x^2.
  double NormalTail(bool negative) {
    const double r = ziggurat::kNormalR;
    double x, y;
    do {
      x = -std::log(Uniform()) / r;
      y = -std::log(Uniform());
    } while (2.0 * y < x * x);
    return negative ? -(r + x) : r + x;
  }

  std::uint64_t state_;
};

/// Draws of one step for many streams at once: for e < n, out[e * stride + k] (k < len) is the k-th
/// of `len` successive Normal() calls of RandomStream(keys[e], step).
void Normals(const EpisodeKey* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride);
/// The same for Exponential().
void Exponentials(const EpisodeKey* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride);

}  // namespace wcs::channel
