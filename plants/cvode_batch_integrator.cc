// The batched integrator: many plants (and copies) as one CVODE system (cvode_integrator.h).

#include "wcs/plants/cvode_integrator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <typeinfo>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "plants/cvode_handles.h"
#include "wcs/common/check.h"

#include "wcs/common/simd.h"

#if WCS_HAVE_LIBMVEC
#include <immintrin.h>
// glibc's libmvec variants of sin: SSE2 (2 lanes), AVX2 (4), AVX-512 (8), the last two called
// from functions compiled for their instruction set and chosen at run time (wcs/common/simd.h).
extern "C" __m128d _ZGVbN2v_sin(__m128d);
// The wider ones are declared with their instruction set, as clang requires of a function taking
// 256- and 512-bit vectors by value (their ABI depends on it).
extern "C" __attribute__((target("avx2"))) __m256d _ZGVdN4v_sin(__m256d);
extern "C" __attribute__((target("avx512f"))) __m512d _ZGVeN8v_sin(__m512d);
#endif

namespace wcs::plants {

using cvode::ContextDeleter;
using cvode::FlagName;
using cvode::MatrixDeleter;
using cvode::MemoryDeleter;
using cvode::NonlinearSolverDeleter;
using cvode::SolverDeleter;
using cvode::VectorDeleter;

// --- many plants as one system ------------------------------------------------------------------

namespace {

// Vector kernels for the batched state (thousands of entries). SUNDIALS' serial kernels are
// compiled for the generic target and were most of a batched Adams step (54 M instructions per
// 0.05 s interval of 300 x 10 pendulums, callgrind; 17 M with these, 2.7x the plant-steps/s);
// these are compiled with the project's flags (x86-64-v3/v4 with WCS_ARCH=auto). Entries are
// independent, so in-place use (z aliasing x or y) is safe. SUNDIALS' own fused operations
// (N_VEnableFusedOps_Serial) gave nothing: they are the same generic loops.
#if defined(__clang__)
#define WCS_INDEPENDENT_ITERATIONS _Pragma("clang loop vectorize(assume_safety)")
#elif defined(__GNUC__)
#define WCS_INDEPENDENT_ITERATIONS _Pragma("GCC ivdep")
#else
#define WCS_INDEPENDENT_ITERATIONS
#endif

inline double* Data(N_Vector v) { return N_VGetArrayPointer_Serial(v); }
inline sunindextype Length(N_Vector v) { return N_VGetLength_Serial(v); }

void OpLinearSum(sunrealtype a, N_Vector xv, sunrealtype b, N_Vector yv, N_Vector zv) {
  const sunindextype n = Length(xv);
  const double* x = Data(xv);
  const double* y = Data(yv);
  double* z = Data(zv);
  WCS_INDEPENDENT_ITERATIONS
  for (sunindextype i = 0; i < n; ++i) z[i] = a * x[i] + b * y[i];
}

void OpScale(sunrealtype c, N_Vector xv, N_Vector zv) {
  const sunindextype n = Length(xv);
  const double* x = Data(xv);
  double* z = Data(zv);
  if (c == 1.0) {
    if (z != x) std::copy(x, x + n, z);
    return;
  }
  WCS_INDEPENDENT_ITERATIONS
  for (sunindextype i = 0; i < n; ++i) z[i] = c * x[i];
}

void OpConst(sunrealtype c, N_Vector zv) {
  double* z = Data(zv);
  std::fill(z, z + Length(zv), c);
}

int OpScaleAddMulti(int nvec, sunrealtype* a, N_Vector xv, N_Vector* Y, N_Vector* Z) {
  const sunindextype n = Length(xv);
  const double* x = Data(xv);
  for (int k = 0; k < nvec; ++k) {
    const double ak = a[k];
    const double* y = Data(Y[k]);
    double* z = Data(Z[k]);
    WCS_INDEPENDENT_ITERATIONS
    for (sunindextype i = 0; i < n; ++i) z[i] = ak * x[i] + y[i];
  }
  return 0;
}

int OpScaleVectorArray(int nvec, sunrealtype* c, N_Vector* X, N_Vector* Z) {
  for (int k = 0; k < nvec; ++k) OpScale(c[k], X[k], Z[k]);
  return 0;
}

int OpLinearSumVectorArray(int nvec, sunrealtype a, N_Vector* X, sunrealtype b, N_Vector* Y, N_Vector* Z) {
  for (int k = 0; k < nvec; ++k) OpLinearSum(a, X[k], b, Y[k], Z[k]);
  return 0;
}

int OpConstVectorArray(int nvec, sunrealtype c, N_Vector* Z) {
  for (int k = 0; k < nvec; ++k) OpConst(c, Z[k]);
  return 0;
}

// z = sum_k c_k X_k; z may be one of the X_k: blocks are summed in a buffer first.
int OpLinearCombination(int nvec, sunrealtype* c, N_Vector* X, N_Vector zv) {
  const sunindextype n = Length(zv);
  double* z = Data(zv);
  constexpr sunindextype kBlock = 256;
  double acc[kBlock];
  for (sunindextype i0 = 0; i0 < n; i0 += kBlock) {
    const sunindextype len = std::min(kBlock, n - i0);
    const double* x0 = Data(X[0]) + i0;
    for (sunindextype i = 0; i < len; ++i) acc[i] = c[0] * x0[i];
    for (int k = 1; k < nvec; ++k) {
      const double ck = c[k];
      const double* xk = Data(X[k]) + i0;
      for (sunindextype i = 0; i < len; ++i) acc[i] += ck * xk[i];
    }
    std::copy(acc, acc + len, z + i0);
  }
  return 0;
}

constexpr double kEtaMaxFirstStep = 100.0;  // CVODE's default is 10^4 (see the constructor)

#if WCS_HAVE_LIBMVEC
// y[i..) = sin(x[i..)) 8 or 4 at a time while whole vectors remain; returns the next index.
__attribute__((target("avx512f"))) int SinAvx512(const double* x, double* y, int i, int n) {
  for (; i + 8 <= n; i += 8) _mm512_storeu_pd(y + i, _ZGVeN8v_sin(_mm512_loadu_pd(x + i)));
  return i;
}
__attribute__((target("avx2"))) int SinAvx2(const double* x, double* y, int i, int n) {
  for (; i + 4 <= n; i += 4) _mm256_storeu_pd(y + i, _ZGVdN4v_sin(_mm256_loadu_pd(x + i)));
  return i;
}
#endif

// y_i = sin(x_i): glibc's vector sine (libmvec, at most 4 ulp) in the widest lanes of the active
// target (8 on avx512, 4 on avx2, then 2), std::sin on the scalar target, without libmvec and
// for the remainder (none when n is a multiple of kSinPadding: then every entry goes through
// the same routine, wherever it sits). libmvec's variants of different widths may differ in the
// last bits, so the pendulums' nonlinear trajectories may too, between targets.
constexpr int kSinPadding = 8;
void SinArray(const double* x, double* y, int n) {
  int i = 0;
#if WCS_HAVE_LIBMVEC
  const simd::Target target = simd::Active();
  if (target == simd::Target::kAvx512) i = SinAvx512(x, y, i, n);
  if (target != simd::Target::kScalar) {
    i = SinAvx2(x, y, i, n);
    for (; i + 2 <= n; i += 2) _mm_storeu_pd(y + i, _ZGVbN2v_sin(_mm_loadu_pd(x + i)));
  }
#endif
  for (; i < n; ++i) y[i] = std::sin(x[i]);
}

}  // namespace

struct CvodeBatchIntegrator::Impl {
  std::vector<const Plant*> plants;
  std::vector<int> x_off, u_off;  // offsets of each plant within one column
  int nx = 0, nu = 0, copies = 0, n_max = 0;
  bool all_jacobians = true;
  std::string label;
  IntegratorOptions options;
  double weight_scale = 1.0;
  double h0 = 0.0;                    // initial step reused across intervals (0: estimate)
  const double* u = nullptr;          // the held inputs of the current interval (caller's buffer)
  std::vector<unsigned char> active;  // per column
  // Pendulums are evaluated for all columns at once (one vector sine over every angle of the
  // batch) instead of through a virtual Rhs per plant and column: the same formula as
  // PendulumPlant::Rhs, whose scalar sine and divisions were 60% of a batched Adams step once the
  // vector kernels above were in place (2x the plant-steps/s without them).
  struct Pendulum {
    int x_off, u_off;  // offsets within a column
    double g_over_l, damping_over_ml2, inv_ml2;
  };
  std::vector<Pendulum> pendulums;
  bool only_pendulums = false;  // every plant a pendulum, at x offset 2k and input offset k
  std::vector<double> pend_g_over_l, pend_damping_over_ml2, pend_inv_ml2;  // per pendulum and column
  std::vector<int> generic;          // indices of the other plants
  std::vector<double> angle, sine;   // per pendulum and column
  Matrix dfdx, dfdu;
  std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter> ctx;
  std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter> y;
  std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter> jac;
  std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverDeleter> ls;
  std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinearSolverDeleter> nls;
  std::unique_ptr<void, MemoryDeleter> mem;
  std::string last_message;

