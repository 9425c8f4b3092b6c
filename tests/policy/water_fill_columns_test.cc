// MyopicOptimalPolicy::WaterFillColumns (the water-filling of many episodes at once, vector
// lanes over episodes on avx2 and avx512) against the per-column WaterFill, bit for bit, and
// against the KKT conditions of the allocation problem, on every target the CPU runs.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "wcs/common/random.h"
#include "wcs/policy/myopic_optimal.h"
#include "tests/support/simd_targets.h"

namespace wcs::policy {
namespace {

using OnEveryTarget = wcs::testing::OnEveryTarget;
class WaterFillColumnsOnEveryTarget : public OnEveryTarget {};
WCS_INSTANTIATE_ON_EVERY_TARGET(WaterFillColumnsOnEveryTarget);

// One random instance column of m plants of the kind `kind` selects (edge cases included).
void FillColumn(random::RandomStream& rs, int kind, int m, double* h, double* D) {
  for (int i = 0; i < m; ++i) {
    h[i] = std::exp(3.0 * rs.Normal());
    D[i] = rs.Uniform() < 0.1 ? 0.0 : std::exp(4.0 * rs.Normal());
  }
  switch (kind) {
    case 0: break;  // random
    case 1:         // all-zero gains: equal split
      for (int i = 0; i < m; ++i) D[i] = 0.0;
      break;
    case 2:  // one dominant plant
      D[m / 2] = 1e12;
      break;
    case 3:  // huge fading
      for (int i = 0; i < m; ++i) h[i] *= 1e150;
      break;
    case 4:  // tiny fading
      for (int i = 0; i < m; ++i) h[i] *= 1e-150;
      break;
    case 5:  // subnormal fading of the strongest plant: 1 / h overflows, the bisection takes over
      h[0] = 1e-310;
      D[0] = 1e308;
      break;
    case 6:  // exact ties of h D
      for (int i = 1; i < m; ++i) {
        h[i] = h[0];
        D[i] = D[0];
      }
      break;
    case 7:  // negative and zero fading (noisy estimates), NaN and negative gains
      for (int i = 0; i < m; ++i) {
        if (rs.Uniform() < 0.3) h[i] = -h[i];
        if (rs.Uniform() < 0.1) h[i] = 0.0;
        if (rs.Uniform() < 0.1) D[i] = std::numeric_limits<double>::quiet_NaN();
        if (rs.Uniform() < 0.1) D[i] = -1.0;
      }
      break;
    case 8:  // gains that overflow h D
      for (int i = 0; i < m; ++i) D[i] = rs.Uniform() < 0.3 ? 1e308 : D[i];
      break;
    default:  // nearly equal L: many plants active
      for (int i = 0; i < m; ++i) D[i] = 1.0 / h[i] * (1.0 + 1e-3 * rs.Uniform());
      break;
  }
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST_P(WaterFillColumnsOnEveryTarget, GivesWaterFillsAllocationBitForBit) {
  int columns = 0;
  for (int m : {1, 2, 3, 5, 8, 10, 16, 31, 32, 33, 40})
    for (int n : {1, 3, 4, 7, 8, 9, 17, 300})
      for (double p_max : {1e-9, 1.0, 10.0, 1e9}) {
        random::RandomStream rs(19, random::Purpose::kTest, m * 1000 + n, static_cast<std::uint64_t>(std::log(p_max) + 100));
        const int ld = m + 3;  // strided blocks, as an Eigen block of a taller matrix
        std::vector<double> h(static_cast<std::size_t>(ld) * n), D(h.size()), p(h.size(), -7.0), ref(m);
        for (int e = 0; e < n; ++e) FillColumn(rs, (e + m) % 10, m, &h[e * ld], &D[e * ld]);
        MyopicOptimalPolicy::WaterFillColumns(h.data(), ld, D.data(), ld, m, n, p_max, p.data(), ld);
        for (int e = 0; e < n; ++e) {
          MyopicOptimalPolicy::WaterFill(&h[e * ld], &D[e * ld], m, p_max, ref.data());
          for (int i = 0; i < m; ++i)
            ASSERT_TRUE(SameBits(p[e * ld + i], ref[i]))
                << "m " << m << " n " << n << " p_max " << p_max << " column " << e << " (kind " << (e + m) % 10
                << ") plant " << i << ": " << p[e * ld + i] << " vs " << ref[i];
          for (int i = m; i < ld; ++i) ASSERT_EQ(p[e * ld + i], -7.0) << "wrote outside the block";
          ++columns;
        }
      }
  EXPECT_GT(columns, 10000);
}

TEST_P(WaterFillColumnsOnEveryTarget, SatisfiesTheKktConditions) {
  // Independent of the method: the active plants share one marginal gain nu = h D exp(-h p),
  // every inactive candidate has h D <= nu, and the powers sum to the budget.
  const int m = 10, n = 37;
  random::RandomStream rs(5, random::Purpose::kTest, 1, 2);
  std::vector<double> h(m * n), D(m * n), p(m * n);
  for (int e = 0; e < n; ++e) FillColumn(rs, e % 3 == 0 ? 9 : 0, m, &h[e * m], &D[e * m]);
  MyopicOptimalPolicy::WaterFillColumns(h.data(), m, D.data(), m, m, n, 3.0, p.data(), m);
  for (int e = 0; e < n; ++e) {
    const double* hc = &h[e * m];
    const double* dc = &D[e * m];
    const double* pc = &p[e * m];
    double nu = -1.0, sum = 0.0;
    for (int i = 0; i < m; ++i) {
      ASSERT_GE(pc[i], 0.0);
      sum += pc[i];
      if (pc[i] > 0) {
        const double g = hc[i] * dc[i] * std::exp(-hc[i] * pc[i]);
        if (nu < 0) nu = g;
        EXPECT_NEAR(g, nu, 1e-8 * nu) << "column " << e << " plant " << i;
      }
    }
    EXPECT_NEAR(sum, 3.0, 1e-12);
    ASSERT_GT(nu, 0.0);
    for (int i = 0; i < m; ++i)
      if (pc[i] == 0 && hc[i] > 0 && dc[i] > 0) {
        EXPECT_LE(hc[i] * dc[i], nu * (1 + 1e-9)) << "column " << e << " plant " << i;
      }
  }
}

TEST_P(WaterFillColumnsOnEveryTarget, SplitsEquallyWhereNobodyGainsAndGivesOnePlantEverything) {
  // Column 0: nobody gains; column 1: one plant (m = 1 per column in the second call).
  const double h[6] = {1.0, 0.0, 2.0, 0.5, 0.5, 0.5}, D[6] = {0.0, 5.0, 0.0, 1.0, 2.0, 0.0};
  double p[6];
  MyopicOptimalPolicy::WaterFillColumns(h, 3, D, 3, 3, 2, 3.0, p, 3);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(p[i], 1.0);
  EXPECT_EQ(p[5], 0.0);
  EXPECT_NEAR(p[3] + p[4], 3.0, 1e-15);
  double q[6];
  MyopicOptimalPolicy::WaterFillColumns(h, 1, D, 1, 1, 6, 3.0, q, 1);
  for (int e = 0; e < 6; ++e) EXPECT_EQ(q[e], 3.0) << e;  // the whole budget, gain or not
}

}  // namespace
}  // namespace wcs::policy
