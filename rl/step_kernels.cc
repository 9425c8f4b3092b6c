// The step of scalar plants in discrete time (rl/scalar_step.h), compiled once per target
// (CMake wcs_simd_kernels: WCS_SIMD_NS is the target's namespace, the -march its instruction
// set). Environment::StepScalarDiscrete chooses among them with wcs::simd::Active().

#include "rl/scalar_step.h"

#ifndef WCS_SIMD_NS
#error "rl/step_kernels.cc is compiled per target by wcs_simd_kernels (CMakeLists.txt)"
#endif

namespace wcs::rl::scalar_step::WCS_SIMD_NS {

void Step(const Plants& plants, const Batch& batch) { Episodes(plants, batch); }

}  // namespace wcs::rl::scalar_step::WCS_SIMD_NS