  [[noreturn]] void Fail(const char* call, int flag, double t) const {
    std::ostringstream os;
    os << "CVODE " << call << " failed for " << label << " at t = " << t << " s: " << FlagName(flag) << " (flag "
       << flag << ")";
    if (!last_message.empty()) os << ": " << last_message;
    throw NumericalError(os.str());
  }
  void Check(const char* call, int flag) const {
    if (flag < 0) Fail(call, flag, 0.0);
  }

  static int Rhs(sunrealtype, N_Vector yv, N_Vector ydot, void* data) {
    auto* self = static_cast<Impl*>(data);
    const double* x = N_VGetArrayPointer(yv);
    double* dx = N_VGetArrayPointer(ydot);
    const int C = self->copies, nx = self->nx, nu = self->nu;
    const int np = static_cast<int>(self->pendulums.size());
    const Pendulum* pds = self->pendulums.data();
    double* angle = self->angle.data();
    double* sine = self->sine.data();
    if (np > 0) {
      if (self->only_pendulums) {  // [angle, rate] pairs throughout: one flat loop
        const std::size_t total = static_cast<std::size_t>(C) * np;
        for (std::size_t j = 0; j < total; ++j) angle[j] = x[2 * j];
      } else {
        for (int c = 0; c < C; ++c) {
          const double* xc = x + static_cast<std::size_t>(c) * nx;
          double* ac = angle + static_cast<std::size_t>(c) * np;
          for (int k = 0; k < np; ++k) ac[k] = xc[pds[k].x_off];
        }
      }
      SinArray(angle, sine, static_cast<int>(self->angle.size()));  // padded: see SinArray
    }
    if (self->only_pendulums) {
      // Columns of pendulums only, [angle, rate] pairs and one input each (nx = 2 np, nu = np):
      // every run of active columns is one flat loop over its pendulums, with the parameters
      // repeated per column (pend_*), which the compiler vectorises across columns; a loop per
      // column of np = 10 pendulums left a scalar remainder and alias checks in every column.
      // The same expression as before, entry by entry, so the same bits.
      const double* gl = self->pend_g_over_l.data();
      const double* dm = self->pend_damping_over_ml2.data();
      const double* im = self->pend_inv_ml2.data();
      const double* u = self->u;
      std::uint64_t bad = 0;  // the check of AllFinite, on the values as they are computed
      for (int c0 = 0; c0 < C;) {
        if (!self->active[c0]) {
          double* dxc = dx + static_cast<std::size_t>(c0) * nx;
          for (int j = 0; j < nx; ++j) dxc[j] = 0.0;
          ++c0;
          continue;
        }
        int c1 = c0 + 1;
        while (c1 < C && self->active[c1]) ++c1;
        const std::size_t j0 = static_cast<std::size_t>(c0) * np, j1 = static_cast<std::size_t>(c1) * np;
        const double* __restrict xr = x;
        double* __restrict dxr = dx;
        for (std::size_t j = j0; j < j1; ++j) {
          const double omega = xr[2 * j + 1];
          const double alpha = gl[j] * sine[j] - dm[j] * omega + im[j] * u[j];
          dxr[2 * j] = omega;
          dxr[2 * j + 1] = alpha;
          bad |= NonFinite(omega) | NonFinite(alpha);
        }
        c0 = c1;
      }
      return bad == 0 ? 0 : 1;
    }
    // Every other plant over all columns at once (Plant::RhsBatch: expression plants run their
    // compiled tape over the whole batch), inactive columns included; those are zeroed below.
    for (int p : self->generic)
      self->plants[p]->RhsBatch(C, x + self->x_off[p], nx, self->u + self->u_off[p], nu, dx + self->x_off[p], nx);
    for (int c = 0; c < C; ++c) {
      double* dxc = dx + static_cast<std::size_t>(c) * nx;
      if (!self->active[c]) {
        for (int j = 0; j < nx; ++j) dxc[j] = 0.0;
        continue;
      }
      const double* xc = x + static_cast<std::size_t>(c) * nx;
      const double* uc = self->u + static_cast<std::size_t>(c) * nu;
      const double* sc = sine + static_cast<std::size_t>(c) * np;
      for (int k = 0; k < np; ++k) {
        const Pendulum& pd = pds[k];
        const double omega = xc[pd.x_off + 1];
        dxc[pd.x_off] = omega;
        dxc[pd.x_off + 1] = pd.g_over_l * sc[k] - pd.damping_over_ml2 * omega + pd.inv_ml2 * uc[pd.u_off];
      }
    }
    return AllFinite(dx, N_VGetLength_Serial(ydot)) ? 0 : 1;
  }

