// policy::gemm::Multiply against a long-double triple loop (an independent reference): every
// shape class the kernel distinguishes (row blocks of one and two vectors and their remainders,
// 1..8 remaining columns, inner dimensions from 1 to several hundred), both strides of B, and
// each epilogue, in double and float. The tolerance is the rounding bound of a k-term dot
// product, 2 k eps sum |a b|.

#include "policy/gemm.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/simd_targets.h"
#include "wcs/common/random.h"
#include "wcs/common/simd.h"

namespace wcs::policy::gemm {
namespace {

template <typename T>
void CheckShape(int m, int n, int k, bool b_transposed, bool accumulate, bool bias, bool relu, bool gate,
                std::uint64_t seed, double* worst) {
  random::RandomStream rs(seed, random::Purpose::kTest, m * 1000 + n, k);
  const int lda = m + 3, ldc = m + 1, ldg = m + 2;
  const int ldb = b_transposed ? n + 2 : k + 5;  // B stored as (n x k)' or k x n, with padding
  std::vector<T> a(static_cast<std::size_t>(lda) * k), b(static_cast<std::size_t>(ldb) * (b_transposed ? k : n));
  std::vector<T> c(static_cast<std::size_t>(ldc) * n), g(static_cast<std::size_t>(ldg) * n), bs(m);
  for (auto& v : a) v = static_cast<T>(rs.Normal());
  for (auto& v : b) v = static_cast<T>(rs.Normal());
  for (auto& v : c) v = static_cast<T>(rs.Normal());
  for (auto& v : g) v = static_cast<T>(rs.Normal());
  for (auto& v : bs) v = static_cast<T>(rs.Normal());
  const std::vector<T> c0 = c;
  auto B = [&](int p, int j) { return b_transposed ? b[j + static_cast<std::size_t>(p) * ldb] : b[p + static_cast<std::size_t>(j) * ldb]; };
  Epilogue<T> ep;
  ep.accumulate = accumulate;
  ep.bias = bias ? bs.data() : nullptr;
  ep.relu = relu;
  ep.gate = gate ? g.data() : nullptr;
  ep.ldg = ldg;
  if (b_transposed) {
    Multiply<T>(m, n, k, a.data(), lda, b.data(), ldb, 1, c.data(), ldc, ep);
  } else {
    Multiply<T>(m, n, k, a.data(), lda, b.data(), 1, ldb, c.data(), ldc, ep);
  }
  const double eps = std::numeric_limits<T>::epsilon();
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < ldc; ++i) {
      const std::size_t at = i + static_cast<std::size_t>(j) * ldc;
      if (i >= m) {  // padding rows of C are never written
        ASSERT_EQ(c[at], c0[at]) << "wrote padding row " << i;
        continue;
      }
      long double s = 0, mag = 0;
      for (int p = 0; p < k; ++p) {
        const long double t = static_cast<long double>(a[i + static_cast<std::size_t>(p) * lda]) * B(p, j);
        s += t;
        mag += std::fabs(t);
      }
      if (accumulate) {
        s += c0[at];
        mag += std::fabs(static_cast<long double>(c0[at]));
      }
      if (bias) {
        s += bs[i];
        mag += std::fabs(static_cast<long double>(bs[i]));
      }
      const double bound = 2.0 * (k + 2) * eps * static_cast<double>(mag) + 1e-300;
      if (relu && s < 0) s = 0;
      if (gate && !(g[i + static_cast<std::size_t>(j) * ldg] > 0)) s = 0;
      const double err = std::abs(static_cast<double>(c[at]) - static_cast<double>(s));
      ASSERT_LE(err, bound) << "m " << m << " n " << n << " k " << k << " (" << i << ", " << j << ")";
      *worst = std::max(*worst, err / bound);
    }
  }
}

