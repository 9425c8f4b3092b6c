#include "wcs/common/random.h"

// The draws' arithmetic. This file is compiled with -ffp-contract=off (channel/CMakeLists.txt):
// the scalar path below and the vector kernels (common/random_kernels.cc, per target) perform the same IEEE operations in the same order
// (every multiply-add an explicit fma), so a stream's numbers are the same whichever path, build
// or batch length produced them, and the calls are out of line so that no caller's expression can
// be fused with their last multiply.

#include <cstring>

#include "wcs/common/simd.h"
#if WCS_SIMD_KERNELS
#include "common/random_kernels.h"
#endif

namespace wcs::random {
namespace detail {
namespace {

constexpr double kAtanhSeries[12] = {1.0 / 3,  1.0 / 5,  1.0 / 7,  1.0 / 9,  1.0 / 11, 1.0 / 13,
                                     1.0 / 15, 1.0 / 17, 1.0 / 19, 1.0 / 21, 1.0 / 23, 1.0 / 25};
constexpr double kLn2Hi = 0x1.62e42fefa39efp-1;  // ln 2 = kLn2Hi + kLn2Lo to 106 bits
constexpr double kLn2Lo = 0x1.abc9e3b39803fp-56;
constexpr double kSinSeries[7] = {-1.0 / 6,         1.0 / 120,           -1.0 / 5040,
                                  1.0 / 362880,     -1.0 / 39916800,     1.0 / 6227020800.0,
                                  -1.0 / 1307674368000.0};
constexpr double kCosSeries[8] = {-1.0 / 2,         1.0 / 24,           -1.0 / 720,
                                  1.0 / 40320,      -1.0 / 3628800,     1.0 / 479001600,
                                  -1.0 / 87178291200.0, 1.0 / 20922789888000.0};
constexpr double kQuarterTurnPerUnit = 0x1.921fb54442d18p0 * 0x1.0p-51;  // (pi / 2) / 2^51

inline double UniformFrom(std::uint64_t w) { return (static_cast<double>(w >> 11) + 0.5) * 0x1.0p-53; }

// The polynomials by Estrin's scheme (a shorter dependency chain than Horner's: the draws are
// latency-bound), the same tree in the vector versions below.
inline double AtanhSeries(double z) {
  const double* c = kAtanhSeries;
  const double z2 = z * z, z4 = z2 * z2, z8 = z4 * z4;
  const double p03 = std::fma(std::fma(c[3], z, c[2]), z2, std::fma(c[1], z, c[0]));
  const double p47 = std::fma(std::fma(c[7], z, c[6]), z2, std::fma(c[5], z, c[4]));
  const double p811 = std::fma(std::fma(c[11], z, c[10]), z2, std::fma(c[9], z, c[8]));
  return std::fma(p811, z8, std::fma(p47, z4, p03));
}

inline double SinSeries(double z) {
  const double* c = kSinSeries;
  const double z2 = z * z, z4 = z2 * z2;
  const double p03 = std::fma(std::fma(c[3], z, c[2]), z2, std::fma(c[1], z, c[0]));
  const double p46 = std::fma(c[6], z2, std::fma(c[5], z, c[4]));
  return std::fma(p46, z4, p03);
}

inline double CosSeries(double z) {
  const double* c = kCosSeries;
  const double z2 = z * z, z4 = z2 * z2;
  const double p03 = std::fma(std::fma(c[3], z, c[2]), z2, std::fma(c[1], z, c[0]));
  const double p47 = std::fma(std::fma(c[7], z, c[6]), z2, std::fma(c[5], z, c[4]));
  return std::fma(p47, z4, p03);
}

}  // namespace

double Log(double u) {
  std::uint64_t bits;
  std::memcpy(&bits, &u, sizeof bits);
  const std::uint64_t top = (bits >> 51) & 1;  // mantissa >= 1.5: halve it, raise the exponent
  const std::int64_t exponent = static_cast<std::int64_t>((bits >> 52) & 0x7ff) - 1023 + static_cast<std::int64_t>(top);
  const std::uint64_t mbits = (bits & 0x000fffffffffffffULL) | ((1023 - top) << 52);
  double m;
  std::memcpy(&m, &mbits, sizeof m);
  const double e = static_cast<double>(exponent);
  const double f = m - 1.0;
  const double s = f / (2.0 + f);
  const double z = s * s;
  const double t = z * AtanhSeries(z);
  const double log1p = 2.0 * std::fma(s, t, s);  // 2 (s + s^3 / 3 + s^5 / 5 + ...)
  return std::fma(e, kLn2Hi, std::fma(e, kLn2Lo, log1p));
}

void BoxMuller(std::uint64_t a, std::uint64_t b, double* z0, double* z1) {
  const double r = std::sqrt(-2.0 * Log(UniformFrom(a)));
  const std::int64_t k = static_cast<std::int64_t>(b >> 11);
  const std::int64_t n = (k + (std::int64_t{1} << 50)) >> 51;  // nearest quarter turn, 0..4
  const double phi = static_cast<double>(k - (n << 51)) * kQuarterTurnPerUnit;
  const double z = phi * phi;
  const double pz = phi * z;
  const double sn = std::fma(pz, SinSeries(z), phi);
  const double cs = std::fma(z, CosSeries(z), 1.0);
  // n quarter turns: (cos, sin) of phi -> (-sin, cos) per turn.
  const int q = static_cast<int>(n & 3);
  const double c = q == 0 ? cs : q == 1 ? -sn : q == 2 ? -cs : sn;
  const double s = q == 0 ? sn : q == 1 ? cs : q == 2 ? -sn : -cs;
  *z0 = r * c;
  *z1 = r * s;
}

}  // namespace detail

double RandomStream::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const std::uint64_t a = NextU64();
  const std::uint64_t b = NextU64();
  double z0;
  detail::BoxMuller(a, b, &z0, &spare_);
  has_spare_ = true;
  return z0;
}

