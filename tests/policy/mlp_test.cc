#include "wcs/policy/mlp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "tests/support/test_support.h"
#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::policy {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using wcs::testing::RelativeError;

// Standard-normal matrix from the test purpose's stream `tag`.
MatrixXd RandomMatrix(Eigen::Index rows, Eigen::Index cols, std::uint64_t tag) {
  random::RandomStream rng(12345, random::Purpose::kTest, tag, 0);
  MatrixXd out(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j) {
    for (Eigen::Index i = 0; i < rows; ++i) out(i, j) = rng.Normal();
  }
  return out;
}

// A small 3-5-4-2 net with random weights and (non-zero) random biases.
Mlp SmallNet() {
  Mlp net({3, 5, 4, 2});
  net.set_params(RandomMatrix(net.num_params(), 1, 1));
  return net;
}

// Scalar test loss L(Y) = sum(C .* Y) + ||Y||^2 / 2, so dL/dY = C + Y.
double Loss(const MatrixXd& Y, const MatrixXd& C) {
  return (C.array() * Y.array()).sum() + 0.5 * Y.squaredNorm();
}

// The net is piecewise linear in any single parameter or input and the loss is quadratic in Y,
// so a central difference is exact up to rounding (unless a step crosses a ReLU kink, which the
// fixed random data avoid); h = 1e-5 keeps the rounding error near 1e-11.
constexpr double kStep = 1e-5;
// Backprop and finite differences must agree to this relative error (brief: < 1e-6).
constexpr double kGradientTolerance = 1e-6;

TEST(Mlp, BackpropMatchesFiniteDifferences) {
  Mlp net = SmallNet();
  const MatrixXd X = RandomMatrix(3, 7, 2);
  const MatrixXd C = RandomMatrix(2, 7, 3);
  MlpWorkspace ws;
  const MatrixXd Y = net.Forward(X, &ws);
  VectorXd grad(net.num_params());
  net.Backward(C + Y, &ws, grad);

  VectorXd fd(net.num_params());
  MlpWorkspace fd_ws;
  for (Eigen::Index i = 0; i < net.num_params(); ++i) {
    const double saved = net.params()[i];
    net.mutable_params()[i] = saved + kStep;
    const double up = Loss(net.Forward(X, &fd_ws), C);
    net.mutable_params()[i] = saved - kStep;
    const double down = Loss(net.Forward(X, &fd_ws), C);
    net.mutable_params()[i] = saved;
    fd[i] = (up - down) / (2 * kStep);
  }
  const double error = RelativeError(grad, fd);
  std::printf("parameter gradient relative error: %.3e (max abs diff %.3e)\n", error,
              (grad - fd).cwiseAbs().maxCoeff());
  EXPECT_LT(error, kGradientTolerance);
  // Every entry, not only the norm: each layer's block must be right.
  for (Eigen::Index i = 0; i < net.num_params(); ++i) {
    EXPECT_NEAR(grad[i], fd[i], kGradientTolerance * std::max(1.0, std::abs(fd[i]))) << "parameter " << i;
  }
}

TEST(Mlp, InputGradientMatchesFiniteDifferences) {
  const Mlp net = SmallNet();
  MatrixXd X = RandomMatrix(3, 7, 4);
  const MatrixXd C = RandomMatrix(2, 7, 5);
  MlpWorkspace ws;
  const MatrixXd Y = net.Forward(X, &ws);
  VectorXd grad(net.num_params());
  MatrixXd dX;
  net.Backward(C + Y, &ws, grad, &dX);
  ASSERT_EQ(dX.rows(), 3);
  ASSERT_EQ(dX.cols(), 7);

  MatrixXd fd(3, 7);
  MlpWorkspace fd_ws;
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const double saved = X(i, j);
      X(i, j) = saved + kStep;
      const double up = Loss(net.Forward(X, &fd_ws), C);
      X(i, j) = saved - kStep;
      const double down = Loss(net.Forward(X, &fd_ws), C);
      X(i, j) = saved;
      fd(i, j) = (up - down) / (2 * kStep);
    }
  }
  const double error = RelativeError(dX, fd);
  std::printf("input gradient relative error: %.3e\n", error);
  EXPECT_LT(error, kGradientTolerance);
}

