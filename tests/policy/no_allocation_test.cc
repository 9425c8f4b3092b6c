// Checks that the batched inner-loop calls do not touch the heap once their buffers are sized.
// This target compiles policy/mlp.cc and policy/gaussian_softmax.cc itself with
// EIGEN_RUNTIME_NO_MALLOC (and assertions on), so any Eigen heap allocation inside them aborts.
//
// Scope: our code (workspace reuse, no temporaries in expressions). Eigen's GEMM packs its operands
// into blocks of kc x mc and kc x nc doubles and puts them on the heap when a block exceeds
// EIGEN_STACK_ALLOCATION_LIMIT (128 KiB); with 64-unit layers that happens for N > 256 (the
// weight-gradient products have depth N). That is a fixed two buffers per product call, not per
// sample, so the batch sizes here stay at or below 256, where every block fits on the stack.

#ifndef EIGEN_RUNTIME_NO_MALLOC
#error "no_allocation_test must be built with EIGEN_RUNTIME_NO_MALLOC (see tests/policy/CMakeLists.txt)"
#endif

#include <gtest/gtest.h>

#include "wcs/policy/gaussian_softmax.h"
#include "wcs/policy/mlp.h"

namespace wcs::policy {
namespace {

// Turns Eigen's heap check on for its lifetime.
class NoMalloc {
 public:
  NoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
};

// The check itself is live: an allocation under the guard aborts (so the test below means something).
TEST(NoAllocationCheck, AbortsOnAnEigenHeapAllocation) {
  EXPECT_DEATH(
      {
        NoMalloc guard;
        Matrix m(40, 40);
        m.setZero();
      },
      "");
}

TEST(Mlp, ForwardAndBackwardDoNotAllocateWhenTheBatchSizeRepeats) {
  // The paper-clean shape: d_in = 15 states + 15 fadings, k = 16 logits, 2 x 64 hidden.
  Mlp net(Mlp::LayerSizes(30, 16));
  net.Initialize({MlpInitScheme::kHeUniform, 1, 0.01});
  GaussianSoftmaxOptions o;
  o.m = 15;
  o.p_max = 6.0;
  o.unused_power_logit = true;
  const GaussianSoftmaxHead head(o);
  for (Eigen::Index N : {1, 200}) {
    const Matrix X = Matrix::Constant(30, N, 0.3), Z = Matrix::Constant(16, N, 0.1);
    const Vector log_std = Vector::Zero(16), w = Vector::Ones(N);
    Matrix dX, p(15, N), a(16, N), dmu(16, N), dls(16, 1);
    Vector grad(net.num_params()), lp(N);
    MlpWorkspace ws;
    net.Forward(X, &ws);  // sizes the workspace
    net.Backward(Z, &ws, grad, &dX);
    {
      NoMalloc guard;
      const Matrix& Y = net.Forward(X, &ws);
      head.Sample(Y, log_std, Z, a);
      head.Power(a, p);
      head.LogProb(a, Y, log_std, lp);
      head.LogProbGradient(a, Y, log_std, w, dmu, dls);
      net.Backward(dmu, &ws, grad, &dX);
      net.Backward(dmu, &ws, grad, nullptr, /*accumulate=*/true);
    }
    EXPECT_TRUE(grad.allFinite());
  }
}

}  // namespace
}  // namespace wcs::policy