  // The pendulum kernel for `plant` if it is exactly a PendulumPlant (no subclass) and the kernel
  // reproduces its Rhs at a few states and inputs (a guard against the two formulas drifting
  // apart); otherwise the plant goes through its own Rhs.
  static bool AsPendulum(const Plant& plant, int x_off, int u_off, Pendulum* out) {
    if (typeid(plant) != typeid(PendulumPlant)) return false;
    const PendulumParams& pp = static_cast<const PendulumPlant&>(plant).params();
    const double ml2 = pp.mass * pp.length * pp.length;
    const Pendulum pd{x_off, u_off, pp.g / pp.length, pp.damping / ml2, 1.0 / ml2};
    const double samples[][3] = {{0.3, -0.7, 0.9}, {2.5, 1.3, -1.9}, {-1.2, 0.4, 0.0}, {-3.0, -2.2, 4.1}};
    for (const auto& xu : samples) {
      double ref[2];
      plant.Rhs(xu, xu + 2, ref);
      const double sine = std::sin(xu[0]);  // what SinArray gives for a single entry
      const double fast[2] = {xu[1], pd.g_over_l * sine - pd.damping_over_ml2 * xu[1] + pd.inv_ml2 * xu[2]};
      for (int j = 0; j < 2; ++j)
        if (!(std::abs(fast[j] - ref[j]) <= 1e-12 * (1.0 + std::abs(ref[j])))) return false;
    }
    *out = pd;
    return true;
  }