TEST(Mlp, BackwardAccumulatesWhenAsked) {
  const Mlp net = SmallNet();
  const MatrixXd X = RandomMatrix(3, 6, 6);
  const MatrixXd G = RandomMatrix(2, 6, 7);
  MlpWorkspace ws;
  net.Forward(X, &ws);
  VectorXd once(net.num_params());
  net.Backward(G, &ws, once);
  VectorXd twice = once;
  net.Backward(G, &ws, twice, nullptr, /*accumulate=*/true);
  EXPECT_LT(RelativeError(twice, 2.0 * once), 1e-15);
  // The batch gradient is the sum of the per-column gradients.
  VectorXd sum = VectorXd::Zero(net.num_params()), one(net.num_params());
  MlpWorkspace col_ws;
  for (Eigen::Index n = 0; n < X.cols(); ++n) {
    net.Forward(X.col(n), &col_ws);
    net.Backward(G.col(n), &col_ws, one);
    sum += one;
  }
  EXPECT_LT(RelativeError(once, sum), 1e-13);
}

TEST(Mlp, BackwardFromStoredActivationsMatchesFiniteDifferences) {
  // The trainer's path: activations of two Forward calls stored side by side in one matrix per
  // layer, backpropagated in one call through views (no copy into a workspace).
  Mlp net = SmallNet();
  const MatrixXd X = RandomMatrix(3, 9, 12);
  const MatrixXd C = RandomMatrix(2, 9, 13);
  std::vector<MatrixXd> store(net.layer_sizes().size());
  for (std::size_t l = 0; l < store.size(); ++l) store[l].resize(net.layer_sizes()[l], 9);
  MlpWorkspace ws;
  for (auto [first, count] : {std::pair{0, 4}, std::pair{4, 5}}) {
    net.Forward(X.middleCols(first, count), &ws);
    for (std::size_t l = 0; l < store.size(); ++l) store[l].middleCols(first, count) = ws.activations[l];
  }
  Mlp::ActivationViews views;
  for (const MatrixXd& a : store) views.emplace_back(a.data(), a.rows(), a.cols());
  VectorXd grad(net.num_params());
  MatrixXd dX;
  MlpWorkspace other;
  net.BackwardFrom(views, C + store.back(), &other, grad, &dX);
  VectorXd fd(net.num_params());
  MlpWorkspace fd_ws;
  for (Eigen::Index i = 0; i < net.num_params(); ++i) {
    const double saved = net.params()[i];
    net.mutable_params()[i] = saved + kStep;
    const double up = Loss(net.Forward(X, &fd_ws), C);
    net.mutable_params()[i] = saved - kStep;
    const double down = Loss(net.Forward(X, &fd_ws), C);
    net.mutable_params()[i] = saved;
    fd[i] = (up - down) / (2 * kStep);
  }
  EXPECT_LT(RelativeError(grad, fd), kGradientTolerance);
  // And exactly what Backward gives from a workspace holding one Forward of the whole batch.
  VectorXd ref(net.num_params());
  MatrixXd dX_ref;
  const MatrixXd Y = net.Forward(X, &fd_ws);
  net.Backward(C + Y, &fd_ws, ref, &dX_ref);
  EXPECT_LT(RelativeError(grad, ref), 1e-14);
  EXPECT_LT(RelativeError(dX, dX_ref), 1e-14);
  // A view of the wrong shape is refused.
  Mlp::ActivationViews bad(views.begin(), views.end() - 1);
  EXPECT_ANY_THROW(net.BackwardFrom(bad, C, &other, grad));
}

