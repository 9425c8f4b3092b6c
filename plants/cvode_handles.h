#pragma once
// Internal to the CVODE integrators (cvode_integrator.cc, cvode_batch_integrator.cc): CVODE's
// flag names and owning deleters for the SUNDIALS handles, so every one is released exactly once.

#include <cstdlib>
#include <string>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nonlinearsolver.h>

namespace wcs::plants::cvode {

/// CVODE's name of a return flag ("CV_TOO_MUCH_WORK"), "unknown" when it has none.
inline std::string FlagName(int flag) {
  char* name = CVodeGetReturnFlagName(flag);  // malloc'ed by SUNDIALS
  std::string out = name ? name : "unknown";
  std::free(name);
  return out;
}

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

}  // namespace wcs::plants::cvode
