#pragma once
// Run-time choice of the instruction set of the hot kernels (docs/performance.md, "Instruction
// sets"). The libraries are compiled for a baseline (x86-64-v3 by default: AVX2 + FMA); the
// kernels that have vector code of their own (policy/gemm, the random draws, the water-filling,
// the all-scalar environment step, the batched integrator's sines) are compiled once more per
// target and chosen here, at run time, for the CPU: the widest target the CPU runs, or a lower
// one named by the environment variable
// WCS_SIMD_TARGET (scalar, avx2 or avx512), read once, on the first call.

#include <string>
#include <vector>

#include "wcs/common/simd_config.h"  // WCS_SIMD_KERNELS

namespace wcs::simd {

/// The kernels' targets, in increasing order of width.
///   kScalar: no hand-written vector code (the plain loops, compiled for the baseline);
///   kAvx2:   AVX2 + FMA, 4 doubles per vector (x86-64-v3);
///   kAvx512: AVX-512 F/DQ/BW/VL/CD, 8 doubles per vector (x86-64-v4).
enum class Target { kScalar = 0, kAvx2 = 1, kAvx512 = 2 };

/// "scalar", "avx2" or "avx512".
const char* Name(Target t);

/// The widest target this CPU (and its operating system) runs.
Target Best();

/// Every target this CPU runs, from kScalar up to Best().
std::vector<Target> Available();

/// The target of the name given (Name's inverse). Throws wcs::InputError naming `what` (e.g.
/// "WCS_SIMD_TARGET") for any other text and for a target wider than Best().
Target Parse(const std::string& name, const std::string& what);

/// The target the kernels use: WCS_SIMD_TARGET if set (validated by Parse; the error is thrown
/// from every call while the variable is bad), else Best(). The test override, if set, wins.
Target Active();

/// Name(Active()).
inline const char* ActiveName() { return Name(Active()); }

/// Makes Active() return t (which must be <= Best()) until ClearOverride(): for tests that run
/// the kernels on every target of the machine. Not for use while kernels run on other threads.
void OverrideForTesting(Target t);
void ClearOverride();

}  // namespace wcs::simd
