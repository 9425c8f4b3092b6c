#pragma once
// Counter-based random streams: every draw is a pure function of (seed, purpose, episode, step,
// index within the step), so results do not depend on thread count or evaluation order, and
// different policies can be given the same draws (common random numbers).

#include <cmath>
#include <cstddef>
#include <cstdint>


namespace wcs::random {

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
  kBootstrap = 10,  ///< episode resampling of the bootstrap intervals (rl/statistics.h)
  kFadingInnovation = 11,  ///< Gauss-Markov fading: the innovations e_t (wcs/channel/channel.h)
  kShadowing = 12,         ///< log-normal shadowing, one draw per (plant, episode)
  kLayout = 13,            ///< positions of a generated interference layout (episode 0, step 0)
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

namespace detail {

// The generator's arithmetic (common/random.cc), shared bit for bit by the scalar draws and the
// 8-lane AVX-512 ones: every multiply-add is an explicit fma, the file is compiled without
// floating-point contraction, and the polynomials are fixed constants, so the numbers depend
// neither on the platform's libm nor on the build's instruction set.

/// ln(u) for a normal double u > 0 (the draws use u in (0, 1)). u = m 2^e with m in [0.75, 1.5)
/// by exact bit operations, f = m - 1 (exact), ln(1 + f) = 2 atanh(s) with s = f / (2 + f),
/// |s| <= 1/5, by its series to s^25 (truncation below 1e-19 relative), plus e ln 2 with ln 2 in
/// two parts. Within a few ulp of the exact value (checked against std::log in random_test.cc).
double Log(double u);

/// One Box-Muller pair from two 64-bit words: radius sqrt(-2 ln u) with u = ((a >> 11) + 1/2) /
/// 2^53 in (0, 1), angle 2 pi k / 2^53 with k = b >> 11, reduced exactly in integers to the
/// nearest quarter turn n and a remainder phi in [-pi/4, pi/4), whose sine and cosine are Taylor
/// polynomials (truncation below 5e-17 absolute). *z0 = r cos(angle), *z1 = r sin(angle).
void BoxMuller(std::uint64_t a, std::uint64_t b, double* z0, double* z1);

}  // namespace detail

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

  /// Standard normal by the Box-Muller transform (detail::BoxMuller): Normal() calls come in
  /// pairs, the first of a pair draws two words and returns r cos, the second returns the kept
  /// r sin. The radius reaches 8.65 (u >= 2^-54); the tail beyond it has probability 5e-18.
  /// No table, no rejection, so it vectorises (Normals()).
  double Normal();

  /// Unit exponential (mean 1) by inversion, -ln u with u = Uniform() (one word); the largest
  /// value is 37.43 (u >= 2^-54).
  double Exponential();

  /// Exponential with the given rate (mean 1 / rate).
  double Exponential(double rate) { return Exponential() / rate; }

  /// out[0..n) = n successive Normal() calls (the same numbers, the stream left where those calls
  /// leave it), 8 pairs at a time in AVX-512 builds.
  void Normals(double* out, int n);
  /// out[0..n) = n successive Exponential() calls, in the same way.
  void Exponentials(double* out, int n);

 private:
  std::uint64_t state_;
  double spare_ = 0.0;  // the second value of the last pair, while has_spare_
  bool has_spare_ = false;
};

void Normals(const EpisodeKey* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride);
/// The same for Exponential().
void Exponentials(const EpisodeKey* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride);

}  // namespace wcs::random
