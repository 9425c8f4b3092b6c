#include "plants/cvode_integrator.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "common/check.h"

namespace wcs::plants {

void IntegratorOptions::Validate() const {
  WCS_REQUIRE(rtol > 0 && rtol < 1, "integrator.rtol must be in (0, 1), got " << rtol);
  WCS_REQUIRE(atol > 0, "integrator.atol must be > 0, got " << atol);
  WCS_REQUIRE(max_steps > 0, "integrator.max_steps must be > 0, got " << max_steps);
}

namespace {

std::string FlagName(int flag) {
  char* name = CVodeGetReturnFlagName(flag);  // malloc'ed by SUNDIALS
  std::string out = name ? name : "unknown";
  std::free(name);
  return out;
}

// Deleters for the SUNDIALS handles, so every one is released exactly once.
struct ContextDeleter {
  void operator()(SUNContext ctx) const { SUNContext_Free(&ctx); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct SolverDeleter {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct MemoryDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};
struct NonlinearSolverDeleter {
  void operator()(SUNNonlinearSolver s) const { SUNNonlinSolFree(s); }
};

}  // namespace

struct CvodeIntegrator::Impl {
  const Plant* plant = nullptr;
  std::string label;
  IntegratorOptions options;
  int n = 0;
  int q = 0;
  Vector u;  // the held input, read by the callbacks
  Matrix dfdx, dfdu;  // Jacobian workspace
  std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter> ctx;
  std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter> y;
  std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter> jac;
  std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverDeleter> ls;
  std::unique_ptr<void, MemoryDeleter> mem;
  std::string last_message;  // CVODE's own text for the last error, kept for the exception

  [[noreturn]] void Fail(const char* call, int flag, double t) const {
    std::ostringstream os;
    os << "CVODE " << call << " failed for plant '" << label << "' at t = " << t
       << " s: " << FlagName(flag) << " (flag " << flag << ")";
    if (!last_message.empty()) os << ": " << last_message;
    throw NumericalError(os.str());
  }

  void Check(const char* call, int flag) const {
    if (flag < 0) Fail(call, flag, 0.0);
  }

  // CVODE callbacks: never throw; return 0 on success, 1 (recoverable) on non-finite values.
  static int Rhs(sunrealtype, N_Vector y, N_Vector ydot, void* data) {
    auto* self = static_cast<Impl*>(data);
    const double* x = N_VGetArrayPointer(y);
    double* dx = N_VGetArrayPointer(ydot);
    self->plant->Rhs(x, self->u.data(), dx);
    for (int j = 0; j < self->n; ++j) {
      if (!std::isfinite(dx[j])) return 1;
    }
    return 0;
  }

  // CVODE reports errors through this instead of printing them; Fail() adds the text.
  static void ErrHandler(int, const char*, const char*, char* msg, void* data) {
    auto* self = static_cast<Impl*>(data);
    self->last_message = msg ? msg : "";
    for (char& c : self->last_message)
      if (c == '\n') c = ' ';
  }

