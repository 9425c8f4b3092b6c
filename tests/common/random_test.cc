// random::RandomStream: the SplitMix64 mixer against its published reference sequence,
// determinism and independence of streams, the generator's own logarithm, sine and cosine against
// long-double references, the batched (vectorised) draws against the scalar ones bit for bit, and
// each distribution against exact moments, CDF (Kolmogorov-Smirnov, chi-square) and tails.

#include "wcs/common/random.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/simd_targets.h"
#if WCS_SIMD_KERNELS
#include "common/random_kernels.h"
#endif

namespace wcs::random {
namespace {

// See channel_test.cc: 4 standard errors, deterministic seeds.
constexpr double kSigmas = 4.0;
constexpr int kDraws = 1000000;

TEST(Mix64, MatchesPublishedSplitMix64Sequence) {
  // splitmix64.c (Vigna) seeded with 0 outputs e220a8397b1dcdaf, 6e789e6aa1b965f4,
  // 06c45d188009454f: the finaliser of k * 0x9e3779b97f4a7c15, k = 1, 2, 3, which is
  // Mix64((k - 1) * 0x9e3779b97f4a7c15) since Mix64 adds the increment first.
  const std::uint64_t golden = 0x9e3779b97f4a7c15ULL;
  EXPECT_EQ(Mix64(0), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(Mix64(golden), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(Mix64(2 * golden), 0x06c45d188009454fULL);
}

std::vector<double> Draws(std::uint64_t seed, Purpose purpose, std::uint64_t episode, std::uint64_t step, int n) {
  RandomStream rs(seed, purpose, episode, step);
  std::vector<double> out;
  for (int k = 0; k < n; ++k) {
    out.push_back(rs.Uniform());
    out.push_back(rs.Normal());
    out.push_back(rs.Exponential(1.5));
  }
  return out;
}

TEST(RandomStream, SameKeyGivesTheSameNumbers) {
  const auto a = Draws(7, Purpose::kFading, 12, 3, 50);
  const auto b = Draws(7, Purpose::kFading, 12, 3, 50);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]) << "draw " << k;
}

// The batched draws against the scalar calls they stand for: every length from 0 to 40 (whole
// and partial blocks of eight, as the vectorised generator takes them), 20000 streams, half of
// them entered with a normal pending (the second of a Box-Muller pair). The two must agree bit
// for bit and leave the stream in the same place.
template <class Batch, class Scalar>
void ExpectBatchEqualsScalar(const char* what, Batch batch, Scalar scalar) {
  long long compared = 0;
  std::vector<double> got(40), want(40);
  for (std::uint64_t episode = 0; episode < 20000; ++episode) {
    const int n = static_cast<int>(episode % 41);
    RandomStream a(11, Purpose::kTest, episode, 5), b(11, Purpose::kTest, episode, 5);
    if (episode % 2 == 1) {
      ASSERT_EQ(a.Normal(), b.Normal());  // a spare left in both
    }
    batch(a, got.data(), n);
    for (int k = 0; k < n; ++k) want[k] = scalar(b);
    for (int k = 0; k < n; ++k) {
      ASSERT_EQ(got[k], want[k]) << what << ": stream " << episode << ", draw " << k << " of " << n;
      ++compared;
    }
    ASSERT_EQ(a.Normal(), b.Normal()) << what << ": stream " << episode << " left with another spare";
    ASSERT_EQ(a.NextU64(), b.NextU64()) << what << ": stream " << episode << " left in another place";
  }
  EXPECT_EQ(compared, 20000LL / 41 * (40 * 41 / 2) + [] { long long s = 0; for (int n = 0; n < 20000 % 41; ++n) s += n; return s; }());
}

// The batched draws of every target this CPU runs (the vector kernels of common/random_kernels.cc
// and the scalar loop) against the scalar generator, bit for bit.
class RandomStreamOnEveryTarget : public wcs::testing::OnEveryTarget {};
WCS_INSTANTIATE_ON_EVERY_TARGET(RandomStreamOnEveryTarget);

TEST_P(RandomStreamOnEveryTarget, BatchedNormalsAreTheScalarNormals) {
  ExpectBatchEqualsScalar("Normals", [](RandomStream& r, double* out, int n) { r.Normals(out, n); },
                          [](RandomStream& r) { return r.Normal(); });
}

TEST_P(RandomStreamOnEveryTarget, BatchedExponentialsAreTheScalarExponentials) {
  ExpectBatchEqualsScalar("Exponentials", [](RandomStream& r, double* out, int n) { r.Exponentials(out, n); },
                          [](RandomStream& r) { return r.Exponential(); });
}

// The many-stream draws against one scalar stream per episode: lengths 0..20, 700 streams per
// length, a stride wider than the length whose gaps must stay untouched.
template <class Batch, class Scalar>
void ExpectStreamsEqualScalar(const char* what, Batch batch, Scalar scalar) {
  // 700 streams of up to 20 draws (eight streams per vector), and 3 of up to 80 or 7 of 65..80
  // (each stream vectorised by itself).
  std::vector<std::pair<int, int>> cases;
  for (int len = 0; len <= 20; ++len) cases.emplace_back(700, len);
  for (int len = 60; len <= 80; ++len) cases.emplace_back(len % 2 == 0 ? 3 : 7, len);
  for (auto [kStreams, len] : cases) {
    const int stride = len + 3;
    std::vector<EpisodeKey> keys(kStreams);
    for (int e = 0; e < kStreams; ++e) keys[e] = EpisodeKey(5, Purpose::kTest, 1000 * len + e);
    std::vector<double> got(static_cast<std::size_t>(kStreams) * stride, -7.0);
    batch(keys.data(), 9, kStreams, len, got.data(), stride);
    for (int e = 0; e < kStreams; ++e) {
      RandomStream rs(keys[e], 9);
      for (int k = 0; k < len; ++k)
        ASSERT_EQ(got[e * stride + k], scalar(rs)) << what << ": length " << len << ", stream " << e << ", draw " << k;
      for (int k = len; k < stride; ++k) ASSERT_EQ(got[e * stride + k], -7.0) << what << ": wrote into the gap";
    }
  }
}

// The generator's logarithm against long double over the draws' whole range (u = 2^-54 .. 1) and
// beyond it (any normal double): within 2 ulp of the correctly rounded value, and exact at 1.
TEST(GeneratorMath, LogIsWithinTwoUlp) {
  RandomStream rs(3, Purpose::kTest, 1, 0);
  double worst = 0.0;
  auto check = [&](double u) {
    const long double ref = std::log(static_cast<long double>(u));
    const double got = detail::Log(u);
    const double ulp = std::nextafter(std::abs(static_cast<double>(ref)), INFINITY) - std::abs(static_cast<double>(ref));
    const double err = ref == 0 ? std::abs(got) : static_cast<double>(std::abs(static_cast<long double>(got) - ref)) / ulp;
    worst = std::max(worst, err);
    ASSERT_LE(err, 2.0) << "u = " << u << " (" << std::hexfloat << u << ")";
  };
  for (int k = 0; k < 2000000; ++k) check(rs.Uniform());
  for (int k = 0; k < 200000; ++k) check(std::ldexp(1.0 + rs.Uniform(), static_cast<int>(rs.NextU64() % 2000) - 1000));
  for (double u : {0x1.0p-54, 0x1.0p-53, 0.75, std::nextafter(0.75, 0.0), 1.5, std::nextafter(1.5, 0.0),
                   std::nextafter(1.0, 0.0), std::nextafter(1.0, 2.0), 0.5, 2.0, 1e-300, 1e300})
    check(u);
  EXPECT_EQ(detail::Log(1.0), 0.0);
  std::printf("[ measure  ] log: worst error %.2f ulp\n", worst);
}

// Box-Muller pairs against long double: r = sqrt(-2 ln u), angle 2 pi k / 2^53, at random words and
// at the quarter-turn boundaries of the exact reduction; error below 1e-15 r.
TEST(GeneratorMath, BoxMullerPairsMatchTheExactTransform) {
  RandomStream rs(4, Purpose::kTest, 1, 0);
  const long double two_pi = 6.283185307179586476925286766559005768L;
  double worst = 0.0;
  auto check = [&](std::uint64_t a, std::uint64_t b) {
    double z0, z1;
    detail::BoxMuller(a, b, &z0, &z1);
    // u as the generator forms it (Uniform()'s rounding of k + 1/2 included).
    const long double u = (static_cast<double>(a >> 11) + 0.5) * 0x1.0p-53;
    const long double r = std::sqrt(-2.0L * std::log(u));
    const long double angle = two_pi * static_cast<long double>(b >> 11) / 9007199254740992.0L;
    // (u rounds to 1 for the last word, k = 2^53 - 1, as Uniform() does: radius 0.)
    const long double scale = r > 0 ? r : 1.0L;
    const double e0 = static_cast<double>(std::abs(z0 - r * std::cos(angle)) / scale);
    const double e1 = static_cast<double>(std::abs(z1 - r * std::sin(angle)) / scale);
    worst = std::max({worst, e0, e1});
    ASSERT_LT(e0, 1e-15) << std::hex << a << " " << b;
    ASSERT_LT(e1, 1e-15) << std::hex << a << " " << b;
  };
  for (int k = 0; k < 1000000; ++k) {
    const std::uint64_t a = rs.NextU64();
    check(a, rs.NextU64());
  }
  for (std::uint64_t q = 0; q <= 4; ++q)
    for (std::int64_t d : {-2, -1, 0, 1, 2})
      for (std::int64_t half : {std::int64_t{0}, std::int64_t{1} << 50}) {
        const std::int64_t k = static_cast<std::int64_t>(q << 51) + half + d;
        if (k < 0 || k >= (std::int64_t{1} << 53)) continue;
        check(rs.NextU64(), static_cast<std::uint64_t>(k) << 11);
      }
  check(0, 0);                              // the largest radius, angle 0
  check(~std::uint64_t{0}, ~std::uint64_t{0});  // the smallest radius, the last angle
  std::printf("[ measure  ] Box-Muller: worst error %.2e r\n", worst);
}

TEST_P(RandomStreamOnEveryTarget, ManyStreamNormalsAreTheScalarNormals) {
  ExpectStreamsEqualScalar("Normals", [](auto... a) { Normals(a...); }, [](RandomStream& r) { return r.Normal(); });
}

TEST_P(RandomStreamOnEveryTarget, ManyStreamExponentialsAreTheScalarExponentials) {
  ExpectStreamsEqualScalar("Exponentials", [](auto... a) { Exponentials(a...); },
                           [](RandomStream& r) { return r.Exponential(); });
}

#if WCS_SIMD_KERNELS
// The kernels' pieces (the logarithm, the angle's cosine and sine, the counter words) on each
// vector target against the scalar generator, bit for bit, over lengths 0..40 (whole vectors and
// remainders) of random words and the extreme words 0 and 2^64 - 1.
struct KernelPieces {
  void (*logs)(const double*, double*, int);
  void (*unit_circle)(const std::uint64_t*, double*, double*, int);
  void (*next_words)(std::uint64_t, std::uint64_t*, int);
};

void ExpectPiecesMatchTheScalarGenerator(simd::Target t, const KernelPieces& k) {
  if (static_cast<int>(t) > static_cast<int>(simd::Best())) GTEST_SKIP() << "this CPU does not run " << simd::Name(t);
  RandomStream rs(4, Purpose::kTest, 0, 0);
  for (int n = 0; n <= 40; ++n) {
    std::vector<std::uint64_t> a(n), b(n), w(n);
    std::vector<double> u(n), log(n), c(n), s(n);
    for (int i = 0; i < n; ++i) {
      a[i] = i == 0 ? 0 : i == 1 ? ~std::uint64_t{0} : rs.NextU64();
      b[i] = i == 2 ? 0 : i == 3 ? ~std::uint64_t{0} : rs.NextU64();
      u[i] = (static_cast<double>(a[i] >> 11) + 0.5) * 0x1.0p-53;
    }
    k.logs(u.data(), log.data(), n);
    k.unit_circle(b.data(), c.data(), s.data(), n);
    const std::uint64_t counter = rs.NextU64();
    k.next_words(counter, w.data(), n);
    for (int i = 0; i < n; ++i) {
      ASSERT_EQ(log[i], detail::Log(u[i])) << simd::Name(t) << ": u " << u[i];
      double z0, z1;
      detail::BoxMuller(a[i], b[i], &z0, &z1);
      const double r = std::sqrt(-2.0 * detail::Log(u[i]));
      ASSERT_EQ(r * c[i], z0) << simd::Name(t) << ": words " << a[i] << " " << b[i];
      ASSERT_EQ(r * s[i], z1) << simd::Name(t) << ": words " << a[i] << " " << b[i];
    }
    // The i-th NextU64 from counter c finalises c + (i + 1) increments: Mix64(c + i increments).
    for (int i = 0; i < n; ++i)
      ASSERT_EQ(w[i], Mix64(counter + static_cast<std::uint64_t>(i) * 0x9e3779b97f4a7c15ULL)) << simd::Name(t) << ": word " << i;
  }
}

TEST(RandomKernels, Avx512PiecesAreTheScalarGeneratorsBits) {
  ExpectPiecesMatchTheScalarGenerator(simd::Target::kAvx512,
                                      {kernels::avx512::Logs, kernels::avx512::UnitCircle, kernels::avx512::NextWords});
}

TEST(RandomKernels, Avx2PiecesAreTheScalarGeneratorsBits) {
  ExpectPiecesMatchTheScalarGenerator(simd::Target::kAvx2,
                                      {kernels::avx2::Logs, kernels::avx2::UnitCircle, kernels::avx2::NextWords});
}
#endif

struct KeyChange {
  std::string name;
  std::uint64_t seed;
  Purpose purpose;
  std::uint64_t episode, step;
};

void PrintTo(const KeyChange& k, std::ostream* os) { *os << k.name; }

class RandomStreamKey : public ::testing::TestWithParam<KeyChange> {};

TEST_P(RandomStreamKey, ChangingOneCoordinateChangesEveryDraw) {
  const KeyChange& k = GetParam();
  const auto base = Draws(7, Purpose::kFading, 12, 3, 20);
  const auto other = Draws(k.seed, k.purpose, k.episode, k.step, 20);
  int equal = 0;
  for (std::size_t j = 0; j < base.size(); ++j) equal += base[j] == other[j];
  EXPECT_EQ(equal, 0);
}

INSTANTIATE_TEST_SUITE_P(Coordinates, RandomStreamKey,
                         ::testing::Values(KeyChange{"Seed", 8, Purpose::kFading, 12, 3},
                                           KeyChange{"Purpose", 7, Purpose::kPacket, 12, 3},
                                           KeyChange{"Episode", 7, Purpose::kFading, 13, 3},
                                           KeyChange{"Step", 7, Purpose::kFading, 12, 4},
                                           KeyChange{"EpisodeAndStepSwapped", 7, Purpose::kFading, 3, 12}),
                         [](const ::testing::TestParamInfo<KeyChange>& param_info) { return param_info.param.name; });

// Sample correlation of the first uniform of neighbouring keys: streams for episodes e and e+1
// (or steps, or purposes) must be uncorrelated, |rho| < 4 / sqrt(n).
double FirstDrawCorrelation(const std::function<std::pair<RandomStream, RandomStream>(int)>& pair, int n) {
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  for (int e = 0; e < n; ++e) {
    auto [a, b] = pair(e);
    const double x = a.Uniform(), y = b.Uniform();
    sx += x;
    sy += y;
    sxx += x * x;
    syy += y * y;
    sxy += x * y;
  }
  const double cov = sxy / n - sx / n * sy / n;
  return cov / std::sqrt((sxx / n - sx / n * sx / n) * (syy / n - sy / n * sy / n));
}

TEST(RandomStream, NeighbouringKeysAreUncorrelated) {
  constexpr int kPairs = 200000;
  const double bound = kSigmas / std::sqrt(static_cast<double>(kPairs));
  const double rho_episode = FirstDrawCorrelation(
      [](int e) { return std::make_pair(RandomStream(1, Purpose::kPacket, e, 0), RandomStream(1, Purpose::kPacket, e + 1, 0)); },
      kPairs);
  const double rho_step = FirstDrawCorrelation(
      [](int e) { return std::make_pair(RandomStream(1, Purpose::kPacket, 5, e), RandomStream(1, Purpose::kPacket, 5, e + 1)); },
      kPairs);
  const double rho_purpose = FirstDrawCorrelation(
      [](int e) { return std::make_pair(RandomStream(1, Purpose::kFading, e, 0), RandomStream(1, Purpose::kPacket, e, 0)); },
      kPairs);
  EXPECT_LT(std::abs(rho_episode), bound);
  EXPECT_LT(std::abs(rho_step), bound);
  EXPECT_LT(std::abs(rho_purpose), bound);
  std::printf("[ measure  ] correlations: episode %.2e step %.2e purpose %.2e (bound %.2e)\n", rho_episode, rho_step,
              rho_purpose, bound);
}

// Exact moments: mean, variance, fourth central moment mu4, and one CDF point F(x0).
struct Distribution {
  std::string name;
  std::function<double(RandomStream&)> draw;
  double mean, variance, mu4;
  double x0, cdf_x0;
  double lo, hi;  // support (open)
};

void PrintTo(const Distribution& d, std::ostream* os) { *os << d.name; }

class RandomStreamDistribution : public ::testing::TestWithParam<Distribution> {};

TEST_P(RandomStreamDistribution, MeanVarianceAndCdfMatchExactValues) {
  const Distribution& d = GetParam();
  RandomStream rs(99, Purpose::kTest, 0, 0);
  double sum = 0, below = 0, lo = INFINITY, hi = -INFINITY;
  std::vector<double> x(kDraws);
  for (int k = 0; k < kDraws; ++k) {
    x[k] = d.draw(rs);
    sum += x[k];
    below += x[k] <= d.x0;
    lo = std::min(lo, x[k]);
    hi = std::max(hi, x[k]);
  }
  const double n = kDraws;
  const double mean = sum / n;
  double ss = 0;
  for (double v : x) ss += (v - mean) * (v - mean);
  const double var = ss / (n - 1);
  // SE of the mean sigma / sqrt(n); of the sample variance sqrt((mu4 - sigma^4 (n - 3) / (n - 1)) / n).
  const double se_mean = std::sqrt(d.variance / n);
  const double se_var = std::sqrt((d.mu4 - d.variance * d.variance * (n - 3) / (n - 1)) / n);
  const double se_cdf = std::sqrt(d.cdf_x0 * (1 - d.cdf_x0) / n);
  EXPECT_NEAR(mean, d.mean, kSigmas * se_mean);
  EXPECT_NEAR(var, d.variance, kSigmas * se_var);
  EXPECT_NEAR(below / n, d.cdf_x0, kSigmas * se_cdf);
  EXPECT_GT(lo, d.lo);
  EXPECT_LT(hi, d.hi);
  std::printf("[ measure  ] %s: mean %.5f (%.2f SE) var %.5f (%.2f SE) F(x0) %.5f (%.2f SE)\n", d.name.c_str(), mean,
              (mean - d.mean) / se_mean, var, (var - d.variance) / se_var, below / n, (below / n - d.cdf_x0) / se_cdf);
}

INSTANTIATE_TEST_SUITE_P(
    Distributions, RandomStreamDistribution,
    ::testing::Values(
        // U(0, 1): mean 1/2, variance 1/12, mu4 = 1/80.
        Distribution{"Uniform", [](RandomStream& r) { return r.Uniform(); }, 0.5, 1.0 / 12, 1.0 / 80, 0.25, 0.25,
                     0.0, 1.0},
        // N(0, 1): mu4 = 3; Phi(1) = 0.8413447460685429.
        Distribution{"Normal", [](RandomStream& r) { return r.Normal(); }, 0.0, 1.0, 3.0, 1.0, 0.8413447460685429,
                     -INFINITY, INFINITY},
        // Exp(rate 2): mean 1/2, variance 1/4, mu4 = 9 / rate^4 = 9/16; F(x) = 1 - e^{-2x}.
        Distribution{"ExponentialRate2", [](RandomStream& r) { return r.Exponential(2.0); }, 0.5, 0.25, 9.0 / 16,
                     0.5, 1.0 - std::exp(-1.0), 0.0, INFINITY},
        Distribution{"ExponentialRate1", [](RandomStream& r) { return r.Exponential(1.0); }, 1.0, 1.0, 9.0, 2.0,
                     1.0 - std::exp(-2.0), 0.0, INFINITY}),
    [](const ::testing::TestParamInfo<Distribution>& param_info) { return param_info.param.name; });

TEST(RandomStream, ConsecutiveNormalsAreUncorrelated) {
  // Consecutive draws are the two halves of one Box-Muller pair (same radius, angles a quarter
  // apart in the formula): they and their squares must be uncorrelated (E[z1^2 z2^2] = 1 for
  // independent normals).
  RandomStream rs(5, Purpose::kTest, 0, 0);
  constexpr int kPairs = 500000;
  double s12 = 0, s1122 = 0;
  for (int k = 0; k < kPairs; ++k) {
    const double z1 = rs.Normal(), z2 = rs.Normal();
    s12 += z1 * z2;
    s1122 += z1 * z1 * z2 * z2;
  }
  // Var(z1 z2) = 1; Var(z1^2 z2^2) = E[z^4]^2 - 1 = 8.
  EXPECT_NEAR(s12 / kPairs, 0.0, kSigmas * std::sqrt(1.0 / kPairs));
  EXPECT_NEAR(s1122 / kPairs, 1.0, kSigmas * std::sqrt(8.0 / kPairs));
}

double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
double ExpCdf(double x) { return -std::expm1(-x); }

// Kolmogorov-Smirnov statistic sqrt(n) D_n of the sample against the exact CDF.
double KolmogorovSmirnov(std::vector<double> x, double (*cdf)(double)) {
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double d = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double f = cdf(x[k]);
    d = std::max({d, f - k / n, (k + 1) / n - f});
  }
  return std::sqrt(n) * d;
}

// Chi-square statistic over `bins` cells equiprobable under the exact distribution (cell edges
// by bisection on the CDF), with its degrees of freedom bins - 1.
double ChiSquareEquiprobable(const std::vector<double>& x, double (*cdf)(double), int bins, double lo, double hi) {
  std::vector<double> edges(bins - 1);
  for (int b = 1; b < bins; ++b) {
    double a = lo, c = hi;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (a + c);
      (cdf(mid) < static_cast<double>(b) / bins ? a : c) = mid;
    }
    edges[b - 1] = 0.5 * (a + c);
  }
  std::vector<long> count(bins, 0);
  for (double v : x) ++count[std::upper_bound(edges.begin(), edges.end(), v) - edges.begin()];
  const double expected = static_cast<double>(x.size()) / bins;
  double chi2 = 0;
  for (long c : count) chi2 += (c - expected) * (c - expected) / expected;
  return chi2;
}