template <typename T>
void AllShapes() {
  double worst = 0.0;
  const std::uint64_t seed = sizeof(T);
  for (int m : {1, 7, 8, 9, 10, 16, 17, 21, 31, 32, 33, 64, 65})
    for (int n : {1, 3, 7, 8, 9, 16, 21, 64, 67})
      for (int k : {1, 2, 21, 64, 130, 257})
        for (int bt = 0; bt < 2; ++bt) CheckShape<T>(m, n, k, bt == 1, false, false, false, false, seed, &worst);
  for (int m : {10, 21, 64})
    for (int n : {5, 64})
      for (int mask = 1; mask < 16; ++mask)
        CheckShape<T>(m, n, 64, mask % 3 == 0, mask & 1, mask & 2, mask & 4, mask & 8, seed, &worst);
  for (int m : {10, 21})  // every epilogue with an inner dimension the kernel splits into chunks
    for (int n : {5, 67})
      for (int mask = 1; mask < 16; ++mask)
        CheckShape<T>(m, n, 300, mask % 3 == 0, mask & 1, mask & 2, mask & 4, mask & 8, seed, &worst);
  CheckShape<T>(64, 64, 500, true, true, false, false, false, seed, &worst);  // the trainer's gradient blocks
  std::printf("[ measure  ] %s: largest error / rounding bound %.3f (target %s, %s)\n", sizeof(T) == 8 ? "double" : "float",
              worst, simd::ActiveName(), Vectorised() ? "vector kernel" : "scalar loop");
}

// Every target this CPU runs (wcs/common/simd.h): the AVX-512 and AVX2 kernels and the loop.
class GemmOnEveryTarget : public wcs::testing::OnEveryTarget {};
WCS_INSTANTIATE_ON_EVERY_TARGET(GemmOnEveryTarget);

TEST_P(GemmOnEveryTarget, DoubleMatchesALongDoubleReferenceForEveryShapeAndEpilogue) { AllShapes<double>(); }
TEST_P(GemmOnEveryTarget, FloatMatchesALongDoubleReferenceForEveryShapeAndEpilogue) { AllShapes<float>(); }

// C of one product on a target, with every epilogue on.
template <typename T>
std::vector<T> ProductOn(simd::Target t, int m, int n, int k, bool b_transposed) {
  simd::OverrideForTesting(t);
  random::RandomStream rs(3, random::Purpose::kTest, m * 1000 + n, k);
  std::vector<T> a(static_cast<std::size_t>(m) * k), b(static_cast<std::size_t>(k) * n), c(static_cast<std::size_t>(m) * n);
  std::vector<T> g(c.size()), bs(m);
  for (auto* v : {&a, &b, &c, &g, &bs})
    for (auto& x : *v) x = static_cast<T>(rs.Normal());
  Epilogue<T> ep;
  ep.accumulate = true;
  ep.bias = bs.data();
  ep.relu = true;
  ep.gate = g.data();
  ep.ldg = m;
  if (b_transposed) {
    Multiply<T>(m, n, k, a.data(), m, b.data(), n, 1, c.data(), m, ep);
  } else {
    Multiply<T>(m, n, k, a.data(), m, b.data(), 1, k, c.data(), m, ep);
  }
  simd::ClearOverride();
  return c;
}

// Every entry is the same fused multiply-adds in the same order on every target, so the vector
// kernels agree to the bit (the network's results do not depend on the target); the scalar
// loop is compared within the rounding bound (the compiler decides its contraction).
template <typename T>
void TargetsAgree() {
  for (int m : {1, 5, 8, 13, 16, 21, 33, 64})
    for (int n : {1, 5, 6, 7, 8, 13, 64})
      for (int k : {1, 21, 64})
        for (bool bt : {false, true}) {
          const std::vector<T> widest = ProductOn<T>(simd::Best(), m, n, k, bt);
          for (simd::Target t : simd::Available()) {
            if (t == simd::Target::kScalar) continue;
            const std::vector<T> c = ProductOn<T>(t, m, n, k, bt);
            for (std::size_t i = 0; i < c.size(); ++i)
              ASSERT_EQ(c[i], widest[i]) << simd::Name(t) << " vs " << simd::Name(simd::Best()) << ": m " << m << " n " << n
                                         << " k " << k << " entry " << i;
          }
        }
}