TEST(Mlp, ForwardIntoColumnBlocksEqualsForwardToTheBit) {
  // The rollout's path: each step's forward pass writes its activations into its column block of
  // one store per layer. It must be Forward's arithmetic exactly, in both precisions, whether the
  // input is copied in or already sits in the store's layer 0.
  for (const MlpPrecision precision : {MlpPrecision::kFloat64, MlpPrecision::kFloat32}) {
    Mlp net(Mlp::LayerSizes(21, 10));
    net.Initialize({MlpInitScheme::kHeUniform, 5, 0.5});
    net.set_params(net.params() + 0.1 * RandomMatrix(net.num_params(), 1, 30));  // non-zero biases
    net.set_precision(precision);
    const bool single = precision == MlpPrecision::kFloat32;
    const MatrixXd X = RandomMatrix(21, 37, 31);
    const std::vector<int>& sizes = net.layer_sizes();
    std::vector<MatrixXd> store(sizes.size());
    std::vector<Eigen::MatrixXf> store_f(single ? sizes.size() : 0);
    for (std::size_t l = 0; l < sizes.size(); ++l) {
      store[l] = MatrixXd::Constant(sizes[l], 37, std::nan(""));
      if (single) store_f[l] = Eigen::MatrixXf::Constant(sizes[l], 37, std::nanf(""));
    }
    for (auto [first, count] : {std::pair{0, 16}, std::pair{16, 21}}) {
      Mlp::ActivationSink sink;
      for (MatrixXd& a : store) sink.d.emplace_back(a.data() + first * a.rows(), a.rows(), count);
      for (Eigen::MatrixXf& a : store_f) sink.f.emplace_back(a.data() + first * a.rows(), a.rows(), count);
      if (first == 0) {
        net.ForwardInto(X.middleCols(first, count), sink);  // input copied (or cast) in
      } else if (!single) {
        sink.d[0] = X.middleCols(first, count);  // input already in place
        net.ForwardInto(sink.d[0], sink);
      } else {
        net.ForwardInto(X.middleCols(first, count), sink);
      }
    }
    MlpWorkspace ws;
    const MatrixXd Y = net.Forward(X, &ws);
    EXPECT_EQ(store.back(), Y);
    for (std::size_t l = 0; l < sizes.size(); ++l) {
      if (single) EXPECT_EQ(store_f[l], ws.activations_f[l]) << "layer " << l;
      else EXPECT_EQ(store[l], ws.activations[l]) << "layer " << l;
    }
    // A sink of the wrong shape is refused.
    Mlp::ActivationSink bad;
    for (MatrixXd& a : store) bad.d.emplace_back(a.data(), a.rows(), 5);
    for (Eigen::MatrixXf& a : store_f) bad.f.emplace_back(a.data(), a.rows(), 5);
    EXPECT_ANY_THROW(net.ForwardInto(X.leftCols(6), bad));
    bad.d.pop_back();
    EXPECT_ANY_THROW(net.ForwardInto(X.leftCols(5), bad));
  }
}

TEST(Mlp, SinglePrecisionAgreesWithDoubleToFloatRounding) {
  // The paper-noisy network (21-64-64-10) on a 50-sample batch: the float32 passes against the
  // float64 ones (themselves checked against finite differences above). Rounding of float
  // (2^-24 = 6e-8) accumulated over sums of 64 terms stays far below 1e-4.
  Mlp dbl(Mlp::LayerSizes(21, 10));
  dbl.Initialize({MlpInitScheme::kHeUniform, 3, 1.0});
  Mlp sgl = dbl;
  sgl.set_precision(MlpPrecision::kFloat32);
  const MatrixXd X = RandomMatrix(21, 50, 21);
  const MatrixXd G = RandomMatrix(10, 50, 22);
  MlpWorkspace wd, ws;
  const MatrixXd Yd = dbl.Forward(X, &wd);
  const MatrixXd Ys = sgl.Forward(X, &ws);
  EXPECT_LT(RelativeError(Ys, Yd), 1e-5);
  EXPECT_GT(RelativeError(Ys, Yd), 0.0);  // really computed in single precision
  VectorXd gd(dbl.num_params()), gs(sgl.num_params());
  MatrixXd dXd, dXs;
  dbl.Backward(G, &wd, gd, &dXd);
  sgl.Backward(G, &ws, gs, &dXs);
  EXPECT_LT(RelativeError(gs, gd), 1e-4);
  EXPECT_LT(RelativeError(dXs, dXd), 1e-4);
  // Stored single-precision activations give exactly the workspace's result.
  Mlp::ActivationViewsF views;
  for (const Eigen::MatrixXf& a : ws.activations_f) views.emplace_back(a.data(), a.rows(), a.cols());
  VectorXd gv(sgl.num_params());
  MlpWorkspace other;
  sgl.BackwardFrom(views, G, &other, gv);
  EXPECT_EQ(gv, gs);
  // Double views are refused by a single-precision network and vice versa.
  Mlp::ActivationViews dviews;
  for (const MatrixXd& a : wd.activations) dviews.emplace_back(a.data(), a.rows(), a.cols());
  EXPECT_ANY_THROW(sgl.BackwardFrom(dviews, G, &other, gv));
  EXPECT_ANY_THROW(dbl.BackwardFrom(views, G, &other, gv));
  // set_params reaches the single-precision copy.
  sgl.set_params(2.0 * dbl.params());
  dbl.set_params(2.0 * dbl.params());
  EXPECT_LT(RelativeError(sgl.Forward(X, &ws), dbl.Forward(X, &wd)), 1e-5);
}