  // 1 if v is infinite or NaN (all exponent bits set), else 0; branch-free, so loops vectorise.
  static std::uint64_t NonFinite(double v) {
    constexpr std::uint64_t kExponent = 0x7ff0000000000000ull;
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    return static_cast<std::uint64_t>((bits & kExponent) == kExponent);
  }
  static bool AllFinite(const double* v, sunindextype n) {
    std::uint64_t bad = 0;
    for (sunindextype i = 0; i < n; ++i) bad |= NonFinite(v[i]);
    return bad == 0;
  }

  static int Jac(sunrealtype, N_Vector yv, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(data);
    const double* x = N_VGetArrayPointer(yv);
    const int P = static_cast<int>(self->plants.size());
    for (int c = 0; c < self->copies; ++c) {
      if (!self->active[c]) continue;  // zero rows: CVODE zeroes J before calling
      const double* xc = x + static_cast<std::size_t>(c) * self->nx;
      const double* uc = self->u + static_cast<std::size_t>(c) * self->nu;
      for (int p = 0; p < P; ++p) {
        const int n = self->plants[p]->state_dim();
        self->plants[p]->Jacobian(xc + self->x_off[p], uc + self->u_off[p], self->dfdx, self->dfdu);
        const sunindextype base = static_cast<sunindextype>(c) * self->nx + self->x_off[p];
        for (int jc = 0; jc < n; ++jc) {
          double* col = SUNBandMatrix_Column(J, base + jc);
          for (int r = 0; r < n; ++r) {
            const double v = self->dfdx(r, jc);
            if (!std::isfinite(v)) return 1;
            SM_COLUMN_ELEMENT_B(col, base + r, base + jc) = v;
          }
        }
      }
    }
    return 0;
  }