// The vector kernels' arithmetic, against std::fma written out: each entry is one chain of fused
// multiply-adds in increasing p from 0 (also where the kernel splits a long inner dimension into
// chunks and continues each chain from stored partial sums), then c_old + sum, + bias, max(0, .),
// * (gate > 0 ? 1 : 0), bit for bit, on every vector target this CPU runs.
template <typename T>
void OneFusedChainPerEntry() {
  for (simd::Target t : simd::Available()) {
    if (t == simd::Target::kScalar) continue;
    for (int m : {5, 16, 64})
      for (int n : {6, 67})
        for (int k : {21, 64, 129, 300, 700})
          for (bool bt : {false, true}) {
            const std::vector<T> c = ProductOn<T>(t, m, n, k, bt);
            random::RandomStream rs(3, random::Purpose::kTest, m * 1000 + n, k);  // ProductOn's operands
            std::vector<T> a(static_cast<std::size_t>(m) * k), b(static_cast<std::size_t>(k) * n), c0(c.size());
            std::vector<T> g(c.size()), bs(m);
            for (auto* v : {&a, &b, &c0, &g, &bs})
              for (auto& x : *v) x = static_cast<T>(rs.Normal());
            for (int j = 0; j < n; ++j)
              for (int i = 0; i < m; ++i) {
                T acc = 0;
                for (int p = 0; p < k; ++p) {
                  const T bpj = bt ? b[j + static_cast<std::size_t>(p) * n] : b[p + static_cast<std::size_t>(j) * k];
                  acc = std::fma(a[i + static_cast<std::size_t>(p) * m], bpj, acc);
                }
                const std::size_t at = i + static_cast<std::size_t>(j) * m;
                T v = c0[at] + acc;
                v = v + bs[i];
                v = std::max(T(0), v);
                v = v * (g[at] > 0 ? T(1) : T(0));
                ASSERT_EQ(c[at], v) << simd::Name(t) << ": m " << m << " n " << n << " k " << k << " bt " << bt
                                    << " entry (" << i << ", " << j << ")";
              }
          }
  }
}

TEST(Gemm, VectorKernelsAreOneFusedChainPerEntryInDouble) { OneFusedChainPerEntry<double>(); }
TEST(Gemm, VectorKernelsAreOneFusedChainPerEntryInFloat) { OneFusedChainPerEntry<float>(); }

TEST(Gemm, VectorTargetsAgreeBitForBitInDouble) { TargetsAgree<double>(); }
TEST(Gemm, VectorTargetsAgreeBitForBitInFloat) { TargetsAgree<float>(); }

TEST_P(GemmOnEveryTarget, ReluAndGateKeepNotANumberAsEigenDoes) {
  // A NaN product stays NaN through ReLU (cwiseMax(0) keeps it) and through a gate that is open;
  // a closed gate multiplies by 0, which also keeps NaN (NaN * 0), as the Eigen path does.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double a[2] = {nan, 1.0}, b[1] = {1.0};
  const double gate_open[2] = {1.0, 1.0}, gate_closed[2] = {-1.0, -1.0};
  for (const double* g : {gate_open, gate_closed}) {
    double c[2] = {0, 0};
    Epilogue<double> ep;
    ep.relu = true;
    ep.gate = g;
    ep.ldg = 2;
    Multiply<double>(2, 1, 1, a, 2, b, 1, 1, c, 2, ep);
    EXPECT_TRUE(std::isnan(c[0]));
    EXPECT_EQ(c[1], g[1] > 0 ? 1.0 : 0.0);
  }
}

}  // namespace
}  // namespace wcs::policy::gemm
