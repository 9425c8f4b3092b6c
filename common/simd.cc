#include "wcs/common/simd.h"

#include <atomic>
#include <cstdlib>
#include <string>

#include "wcs/common/check.h"

namespace wcs::simd {

namespace {

constexpr int kNoOverride = -1;
std::atomic<int> override_target{kNoOverride};

bool CpuRunsAvx512() {
#if defined(__x86_64__) || defined(__i386__)
  // x86-64-v4, what the avx512 kernels are compiled for. (libgcc's checks include the operating
  // system's support of the registers, XGETBV.)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
         __builtin_cpu_supports("bmi2");
#else
  return false;
#endif
}

bool CpuRunsAvx2() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();  // x86-64-v3
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi2") &&
         __builtin_cpu_supports("avx");
#else
  return false;
#endif
}

// The variable's target, or the error of its value (thrown by Active, not at static
// initialisation, so that the CLI reports it as bad input with exit 2).
struct FromEnvironment {
  bool set = false;
  Target target = Target::kScalar;
  std::string error;
};

const FromEnvironment& Environment() {
  static const FromEnvironment env = [] {
    FromEnvironment e;
    const char* v = std::getenv("WCS_SIMD_TARGET");
    if (v == nullptr || *v == '\0') return e;
    e.set = true;
    try {
      e.target = Parse(v, "WCS_SIMD_TARGET");
    } catch (const InputError& err) {
      e.error = err.what();
    }
    return e;
  }();
  return env;
}

}  // namespace

const char* Name(Target t) {
  switch (t) {
    case Target::kScalar: return "scalar";
    case Target::kAvx2: return "avx2";
    case Target::kAvx512: return "avx512";
  }
  return "scalar";
}

Target Best() {
  static const Target best = CpuRunsAvx512() ? Target::kAvx512 : CpuRunsAvx2() ? Target::kAvx2 : Target::kScalar;
  return best;
}

std::vector<Target> Available() {
  std::vector<Target> all;
  for (int t = 0; t <= static_cast<int>(Best()); ++t) all.push_back(static_cast<Target>(t));
  return all;
}

Target Parse(const std::string& name, const std::string& what) {
  std::string runs;
  for (Target t : Available()) runs += std::string(runs.empty() ? "" : ", ") + Name(t);
  for (Target t : {Target::kScalar, Target::kAvx2, Target::kAvx512}) {
    if (name != Name(t)) continue;
    if (static_cast<int>(t) > static_cast<int>(Best()))
      throw InputError(what + ": expected a target this CPU runs (" + runs + "), got '" + name + "'");
    return t;
  }
  throw InputError(what + ": expected scalar, avx2 or avx512, got '" + name + "'");
}

Target Active() {
  const int o = override_target.load(std::memory_order_relaxed);
  if (o != kNoOverride) return static_cast<Target>(o);
  const FromEnvironment& env = Environment();
  if (!env.error.empty()) throw InputError(env.error);
  return env.set ? env.target : Best();
}

void OverrideForTesting(Target t) {
  WCS_CHECK(static_cast<int>(t) <= static_cast<int>(Best()),
            "simd: target " << Name(t) << " is wider than this CPU's " << Name(Best()));
  override_target.store(static_cast<int>(t), std::memory_order_relaxed);
}

void ClearOverride() { override_target.store(kNoOverride, std::memory_order_relaxed); }

}  // namespace wcs::simd