  // N_VWrmsNorm with 32 independent partial sums (four 8-lane or eight 4-lane accumulators, so
  // the loop is not bound by the latency of one chain of adds): the serial library's
  // one-accumulator loop was the top entry of the profile for batches of thousands of states.
  static sunrealtype WrmsNorm(N_Vector xv, N_Vector wv) {
    constexpr int kLanes = 32;
    const sunindextype n = N_VGetLength_Serial(xv);
    const double* x = N_VGetArrayPointer_Serial(xv);
    const double* w = N_VGetArrayPointer_Serial(wv);
    double acc[kLanes] = {};
    sunindextype i = 0;
    for (; i + kLanes <= n; i += kLanes)
      for (int k = 0; k < kLanes; ++k) {
        const double v = x[i + k] * w[i + k];
        acc[k] += v * v;
      }
    for (; i < n; ++i) acc[0] += (x[i] * w[i]) * (x[i] * w[i]);
    for (int width = kLanes / 2; width > 0; width /= 2)
      for (int k = 0; k < width; ++k) acc[k] += acc[k + width];
    return std::sqrt(acc[0] / static_cast<double>(n));
  }

  // Error weights 1 / (rtol |y| + atol), scaled so the WRMS norm bounds every plant's own norm.
  static int Weights(N_Vector yv, N_Vector ewt, void* data) {
    auto* self = static_cast<Impl*>(data);
    const double* yy = N_VGetArrayPointer(yv);
    double* w = N_VGetArrayPointer(ewt);
    const sunindextype n = N_VGetLength(yv);
    for (sunindextype i = 0; i < n; ++i) w[i] = self->weight_scale / (self->options.rtol * std::abs(yy[i]) + self->options.atol);
    return 0;
  }

