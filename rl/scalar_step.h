#pragma once
// The step of an environment whose plants are all scalar (n = q = 1) with discrete-time dynamics
// (Environment::StepScalarDiscrete): one pass per episode over its m plants, with selects
// instead of branches (packet outcomes are coin flips) and a loop over plants the compiler
// vectorises.
//
// The loops are compiled more than once: into rl/environment.cc (the library's baseline: the
// scalar target, and builds without kernels) and into rl/step_kernels.cc once per target of
// wcs_simd_kernels (CMakeLists.txt: -march=x86-64-v4 for avx512, -march=x86-64-v3 for avx2),
// chosen at run time by wcs::simd::Active(). So that no copy can stand in for another (an
// AVX-512 copy kept by the linker for an AVX2 machine), everything defined here has internal
// linkage, and it calls nothing out of line: the success law is written out (it is
// channel::PacketArrives) and std::fma is a single instruction on every target.
//
// Each element is the same IEEE operations in the same order on every target (explicit fused
// multiply-adds, the cost summed in plant order), so every target gives the same numbers to the
// bit (tests/rl/scalar_step_test.cc).

#include <cmath>
#include <cstddef>

namespace wcs::rl::scalar_step {

/// Per-plant coefficients, m of each: -K, x*, u*, A, B, W's factor, Q.
struct Plants {
  int m = 0;
  bool hold = false;  // a lost packet holds the last input (else applies u*)
  const double *kneg, *x0, *u0, *a, *b, *w, *q;
};

/// n episodes, each an m-vector at column e (stride m) of every array but p (stride ldp).
/// x is updated in place; cost[e] is set for every live episode (diverged[e] == 0) and left
/// alone for the others, whose x gets no noise and no dynamics.
struct Batch {
  int n = 0;
  double* x;
  const double *xc, *h, *p;
  std::ptrdiff_t ldp;
  const double *draw, *noise;
  double *succ, *applied, *last, *cmd, *next;
  const unsigned char* diverged;
  double* cost;
};

namespace {

// a * b + c as the general path of Environment::Step compiles: one fused multiply-add where the
// target has FMA (GCC contracts the first product of a sum), two roundings where it has not.
inline double Fma(double a, double b, double c) {
#ifdef __FMA__
  return std::fma(a, b, c);
#else
  return a * b + c;
#endif
}

// One episode's inputs and next states (before noise) for m scalar plants; restrict-qualified
// so that the loop over plants vectorises.
inline void Inputs(int m, bool hold, const double* __restrict kneg, const double* __restrict x0,
                   const double* __restrict u0, const double* __restrict a, const double* __restrict b,
                   const double* __restrict xc, const double* __restrict x, const double* __restrict h,
                   const double* __restrict p, const double* __restrict draw, double* __restrict cmd,
                   double* __restrict succ, double* __restrict applied, double* __restrict last,
                   double* __restrict next) {
  for (int i = 0; i < m; ++i) {
    const double c = Fma(kneg[i], xc[i] - x0[i], u0[i]);  // u = u* - K (x_c - x*)
    // channel::PacketArrives(h, p, draw), branch-free: lost when h p <= 0 or NaN.
    const double hp = h[i] * p[i];
    const bool ok = (hp > 0.0) & (draw[i] < hp);
    const double l = last[i];
    const double u = ok ? c : (hold ? l : u0[i]);
    cmd[i] = c;
    succ[i] = ok ? 1.0 : 0.0;
    applied[i] = u;
    last[i] = ok ? c : l;
    next[i] = Fma(a[i], x[i] - x0[i], b[i] * (u - u0[i])) + x0[i];
  }
}

// Every episode of the batch: inputs, packets, next states, process noise, stage cost.
inline void Episodes(const Plants& pl, const Batch& bt) {
  const int m = pl.m;
  for (int e = 0; e < bt.n; ++e) {
    const std::ptrdiff_t col = std::ptrdiff_t{e} * m;
    double* x = bt.x + col;
    const double* next = bt.next + col;
    Inputs(m, pl.hold, pl.kneg, pl.x0, pl.u0, pl.a, pl.b, bt.xc + col, x, bt.h + col, bt.p + e * bt.ldp,
           bt.draw + col, bt.cmd + col, bt.succ + col, bt.applied + col, bt.last + col, bt.next + col);
    if (bt.diverged[e] == 0) {
      const double* noise = bt.noise + col;
      double cost = 0.0;
      for (int i = 0; i < m; ++i) {
        x[i] = Fma(pl.w[i], noise[i], next[i]);
        const double d = x[i] - pl.x0[i];
        cost = Fma(d, pl.q[i] * d, cost);
      }
      bt.cost[e] = cost;
    } else {
      for (int i = 0; i < m; ++i) x[i] += pl.w[i] * 0.0;  // as the general path: no noise, no dynamics
    }
  }
}

}  // namespace

/// Episodes(plants, batch) compiled for each target (rl/step_kernels.cc).
#define WCS_SCALAR_STEP_DECLARE_TARGET(ns) \
  namespace ns {                           \
  void Step(const Plants& plants, const Batch& batch); \
  }
WCS_SCALAR_STEP_DECLARE_TARGET(avx512)
WCS_SCALAR_STEP_DECLARE_TARGET(avx2)
#undef WCS_SCALAR_STEP_DECLARE_TARGET

}  // namespace wcs::rl::scalar_step