TEST(Mlp, ShapesAndParameterLayoutFollowThePapersOrder) {
  const Mlp net = SmallNet();
  EXPECT_EQ(net.input_dim(), 3);
  EXPECT_EQ(net.output_dim(), 2);
  EXPECT_EQ(net.num_layers(), 3);
  EXPECT_EQ(net.num_params(), 5 * (3 + 1) + 4 * (5 + 1) + 2 * (4 + 1));
  EXPECT_EQ(Mlp::NumParams({3, 5, 4, 2}), net.num_params());
  // theta = [vec(W_1); b_1; vec(W_2); b_2; vec(W_3); b_3].
  EXPECT_EQ(net.weight_offset(0), 0);
  EXPECT_EQ(net.bias_offset(0), 15);
  EXPECT_EQ(net.weight_offset(1), 20);
  EXPECT_EQ(net.bias_offset(1), 40);
  EXPECT_EQ(net.weight_offset(2), 44);
  EXPECT_EQ(net.bias_offset(2), 52);
  EXPECT_EQ(net.weight(1).rows(), 4);
  EXPECT_EQ(net.weight(1).cols(), 5);
  EXPECT_EQ(net.weight(1)(1, 0), net.params()[21]);  // column-major

  // The forward pass is the documented formula evaluated with the layer views.
  const MatrixXd X = RandomMatrix(3, 4, 8);
  MlpWorkspace ws;
  const MatrixXd& Y = net.Forward(X, &ws);
  ASSERT_EQ(Y.rows(), 2);
  ASSERT_EQ(Y.cols(), 4);
  const MatrixXd z1 = ((net.weight(0) * X).colwise() + net.bias(0)).cwiseMax(0.0);
  const MatrixXd z2 = ((net.weight(1) * z1).colwise() + net.bias(1)).cwiseMax(0.0);
  const MatrixXd expected = (net.weight(2) * z2).colwise() + net.bias(2);
  EXPECT_LT(RelativeError(Y, expected), 1e-15);
  EXPECT_EQ(&Y, &ws.output());
  EXPECT_EQ(ws.batch_size(), 4);
}

TEST(Mlp, WorkspaceIsReusableAcrossBatchSizes) {
  const Mlp net = SmallNet();
  const MatrixXd X = RandomMatrix(3, 9, 9);
  MlpWorkspace ws;
  const MatrixXd full = net.Forward(X, &ws);
  const MatrixXd part = net.Forward(X.leftCols(2), &ws);
  EXPECT_EQ(ws.batch_size(), 2);
  EXPECT_LT(RelativeError(part, full.leftCols(2)), 1e-15);
  const double* data = ws.activations[1].data();
  net.Forward(X.rightCols(2), &ws);
  EXPECT_EQ(ws.activations[1].data(), data) << "same N must reuse the buffers";
  EXPECT_LT(RelativeError(ws.output(), full.rightCols(2)), 1e-15);
}