  static int Jac(sunrealtype, N_Vector y, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector,
                 N_Vector) {
    auto* self = static_cast<Impl*>(data);
    self->plant->Jacobian(N_VGetArrayPointer(y), self->u.data(), self->dfdx, self->dfdu);
    for (int c = 0; c < self->n; ++c) {
      double* col = SUNDenseMatrix_Column(J, c);
      for (int r = 0; r < self->n; ++r) {
        col[r] = self->dfdx(r, c);
        if (!std::isfinite(col[r])) return 1;
      }
    }
    return 0;
  }
};

CvodeIntegrator::CvodeIntegrator(const Plant& plant, std::string label, IntegratorOptions options)
    : impl_(std::make_unique<Impl>()) {
  options.Validate();
  Impl& s = *impl_;
  s.plant = &plant;
  s.label = std::move(label);
  s.options = options;
  s.n = plant.state_dim();
  s.q = plant.input_dim();
  s.u = Vector::Zero(s.q);

  SUNContext ctx = nullptr;
  if (SUNContext_Create(nullptr, &ctx) != 0 || ctx == nullptr)
    throw NumericalError("SUNContext_Create failed for plant '" + s.label + "'");
  s.ctx.reset(ctx);
  s.y.reset(N_VNew_Serial(s.n, ctx));
  if (!s.y) throw NumericalError("N_VNew_Serial failed for plant '" + s.label + "'");
  N_VConst(0.0, s.y.get());

  const int lmm = options.method == IntegratorOptions::Method::kAdams ? CV_ADAMS : CV_BDF;
  s.mem.reset(CVodeCreate(lmm, ctx));
  if (!s.mem) throw NumericalError("CVodeCreate failed for plant '" + s.label + "'");
  void* mem = s.mem.get();
  s.Check("CVodeInit", CVodeInit(mem, &Impl::Rhs, 0.0, s.y.get()));
  s.Check("CVodeSetUserData", CVodeSetUserData(mem, &s));
  s.Check("CVodeSetErrHandlerFn", CVodeSetErrHandlerFn(mem, &Impl::ErrHandler, &s));
  s.Check("CVodeSStolerances", CVodeSStolerances(mem, options.rtol, options.atol));
  s.Check("CVodeSetMaxNumSteps", CVodeSetMaxNumSteps(mem, options.max_steps));
  s.Check("CVodeSetMaxHnilWarns", CVodeSetMaxHnilWarns(mem, -1));  // quiet: failures are thrown
  s.jac.reset(SUNDenseMatrix(s.n, s.n, ctx));
  s.ls.reset(SUNLinSol_Dense(s.y.get(), s.jac.get(), ctx));
  if (!s.jac || !s.ls) throw NumericalError("dense linear solver creation failed for plant '" + s.label + "'");
  s.Check("CVodeSetLinearSolver", CVodeSetLinearSolver(mem, s.ls.get(), s.jac.get()));
  if (plant.has_jacobian()) s.Check("CVodeSetJacFn", CVodeSetJacFn(mem, &Impl::Jac));
}

CvodeIntegrator::~CvodeIntegrator() = default;
CvodeIntegrator::CvodeIntegrator(CvodeIntegrator&&) noexcept = default;
CvodeIntegrator& CvodeIntegrator::operator=(CvodeIntegrator&&) noexcept = default;

const Plant& CvodeIntegrator::plant() const { return *impl_->plant; }

void CvodeIntegrator::Integrate(double t0, double dt, const double* u, double* x) {
  Impl& s = *impl_;
  WCS_CHECK(dt > 0, "integration interval must be > 0, got " << dt);
  for (int j = 0; j < s.q; ++j) s.u[j] = u[j];
  double* y = N_VGetArrayPointer(s.y.get());
  for (int j = 0; j < s.n; ++j) {
    if (!std::isfinite(x[j])) {
      std::ostringstream os;
      os << "non-finite state entering CVODE for plant '" << s.label << "' at t = " << t0 << " s";
      throw NumericalError(os.str());
    }
    y[j] = x[j];
  }
  void* mem = s.mem.get();
  // The held input makes f discontinuous at sample instants, so each interval is a fresh
  // initial-value problem: reinitialise (no allocation) and stop exactly at its end.
  s.last_message.clear();
  s.Check("CVodeReInit", CVodeReInit(mem, t0, s.y.get()));
  const double t1 = t0 + dt;
  s.Check("CVodeSetStopTime", CVodeSetStopTime(mem, t1));
  double t = t0;
  const int flag = CVode(mem, t1, s.y.get(), &t, CV_NORMAL);
  long nsteps = 0, nfevals = 0, njevals = 0, netf = 0, nncf = 0;
  CVodeGetNumSteps(mem, &nsteps);
  CVodeGetNumRhsEvals(mem, &nfevals);
  CVodeGetNumJacEvals(mem, &njevals);
  CVodeGetNumErrTestFails(mem, &netf);
  CVodeGetNumNonlinSolvConvFails(mem, &nncf);
  stats_.steps += nsteps;
  stats_.rhs_evals += nfevals;
  stats_.jac_evals += njevals;
  stats_.error_test_fails += netf;
  stats_.nonlinear_fails += nncf;
  if (flag < 0) s.Fail("CVode", flag, t);
  for (int j = 0; j < s.n; ++j) x[j] = y[j];
}

}  // namespace wcs::plants

namespace wcs::plants {

// --- many plants as one system ------------------------------------------------------------------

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
    const int P = static_cast<int>(self->plants.size());
    for (int c = 0; c < self->copies; ++c) {
      double* dxc = dx + static_cast<std::size_t>(c) * self->nx;
      if (!self->active[c]) {
        for (int j = 0; j < self->nx; ++j) dxc[j] = 0.0;
        continue;
      }
      const double* xc = x + static_cast<std::size_t>(c) * self->nx;
      const double* uc = self->u + static_cast<std::size_t>(c) * self->nu;
      for (int p = 0; p < P; ++p) self->plants[p]->Rhs(xc + self->x_off[p], uc + self->u_off[p], dxc + self->x_off[p]);
      for (int j = 0; j < self->nx; ++j)
        if (!std::isfinite(dxc[j])) return 1;
    }
    return 0;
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

  // N_VWrmsNorm with eight independent partial sums: the serial library's one-accumulator loop
  // was the top entry of the profile for batches of thousands of states (36% of the time).
  static sunrealtype WrmsNorm(N_Vector xv, N_Vector wv) {
    const sunindextype n = N_VGetLength_Serial(xv);
    const double* x = N_VGetArrayPointer_Serial(xv);
    const double* w = N_VGetArrayPointer_Serial(wv);
    double acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    sunindextype i = 0;
    for (; i + 8 <= n; i += 8)
      for (int k = 0; k < 8; ++k) {
        const double v = x[i + k] * w[i + k];
        acc[k] += v * v;
      }
    for (; i < n; ++i) acc[0] += (x[i] * w[i]) * (x[i] * w[i]);
    const double sum = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    return std::sqrt(sum / static_cast<double>(n));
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

  SUNContext ctx = nullptr;
  if (SUNContext_Create(nullptr, &ctx) != 0 || ctx == nullptr) throw NumericalError("SUNContext_Create failed for " + s.label);
  s.ctx.reset(ctx);
  s.y.reset(N_VNew_Serial(size, ctx));
  if (!s.y) throw NumericalError("N_VNew_Serial failed for " + s.label);
  N_VConst(0.0, s.y.get());
  s.y->ops->nvwrmsnorm = &Impl::WrmsNorm;  // CVODE's internal vectors are clones: they inherit it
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