double RandomStream::Exponential() { return -detail::Log(Uniform()); }

void RandomStream::Normals(double* out, int n) {
  int i = 0;
  if (n > 0 && has_spare_) {
    out[i++] = spare_;
    has_spare_ = false;
  }
#if WCS_SIMD_KERNELS
  switch (simd::Active()) {
    case simd::Target::kAvx512: return kernels::avx512::StreamNormals(&state_, out + i, n - i, &spare_, &has_spare_);
    case simd::Target::kAvx2: return kernels::avx2::StreamNormals(&state_, out + i, n - i, &spare_, &has_spare_);
    case simd::Target::kScalar: break;
  }
#endif
  for (; i < n; ++i) out[i] = Normal();
}

void RandomStream::Exponentials(double* out, int n) {
#if WCS_SIMD_KERNELS
  switch (simd::Active()) {
    case simd::Target::kAvx512: return kernels::avx512::StreamExponentials(&state_, out, n);
    case simd::Target::kAvx2: return kernels::avx2::StreamExponentials(&state_, out, n);
    case simd::Target::kScalar: break;
  }
#endif
  for (int i = 0; i < n; ++i) out[i] = Exponential();
}

// Many streams of one step: on the vector targets one stream per lane (common/random_kernels.cc).
void Normals(const EpisodeKey* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride) {
#if WCS_SIMD_KERNELS
  static_assert(sizeof(EpisodeKey) == sizeof(std::uint64_t), "EpisodeKey must be one word");
  const auto* words = reinterpret_cast<const std::uint64_t*>(keys);
  switch (simd::Active()) {
    case simd::Target::kAvx512: return kernels::avx512::ManyNormals(words, step, n, len, out, stride);
    case simd::Target::kAvx2: return kernels::avx2::ManyNormals(words, step, n, len, out, stride);
    case simd::Target::kScalar: break;
  }
#endif
  for (int e = 0; e < n; ++e) RandomStream(keys[e], step).Normals(out + e * stride, len);
}

void Exponentials(const EpisodeKey* keys, std::uint64_t step, int n, int len, double* out, std::ptrdiff_t stride) {
#if WCS_SIMD_KERNELS
  static_assert(sizeof(EpisodeKey) == sizeof(std::uint64_t), "EpisodeKey must be one word");
  const auto* words = reinterpret_cast<const std::uint64_t*>(keys);
  switch (simd::Active()) {
    case simd::Target::kAvx512: return kernels::avx512::ManyExponentials(words, step, n, len, out, stride);
    case simd::Target::kAvx2: return kernels::avx2::ManyExponentials(words, step, n, len, out, stride);
    case simd::Target::kScalar: break;
  }
#endif
  for (int e = 0; e < n; ++e) RandomStream(keys[e], step).Exponentials(out + e * stride, len);
}

}  // namespace wcs::random