// The whole distribution against the exact CDF, and the tail's mass and mean separately (where a
// polynomial's error at small u, large radius, would show).
TEST(RandomStream, NormalMatchesTheExactDistributionIncludingTheTail) {
  constexpr int kN = 4000000;
  RandomStream rs(31, Purpose::kTest, 7, 0);
  std::vector<double> x(kN);
  for (double& v : x) v = rs.Normal();
  // P(sqrt(n) D_n > 1.95) = 0.001 for the Kolmogorov distribution; chi-square with 999 degrees
  // of freedom: mean 999, sd sqrt(2 * 999) = 44.7, limit mean + 4 sd.
  const double ks = KolmogorovSmirnov(x, NormalCdf);
  const double chi2 = ChiSquareEquiprobable(x, NormalCdf, 1000, -10, 10);
  EXPECT_LT(ks, 1.95);
  EXPECT_LT(chi2, 999 + 4 * std::sqrt(2 * 999.0));
  // Beyond R = 3.654: mass 2 (1 - Phi(R)) = 2.58e-4 and E[|z| | |z| > R] = phi(R) / (1 - Phi(R)).
  const double r = 3.6541528853610088;
  const double tail_p = 2 * (1 - NormalCdf(r));
  double count = 0, sum = 0, pos = 0;
  for (double v : x)
    if (std::abs(v) > r) {
      ++count;
      sum += std::abs(v);
      pos += v > 0;
    }
  const double tail_mean = std::exp(-0.5 * r * r) / std::sqrt(2 * M_PI) / (1 - NormalCdf(r));
  // E[z^2 | z > R] = 1 + R * tail_mean (integration by parts), so the conditional variance is known.
  const double tail_var = 1 + r * tail_mean - tail_mean * tail_mean;
  EXPECT_NEAR(count / kN, tail_p, kSigmas * std::sqrt(tail_p * (1 - tail_p) / kN));
  EXPECT_NEAR(sum / count, tail_mean, kSigmas * std::sqrt(tail_var / count));
  EXPECT_NEAR(pos / count, 0.5, kSigmas * std::sqrt(0.25 / count));
  std::printf("[ measure  ] normal: sqrt(n) D %.3f chi2(999) %.1f tail mass %.3e (exact %.3e) tail mean %.4f (%.4f)\n",
              ks, chi2, count / kN, tail_p, sum / count, tail_mean);
}

