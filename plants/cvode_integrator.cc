// The single-plant CVODE integrator (cvode_integrator.h); the batched one is cvode_batch_integrator.cc.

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

namespace wcs::plants {

void IntegratorOptions::Validate() const {
  WCS_REQUIRE_AT("rtol", rtol > 0 && rtol < 1, "expected a number in (0, 1), got " << ShortestNumber(rtol));
  WCS_REQUIRE_AT("atol", atol > 0, "expected a number > 0, got " << ShortestNumber(atol));
  WCS_REQUIRE_AT("max_steps", max_steps > 0, "expected an integer >= 1, got " << max_steps);
}

using cvode::ContextDeleter;
using cvode::FlagName;
using cvode::MatrixDeleter;
using cvode::MemoryDeleter;
using cvode::NonlinearSolverDeleter;
using cvode::SolverDeleter;
using cvode::VectorDeleter;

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
