#pragma once
// Tests that run the kernels on every target of wcs/common/simd.h: a fixture parameterised by
// the target, which it makes active for the test (and skips when this CPU does not run it, so
// the list of tests is the same on every machine).

#include <string>

#include <gtest/gtest.h>

#include "wcs/common/simd.h"

namespace wcs::testing {

class OnEveryTarget : public ::testing::TestWithParam<simd::Target> {
 protected:
  void SetUp() override {
    if (static_cast<int>(GetParam()) > static_cast<int>(simd::Best()))
      GTEST_SKIP() << "this CPU does not run " << simd::Name(GetParam()) << " (best: " << simd::Name(simd::Best()) << ")";
    simd::OverrideForTesting(GetParam());
  }
  void TearDown() override { simd::ClearOverride(); }
};

inline std::string TargetName(const ::testing::TestParamInfo<simd::Target>& info) { return simd::Name(info.param); }

}  // namespace wcs::testing

#define WCS_INSTANTIATE_ON_EVERY_TARGET(fixture)                                                             \
  INSTANTIATE_TEST_SUITE_P(Targets, fixture,                                                                 \
                           ::testing::Values(::wcs::simd::Target::kScalar, ::wcs::simd::Target::kAvx2,       \
                                             ::wcs::simd::Target::kAvx512),                                  \
                           ::wcs::testing::TargetName)