  static void ErrHandler(int, const char*, const char*, char* msg, void* data) {
    auto* self = static_cast<Impl*>(data);
    self->last_message = msg ? msg : "";
    for (char& ch : self->last_message)
      if (ch == '\n') ch = ' ';
  }
};

CvodeBatchIntegrator::CvodeBatchIntegrator(std::vector<const Plant*> plants, int copies, std::string label,
                                           IntegratorOptions options)
    : impl_(std::make_unique<Impl>()) {
  options.Validate();
  WCS_CHECK(!plants.empty() && copies > 0, "batch integrator needs plants and columns");
  Impl& s = *impl_;
  s.plants = std::move(plants);
  s.copies = copies;
  s.label = std::move(label);
  s.options = options;
  for (const Plant* p : s.plants) {
    s.x_off.push_back(s.nx);
    s.u_off.push_back(s.nu);
    s.nx += p->state_dim();
    s.nu += p->input_dim();
    s.n_max = std::max(s.n_max, p->state_dim());
    s.all_jacobians = s.all_jacobians && p->has_jacobian();
  }
  const sunindextype size = static_cast<sunindextype>(s.nx) * copies;
  s.weight_scale = std::sqrt(static_cast<double>(size) / s.n_max);
  s.active.assign(copies, 0);
  for (int p = 0; p < static_cast<int>(s.plants.size()); ++p) {
    Impl::Pendulum pd{};
    if (Impl::AsPendulum(*s.plants[p], s.x_off[p], s.u_off[p], &pd))
      s.pendulums.push_back(pd);
    else
      s.generic.push_back(p);
  }
  s.only_pendulums = s.generic.empty();
  for (std::size_t k = 0; k < s.pendulums.size(); ++k) {
    const Impl::Pendulum& pd = s.pendulums[k];
    s.only_pendulums = s.only_pendulums && pd.x_off == static_cast<int>(2 * k) && pd.u_off == static_cast<int>(k);
  }
  if (s.only_pendulums) {  // the parameters once per pendulum and column (the Rhs's flat loop)
    for (int c = 0; c < copies; ++c)
      for (const Impl::Pendulum& pd : s.pendulums) {
        s.pend_g_over_l.push_back(pd.g_over_l);
        s.pend_damping_over_ml2.push_back(pd.damping_over_ml2);
        s.pend_inv_ml2.push_back(pd.inv_ml2);
      }
  }
  const std::size_t angles = static_cast<std::size_t>(copies) * s.pendulums.size();
  s.angle.assign((angles + kSinPadding - 1) / kSinPadding * kSinPadding, 0.0);
  s.sine.assign(s.angle.size(), 0.0);

  SUNContext ctx = nullptr;
  if (SUNContext_Create(nullptr, &ctx) != 0 || ctx == nullptr) throw NumericalError("SUNContext_Create failed for " + s.label);
  s.ctx.reset(ctx);
  s.y.reset(N_VNew_Serial(size, ctx));
  if (!s.y) throw NumericalError("N_VNew_Serial failed for " + s.label);
  N_VConst(0.0, s.y.get());
  // CVODE's internal vectors (and the fixed-point solver's) are clones of y: they inherit these.
  N_Vector_Ops ops = s.y->ops;
  ops->nvwrmsnorm = &Impl::WrmsNorm;
  ops->nvlinearsum = &OpLinearSum;
  ops->nvscale = &OpScale;
  ops->nvconst = &OpConst;
  ops->nvscaleaddmulti = &OpScaleAddMulti;
  ops->nvscalevectorarray = &OpScaleVectorArray;
  ops->nvlinearsumvectorarray = &OpLinearSumVectorArray;
  ops->nvconstvectorarray = &OpConstVectorArray;
  ops->nvlinearcombination = &OpLinearCombination;
  const bool adams = options.method == IntegratorOptions::Method::kAdams;
  s.mem.reset(CVodeCreate(adams ? CV_ADAMS : CV_BDF, ctx));
  if (!s.mem) throw NumericalError("CVodeCreate failed for " + s.label);
  void* mem = s.mem.get();
  s.Check("CVodeInit", CVodeInit(mem, &Impl::Rhs, 0.0, s.y.get()));
  s.Check("CVodeSetUserData", CVodeSetUserData(mem, &s));
  s.Check("CVodeSetErrHandlerFn", CVodeSetErrHandlerFn(mem, &Impl::ErrHandler, &s));
  s.Check("CVodeWFtolerances", CVodeWFtolerances(mem, &Impl::Weights));
  s.Check("CVodeSetMaxNumSteps", CVodeSetMaxNumSteps(mem, options.max_steps));
  s.Check("CVodeSetMaxHnilWarns", CVodeSetMaxHnilWarns(mem, -1));
  // Adams: every interval restarts at order 1 from the work unit's first step h0 (often far
  // smaller than order 1 allows). With CVODE's default first-step growth (up to 10^4 h0) the
  // second step jumped to the order-1 limit and the order increases that followed failed the
  // error test about twice per interval, each failure costing right-hand sides and a deferred
  // step. At 100 the early steps stay small enough to converge in one fixed-point iteration while
  // the order climbs (the climb takes as many steps either way): 21 instead of 27 right-hand
  // sides per 0.05 s interval of the pendulum benchmark, no error-test failures, same step count,
  // per-plant errors unchanged or smaller (cvode_batch_test). BDF gained 3% and its worst plant
  // error moved both ways, so it keeps CVODE's default.
  if (adams) s.Check("CVodeSetEtaMaxFirstStep", CVodeSetEtaMaxFirstStep(mem, kEtaMaxFirstStep));
  if (adams) {
    s.nls.reset(SUNNonlinSol_FixedPoint(s.y.get(), 0, ctx));
    if (!s.nls) throw NumericalError("fixed-point solver creation failed for " + s.label);
    s.Check("CVodeSetNonlinearSolver", CVodeSetNonlinearSolver(mem, s.nls.get()));
  } else {
    const sunindextype band = s.n_max - 1;
    s.jac.reset(SUNBandMatrix(size, band, band, ctx));
    s.ls.reset(SUNLinSol_Band(s.y.get(), s.jac.get(), ctx));
    if (!s.jac || !s.ls) throw NumericalError("band linear solver creation failed for " + s.label);
    s.Check("CVodeSetLinearSolver", CVodeSetLinearSolver(mem, s.ls.get(), s.jac.get()));
    if (s.all_jacobians) s.Check("CVodeSetJacFn", CVodeSetJacFn(mem, &Impl::Jac));
  }
}

CvodeBatchIntegrator::~CvodeBatchIntegrator() = default;
CvodeBatchIntegrator::CvodeBatchIntegrator(CvodeBatchIntegrator&&) noexcept = default;
CvodeBatchIntegrator& CvodeBatchIntegrator::operator=(CvodeBatchIntegrator&&) noexcept = default;

void CvodeBatchIntegrator::ForgetHistory() { impl_->h0 = 0.0; }

void CvodeBatchIntegrator::Integrate(double t0, double dt, const double* u, double* x, const unsigned char* skip,
                                     int columns) {
  Impl& s = *impl_;
  WCS_CHECK(dt > 0, "integration interval must be > 0, got " << dt);
  WCS_CHECK(columns >= 0 && columns <= s.copies, "batch of " << columns << " columns exceeds " << s.copies);
  double* y = N_VGetArrayPointer(s.y.get());
  bool any = false;
  for (int c = 0; c < s.copies; ++c) {
    s.active[c] = c < columns && !skip[c];
    double* yc = y + static_cast<std::size_t>(c) * s.nx;
    const double* xc = x + static_cast<std::size_t>(c) * s.nx;
    for (int j = 0; j < s.nx; ++j) {
      if (s.active[c] && !std::isfinite(xc[j])) {
        std::ostringstream os;
        os << "non-finite state entering CVODE for " << s.label << " (column " << c << ") at t = " << t0 << " s";
        throw NumericalError(os.str());
      }
      yc[j] = s.active[c] ? xc[j] : 0.0;
    }
    any = any || s.active[c];
  }
  if (!any) return;
  s.u = u;
  void* mem = s.mem.get();
  s.last_message.clear();
  s.Check("CVodeReInit", CVodeReInit(mem, t0, s.y.get()));
  // The first step CVODE chose for the previous interval of this batch (0: let it estimate).
  s.Check("CVodeSetInitStep", CVodeSetInitStep(mem, s.h0));
  const double t1 = t0 + dt;
  s.Check("CVodeSetStopTime", CVodeSetStopTime(mem, t1));
  double t = t0;
  const int flag = CVode(mem, t1, s.y.get(), &t, CV_NORMAL);
  long nsteps = 0, nfevals = 0, njevals = 0, netf = 0, nncf = 0;
  CVodeGetNumSteps(mem, &nsteps);
  CVodeGetNumRhsEvals(mem, &nfevals);
  if (flag >= 0 && s.h0 == 0.0) CVodeGetActualInitStep(mem, &s.h0);
  if (s.ls) CVodeGetNumJacEvals(mem, &njevals);
  CVodeGetNumErrTestFails(mem, &netf);
  CVodeGetNumNonlinSolvConvFails(mem, &nncf);
  stats_.steps += nsteps;
  stats_.rhs_evals += nfevals;
  stats_.jac_evals += njevals;
  stats_.error_test_fails += netf;
  stats_.nonlinear_fails += nncf;
  if (flag < 0) s.Fail("CVode", flag, t);
  for (int c = 0; c < columns; ++c) {
    if (!s.active[c]) continue;
    const double* yc = y + static_cast<std::size_t>(c) * s.nx;
    double* xc = x + static_cast<std::size_t>(c) * s.nx;
    for (int j = 0; j < s.nx; ++j) xc[j] = yc[j];
  }
}

}  // namespace wcs::plants
