// wcs/common/simd.h: the CPU's widest target against the flags the kernel reports in
// /proc/cpuinfo (an independent reading of CPUID), names, parsing and the test override.

#include "wcs/common/simd.h"

#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "wcs/common/check.h"

namespace wcs::simd {
namespace {

std::set<std::string> CpuinfoFlags() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  std::set<std::string> flags;
  while (std::getline(in, line)) {
    if (line.rfind("flags", 0) != 0) continue;
    std::istringstream words(line.substr(line.find(':') + 1));
    for (std::string w; words >> w;) flags.insert(w);
    break;
  }
  return flags;
}

TEST(Simd, BestIsWhatProcCpuinfoReports) {
  const std::set<std::string> f = CpuinfoFlags();
  if (f.empty()) GTEST_SKIP() << "no /proc/cpuinfo flags";
  auto has = [&](std::initializer_list<const char*> names) {
    for (const char* n : names)
      if (f.count(n) == 0) return false;
    return true;
  };
  const bool v3 = has({"avx", "avx2", "fma", "bmi2"});
  const bool v4 = v3 && has({"avx512f", "avx512dq", "avx512bw", "avx512vl", "avx512cd"});
  EXPECT_EQ(Best(), v4 ? Target::kAvx512 : v3 ? Target::kAvx2 : Target::kScalar);
  std::printf("[ measure  ] this CPU's widest target: %s\n", Name(Best()));
}

TEST(Simd, AvailableRunsFromScalarToBest) {
  const std::vector<Target> all = Available();
  ASSERT_FALSE(all.empty());
  EXPECT_EQ(all.front(), Target::kScalar);
  EXPECT_EQ(all.back(), Best());
  EXPECT_EQ(all.size(), static_cast<std::size_t>(Best()) + 1);
}

TEST(Simd, NamesParseBackToTheirTargets) {
  for (Target t : Available()) EXPECT_EQ(Parse(Name(t), "X"), t);
  EXPECT_STREQ(Name(Target::kScalar), "scalar");
  EXPECT_STREQ(Name(Target::kAvx2), "avx2");
  EXPECT_STREQ(Name(Target::kAvx512), "avx512");
}

TEST(Simd, UnknownNamesAreInputErrorsThatNameTheVariable) {
  for (const char* bad : {"", "AVX2", "sse4", "avx-512", "native"}) {
    try {
      Parse(bad, "WCS_SIMD_TARGET");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), std::string("WCS_SIMD_TARGET: expected scalar, avx2 or avx512, got '") + bad + "'");
    }
  }
}

TEST(Simd, TargetsWiderThanTheCpuAreRejected) {
  if (Best() == Target::kAvx512) GTEST_SKIP() << "this CPU runs every target";
  EXPECT_THROW(Parse("avx512", "WCS_SIMD_TARGET"), InputError);
}

TEST(Simd, OverrideSetsTheActiveTargetUntilCleared) {
  const Target before = Active();
  for (Target t : Available()) {
    OverrideForTesting(t);
    EXPECT_EQ(Active(), t);
    EXPECT_STREQ(ActiveName(), Name(t));
  }
  ClearOverride();
  EXPECT_EQ(Active(), before);
}

}  // namespace
}  // namespace wcs::simd