TEST(RandomStream, ExponentialMatchesTheExactDistributionIncludingTheTail) {
  constexpr int kN = 4000000;
  RandomStream rs(32, Purpose::kTest, 7, 0);
  std::vector<double> x(kN);
  for (double& v : x) v = rs.Exponential();
  const double ks = KolmogorovSmirnov(x, ExpCdf);
  const double chi2 = ChiSquareEquiprobable(x, ExpCdf, 1000, 0, 60);
  EXPECT_LT(ks, 1.95);
  EXPECT_LT(chi2, 999 + 4 * std::sqrt(2 * 999.0));
  // Beyond R = 7.697: mass e^{-R} = 4.5e-4; by memorylessness the excess over R is Exp(1).
  const double r = 7.69711747013105;
  double count = 0, excess = 0;
  for (double v : x)
    if (v > r) {
      ++count;
      excess += v - r;
    }
  const double tail_p = std::exp(-r);
  EXPECT_NEAR(count / kN, tail_p, kSigmas * std::sqrt(tail_p * (1 - tail_p) / kN));
  EXPECT_NEAR(excess / count, 1.0, kSigmas * std::sqrt(1.0 / count));
  EXPECT_GT(*std::min_element(x.begin(), x.end()), 0.0);
  std::printf("[ measure  ] exponential: sqrt(n) D %.3f chi2(999) %.1f tail mass %.3e (exact %.3e) excess mean %.4f\n",
              ks, chi2, count / kN, tail_p, excess / count);
}

}  // namespace
}  // namespace wcs::random