TEST(Mlp, DefaultHiddenLayersAreTwoOf64) {
  EXPECT_EQ(Mlp::LayerSizes(25, 15), (std::vector<int>{25, 64, 64, 15}));
  EXPECT_EQ(Mlp::LayerSizes(2, 1, {8}), (std::vector<int>{2, 8, 1}));
}

TEST(Mlp, InitialisationIsDeterministicBySeed) {
  const std::vector<int> sizes{6, 16, 16, 4};
  for (MlpInitScheme scheme : {MlpInitScheme::kHeUniform, MlpInitScheme::kHeNormal}) {
    Mlp a(sizes), b(sizes), c(sizes);
    a.Initialize({scheme, 7, 1.0});
    b.Initialize({scheme, 7, 1.0});
    c.Initialize({scheme, 8, 1.0});
    EXPECT_EQ(a.params(), b.params());
    EXPECT_GT((a.params() - c.params()).norm(), 1.0);
    for (int l = 0; l < a.num_layers(); ++l) EXPECT_EQ(a.bias(l).norm(), 0.0) << "layer " << l;

    // The last-layer scale multiplies the last weights only.
    Mlp scaled(sizes);
    scaled.Initialize({scheme, 7, 0.01});
    const int last = a.num_layers() - 1;
    for (int l = 0; l < last; ++l) EXPECT_EQ(MatrixXd(scaled.weight(l)), MatrixXd(a.weight(l)));
    EXPECT_LT(RelativeError(scaled.weight(last), 0.01 * a.weight(last)), 1e-15);
  }
}

TEST(Mlp, HeInitialisationHasVarianceTwoOverFanIn) {
  for (MlpInitScheme scheme : {MlpInitScheme::kHeUniform, MlpInitScheme::kHeNormal}) {
    Mlp net({64, 256, 1});
    net.Initialize({scheme, 3, 1.0});
    const auto W = net.weight(0);
    const double n = static_cast<double>(W.size());
    const double mean = W.mean();
    const double var = (W.array() - mean).square().sum() / (n - 1);
    const double expected_var = 2.0 / 64;
    // Fourth central moment: 9/5 sigma^4 (uniform), 3 sigma^4 (normal).
    const double mu4 = (scheme == MlpInitScheme::kHeUniform ? 1.8 : 3.0) * expected_var * expected_var;
    EXPECT_NEAR(mean, 0.0, 4.0 * std::sqrt(expected_var / n));
    EXPECT_NEAR(var, expected_var, 4.0 * std::sqrt((mu4 - expected_var * expected_var) / n));
    if (scheme == MlpInitScheme::kHeUniform) {
      EXPECT_LE(W.cwiseAbs().maxCoeff(), std::sqrt(6.0 / 64));
    }
  }
}

TEST(Mlp, RoundTripsThroughLayerSizesAndParameters) {
  Mlp net({4, 8, 3});
  net.Initialize({MlpInitScheme::kHeNormal, 11, 0.5});
  const Mlp copy(net.layer_sizes(), net.params());
  const MatrixXd X = RandomMatrix(4, 5, 10);
  MlpWorkspace ws1, ws2;
  EXPECT_EQ(net.Forward(X, &ws1), copy.Forward(X, &ws2));
}

TEST(Mlp, RejectsBadSizesAndShapes) {
  EXPECT_THROW(Mlp({3}), InputError);
  EXPECT_THROW(Mlp({3, 0, 2}), InputError);
  EXPECT_THROW(Mlp({3, 2}, VectorXd::Zero(5)), InputError);
  const Mlp net({3, 2});
  MlpWorkspace ws;
  EXPECT_THROW(net.Forward(MatrixXd::Zero(4, 2), &ws), std::logic_error);
  net.Forward(MatrixXd::Zero(3, 2), &ws);
  VectorXd grad(net.num_params());
  EXPECT_THROW(net.Backward(MatrixXd::Zero(2, 3), &ws, grad), std::logic_error);
  VectorXd short_grad(net.num_params() - 1);
  EXPECT_THROW(net.Backward(MatrixXd::Zero(2, 2), &ws, short_grad), std::logic_error);
}

}  // namespace
}  // namespace wcs::policy
