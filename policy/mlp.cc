#include "wcs/policy/mlp.h"

#include <cmath>
#include <utility>

#include "policy/gemm.h"
#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::policy {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

void CheckSizes(const std::vector<int>& sizes) {
  WCS_REQUIRE(sizes.size() >= 2,
              "an MLP needs at least an input and an output size, got " << sizes.size() << " layer size(s)");
  for (std::size_t l = 0; l < sizes.size(); ++l) {
    WCS_REQUIRE(sizes[l] > 0, "MLP layer size " << l << " must be > 0, got " << sizes[l]);
  }
}

// Resizes m to rows x cols only if its shape differs (so a reused workspace never reallocates).
template <typename M>
void EnsureShape(M& m, Index rows, Index cols) {
  if (m.rows() != rows || m.cols() != cols) m.resize(rows, cols);
}

// policy/gemm.h's vector kernels (no packing, the layer's epilogue fused) on the avx2 and avx512
// targets; Eigen's products on the scalar target (the kernel's fallback is a plain loop).
inline bool OwnKernel() { return gemm::Vectorised(); }

// z = W x (+ bias, ReLU) for column-major W (rows x cols) and x (cols x N).
template <typename T, typename MW, typename MX, typename MZ>
void LayerForward(const MW& W, const T* bias, bool relu, const MX& x, MZ& z) {
  gemm::Epilogue<T> ep;
  ep.bias = bias;
  ep.relu = relu;
  gemm::Multiply<T>(static_cast<int>(W.rows()), static_cast<int>(x.cols()), static_cast<int>(W.cols()), W.data(),
                    W.outerStride(), x.data(), 1, x.outerStride(), z.data(), z.outerStride(), ep);
}

// gW (+)= delta input' for delta (rows x N) and input (cols x N).
template <typename T, typename MD, typename MI, typename MG>
void WeightGradient(const MD& delta, const MI& input, bool accumulate, MG& gW) {
  gemm::Epilogue<T> ep;
  ep.accumulate = accumulate;
  gemm::Multiply<T>(static_cast<int>(delta.rows()), static_cast<int>(input.rows()), static_cast<int>(delta.cols()),
                    delta.data(), delta.outerStride(), input.data(), input.outerStride(), 1, gW.data(),
                    gW.outerStride(), ep);
}

// out = W' delta, times (gate > 0) if gate is given; Wt receives W' (column-major).
template <typename T, typename MW, typename MD, typename MO, typename MT, typename MGate>
void LayerBackward(const MW& W, const MD& delta, MT& Wt, MO& out, const MGate* gate) {
  Wt = W.transpose();
  gemm::Epilogue<T> ep;
  if (gate != nullptr) {
    ep.gate = gate->data();
    ep.ldg = gate->outerStride();
  }
  gemm::Multiply<T>(static_cast<int>(Wt.rows()), static_cast<int>(delta.cols()), static_cast<int>(Wt.cols()), Wt.data(),
                    Wt.outerStride(), delta.data(), 1, delta.outerStride(), out.data(), out.outerStride(), ep);
}

}  // namespace

Mlp::Mlp(std::vector<int> layer_sizes) : sizes_(std::move(layer_sizes)) {
  CheckSizes(sizes_);
  ComputeOffsets();
  params_ = VectorXd::Zero(NumParams(sizes_));
}

Mlp::Mlp(std::vector<int> layer_sizes, VectorXd params)
    : sizes_(std::move(layer_sizes)), params_(std::move(params)) {
  CheckSizes(sizes_);
  ComputeOffsets();
  WCS_REQUIRE(params_.size() == NumParams(sizes_),
              "MLP parameter vector: expected " << NumParams(sizes_) << " entries, got " << params_.size());
}

std::vector<int> Mlp::LayerSizes(int d_in, int d_out, const std::vector<int>& hidden) {
  std::vector<int> sizes;
  sizes.reserve(hidden.size() + 2);
  sizes.push_back(d_in);
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(d_out);
  return sizes;
}

Index Mlp::NumParams(const std::vector<int>& layer_sizes) {
  Index n = 0;
  for (std::size_t l = 1; l < layer_sizes.size(); ++l) {
    n += Index{layer_sizes[l]} * (layer_sizes[l - 1] + 1);
  }
  return n;
}

void Mlp::ComputeOffsets() {
  weight_offset_.assign(num_layers(), 0);
  Index offset = 0;
  for (int l = 0; l < num_layers(); ++l) {
    weight_offset_[l] = offset;
    offset += Index{sizes_[l + 1]} * (sizes_[l] + 1);
  }
}

void Mlp::set_params(const Eigen::Ref<const VectorXd>& params) {
  WCS_CHECK(params.size() == params_.size(),
            "MLP parameter vector: expected " << params_.size() << " entries, got " << params.size());
  params_ = params;
  RefreshSinglePrecision();
}

void Mlp::set_precision(MlpPrecision precision) {
  precision_ = precision;
  RefreshSinglePrecision();
}

void Mlp::RefreshSinglePrecision() {
  if (precision_ != MlpPrecision::kFloat32) {
    weight_f_.clear();
    bias_f_.clear();
    return;
  }
  weight_f_.resize(num_layers());
  bias_f_.resize(num_layers());
  for (int l = 0; l < num_layers(); ++l) {
    weight_f_[l] = weight(l).cast<float>();
    bias_f_[l] = bias(l).cast<float>();
  }
}

Eigen::Map<const MatrixXd> Mlp::weight(int layer) const {
  return {params_.data() + weight_offset(layer), sizes_[layer + 1], sizes_[layer]};
}
Eigen::Map<const VectorXd> Mlp::bias(int layer) const {
  return {params_.data() + bias_offset(layer), sizes_[layer + 1]};
}
Eigen::Map<MatrixXd> Mlp::mutable_weight(int layer) {
  return {params_.data() + weight_offset(layer), sizes_[layer + 1], sizes_[layer]};
}
Eigen::Map<VectorXd> Mlp::mutable_bias(int layer) {
  return {params_.data() + bias_offset(layer), sizes_[layer + 1]};
}

void Mlp::Initialize(const MlpInit& init) {
  WCS_REQUIRE(init.last_layer_scale >= 0.0 && std::isfinite(init.last_layer_scale),
              "MLP last_layer_scale must be finite and >= 0, got " << init.last_layer_scale);
  for (int l = 0; l < num_layers(); ++l) {
    random::RandomStream rng(init.seed, random::Purpose::kTraining, kInitStreamEpisode,
                              static_cast<std::uint64_t>(l));
    const double fan_in = sizes_[l];
    Eigen::Map<MatrixXd> W = mutable_weight(l);
    // Column-major fill order: W(0,0), W(1,0), ..., part of the reproducibility contract.
    double* w = W.data();
    const Index count = W.size();
    if (init.scheme == MlpInitScheme::kHeUniform) {
      const double limit = std::sqrt(6.0 / fan_in);
      for (Index i = 0; i < count; ++i) w[i] = limit * (2.0 * rng.Uniform() - 1.0);
    } else {
      const double stddev = std::sqrt(2.0 / fan_in);
      for (Index i = 0; i < count; ++i) w[i] = stddev * rng.Normal();
    }
    if (l == num_layers() - 1) W *= init.last_layer_scale;
    mutable_bias(l).setZero();
  }
  RefreshSinglePrecision();
}

const MatrixXd& Mlp::Forward(const Eigen::Ref<const MatrixXd>& X, MlpWorkspace* ws) const {
  WCS_CHECK(ws != nullptr, "Mlp::Forward needs a workspace");
  WCS_CHECK(X.rows() == input_dim(),
            "Mlp::Forward: expected " << input_dim() << " input rows, got " << X.rows());
  const Index N = X.cols();
  const int L = num_layers();
  ws->activations.resize(L + 1);
  if (precision_ == MlpPrecision::kFloat32) {
    ws->activations_f.resize(L + 1);
    ws->deltas_f.resize(L);  // the last one receives dL/dY in Backward
    for (int l = 0; l <= L; ++l) EnsureShape(ws->activations_f[l], sizes_[l], N);
    for (int l = 0; l + 1 < L; ++l) EnsureShape(ws->deltas_f[l], sizes_[l + 1], N);
    for (int l = 0; l < L; ++l) EnsureShape(ws->activations[l], 0, 0);
    EnsureShape(ws->activations[L], sizes_[L], N);
    ws->activations_f[0] = X.cast<float>();
    for (int l = 0; l < L; ++l) {
      Eigen::MatrixXf& z = ws->activations_f[l + 1];
      if (OwnKernel()) {
        LayerForward<float>(weight_f_[l], bias_f_[l].data(), l + 1 < L, ws->activations_f[l], z);
        continue;
      }
      z.noalias() = weight_f_[l] * ws->activations_f[l];
      z.colwise() += bias_f_[l];
      if (l + 1 < L) z = z.cwiseMax(0.0f);
    }
    ws->activations[L] = ws->activations_f[L].cast<double>();
    return ws->activations[L];
  }
  ws->deltas.resize(L - 1);
  for (int l = 0; l <= L; ++l) EnsureShape(ws->activations[l], sizes_[l], N);
  for (int l = 0; l + 1 < L; ++l) EnsureShape(ws->deltas[l], sizes_[l + 1], N);

  ws->activations[0] = X;
  for (int l = 0; l < L; ++l) {
    MatrixXd& z = ws->activations[l + 1];
    if (OwnKernel()) {
      LayerForward<double>(weight(l), bias(l).data(), l + 1 < L, ws->activations[l], z);
      continue;
    }
    z.noalias() = weight(l) * ws->activations[l];
    z.colwise() += bias(l);
    if (l + 1 < L) z = z.cwiseMax(0.0);
  }
  return ws->activations[L];
}

void Mlp::ForwardInto(const Eigen::Ref<const MatrixXd>& X, ActivationSink& sink) const {
  WCS_CHECK(X.rows() == input_dim(), "Mlp::ForwardInto: expected " << input_dim() << " input rows, got " << X.rows());
  const Index N = X.cols();
  const int L = num_layers();
  WCS_CHECK(static_cast<int>(sink.d.size()) == L + 1 && sink.d[L].rows() == output_dim() && sink.d[L].cols() == N,
            "Mlp::ForwardInto: the sink needs " << L + 1 << " double views, the output " << output_dim() << " x " << N);
  if (precision_ == MlpPrecision::kFloat32) {
    WCS_CHECK(static_cast<int>(sink.f.size()) == L + 1, "Mlp::ForwardInto: the sink needs " << L + 1 << " float views");
    for (int l = 0; l <= L; ++l)
      WCS_CHECK(sink.f[l].rows() == sizes_[l] && sink.f[l].cols() == N, "Mlp::ForwardInto: float view " << l << " has the wrong shape");
    sink.f[0] = X.cast<float>();
    for (int l = 0; l < L; ++l) {
      Eigen::Map<Eigen::MatrixXf>& z = sink.f[l + 1];
      if (OwnKernel()) {
        LayerForward<float>(weight_f_[l], bias_f_[l].data(), l + 1 < L, sink.f[l], z);
        continue;
      }
      z.noalias() = weight_f_[l] * sink.f[l];
      z.colwise() += bias_f_[l];
      if (l + 1 < L) z = z.cwiseMax(0.0f);
    }
    sink.d[L] = sink.f[L].cast<double>();
    return;
  }
  for (int l = 0; l <= L; ++l)
    WCS_CHECK(sink.d[l].rows() == sizes_[l] && sink.d[l].cols() == N, "Mlp::ForwardInto: view " << l << " has the wrong shape");
  if (X.data() != sink.d[0].data() || X.outerStride() != sink.d[0].outerStride()) sink.d[0] = X;
  for (int l = 0; l < L; ++l) {
    Eigen::Map<MatrixXd>& z = sink.d[l + 1];
    if (OwnKernel()) {
      LayerForward<double>(weight(l), bias(l).data(), l + 1 < L, sink.d[l], z);
      continue;
    }
    z.noalias() = weight(l) * sink.d[l];
    z.colwise() += bias(l);
    if (l + 1 < L) z = z.cwiseMax(0.0);
  }
}

void Mlp::Backward(const Eigen::Ref<const MatrixXd>& dY, MlpWorkspace* ws, Eigen::Ref<VectorXd> grad,
                   MatrixXd* dX, bool accumulate) const {
  WCS_CHECK(ws != nullptr, "Mlp::Backward needs a workspace");
  const int L = num_layers();
  if (precision_ == MlpPrecision::kFloat32) {
    WCS_CHECK(static_cast<int>(ws->activations_f.size()) == L + 1 && ws->activations_f[0].rows() == input_dim() &&
                  ws->activations_f[L].rows() == output_dim(),
              "Mlp::Backward: the workspace does not hold a single-precision Forward of this network");
    BackwardImplF([&](int l) -> const Eigen::MatrixXf& { return ws->activations_f[l]; }, ws->activations_f[0].cols(),
                  dY, ws, grad, dX, accumulate);
    return;
  }
  WCS_CHECK(static_cast<int>(ws->activations.size()) == L + 1 && ws->activations[0].rows() == input_dim() &&
                ws->output().rows() == output_dim(),
            "Mlp::Backward: the workspace does not hold a Forward of this network");
  BackwardImpl([&](int l) -> const MatrixXd& { return ws->activations[l]; }, ws->batch_size(), dY, ws, grad, dX,
               accumulate);
}

void Mlp::BackwardFrom(const ActivationViews& activations, const Eigen::Ref<const MatrixXd>& dY, MlpWorkspace* ws,
                       Eigen::Ref<VectorXd> grad, MatrixXd* dX, bool accumulate) const {
  WCS_CHECK(ws != nullptr, "Mlp::BackwardFrom needs a workspace");
  WCS_CHECK(precision_ == MlpPrecision::kFloat64, "Mlp::BackwardFrom: double activations for a single-precision network");
  const int L = num_layers();
  WCS_CHECK(static_cast<int>(activations.size()) == L + 1, "Mlp::BackwardFrom: expected " << L + 1 << " activations");
  const Index N = activations[0].cols();
  for (int l = 0; l <= L; ++l)
    WCS_CHECK(activations[l].rows() == sizes_[l] && activations[l].cols() == N,
              "Mlp::BackwardFrom: activation " << l << " is " << activations[l].rows() << " x " << activations[l].cols()
                                               << ", expected " << sizes_[l] << " x " << N);
  ws->deltas.resize(L - 1);
  for (int l = 0; l + 1 < L; ++l) EnsureShape(ws->deltas[l], sizes_[l + 1], N);
  BackwardImpl([&](int l) -> const Eigen::Map<const MatrixXd>& { return activations[l]; }, N, dY, ws, grad, dX,
               accumulate);
}

void Mlp::BackwardFrom(const ActivationViewsF& activations, const Eigen::Ref<const MatrixXd>& dY, MlpWorkspace* ws,
                       Eigen::Ref<VectorXd> grad, MatrixXd* dX, bool accumulate) const {
  WCS_CHECK(ws != nullptr, "Mlp::BackwardFrom needs a workspace");
  WCS_CHECK(precision_ == MlpPrecision::kFloat32, "Mlp::BackwardFrom: single-precision activations for a double network");
  const int L = num_layers();
  WCS_CHECK(static_cast<int>(activations.size()) == L + 1, "Mlp::BackwardFrom: expected " << L + 1 << " activations");
  const Index N = activations[0].cols();
  for (int l = 0; l <= L; ++l)
    WCS_CHECK(activations[l].rows() == sizes_[l] && activations[l].cols() == N,
              "Mlp::BackwardFrom: activation " << l << " is " << activations[l].rows() << " x " << activations[l].cols()
                                               << ", expected " << sizes_[l] << " x " << N);
  BackwardImplF([&](int l) -> const Eigen::Map<const Eigen::MatrixXf>& { return activations[l]; }, N, dY, ws, grad,
                dX, accumulate);
}

template <typename Activation>
void Mlp::BackwardImplF(const Activation& activation, Index N, const Eigen::Ref<const MatrixXd>& dY, MlpWorkspace* ws,
                        Eigen::Ref<VectorXd> grad, MatrixXd* dX, bool accumulate) const {
  const int L = num_layers();
  WCS_CHECK(dY.rows() == output_dim() && dY.cols() == N, "Mlp::Backward: expected dL/dY of size "
                                                             << output_dim() << " x " << N << ", got "
                                                             << dY.rows() << " x " << dY.cols());
  WCS_CHECK(grad.size() == num_params(),
            "Mlp::Backward: expected a gradient of " << num_params() << " entries, got " << grad.size());
  // deltas_f[l] holds dL/d(pre-activation of layer l + 1); the output's is dY in single
  // precision, kept in deltas_f[L - 1].
  ws->deltas_f.resize(L);
  for (int l = 0; l + 1 < L; ++l) EnsureShape(ws->deltas_f[l], sizes_[l + 1], N);
  ws->deltas_f[L - 1] = dY.cast<float>();
  for (int l = L - 1; l >= 0; --l) {
    const Eigen::MatrixXf& delta = ws->deltas_f[l];
    const auto& input = activation(l);
    Eigen::Map<MatrixXd> gW(grad.data() + weight_offset(l), sizes_[l + 1], sizes_[l]);
    Eigen::Map<VectorXd> gb(grad.data() + bias_offset(l), sizes_[l + 1]);
    EnsureShape(ws->gradient_f, sizes_[l + 1], sizes_[l]);
    if (OwnKernel()) {
      WeightGradient<float>(delta, input, false, ws->gradient_f);
    } else {
      ws->gradient_f.noalias() = delta * input.transpose();
    }
    if (accumulate) {
      gW += ws->gradient_f.cast<double>();
      gb += delta.rowwise().sum().cast<double>();
    } else {
      gW = ws->gradient_f.cast<double>();
      gb = delta.rowwise().sum().cast<double>();
    }
    if (l > 0) {
      Eigen::MatrixXf& prev = ws->deltas_f[l - 1];
      if (OwnKernel()) {
        ws->weight_t_f.resize(L);
        LayerBackward<float>(weight_f_[l], delta, ws->weight_t_f[l], prev, &input);
      } else {
        prev.noalias() = weight_f_[l].transpose() * delta;
        prev.array() *= (input.array() > 0.0f).template cast<float>();
      }
    } else if (dX != nullptr) {
      EnsureShape(*dX, input_dim(), N);
      *dX = (weight_f_[0].transpose() * delta).cast<double>();
    }
  }
}

template <typename Activation>
void Mlp::BackwardImpl(const Activation& activation, Index N, const Eigen::Ref<const MatrixXd>& dY, MlpWorkspace* ws,
                       Eigen::Ref<VectorXd> grad, MatrixXd* dX, bool accumulate) const {
  const int L = num_layers();
  WCS_CHECK(dY.rows() == output_dim() && dY.cols() == N, "Mlp::Backward: expected dL/dY of size "
                                                             << output_dim() << " x " << N << ", got "
                                                             << dY.rows() << " x " << dY.cols());
  WCS_CHECK(grad.size() == num_params(),
            "Mlp::Backward: expected a gradient of " << num_params() << " entries, got " << grad.size());

  // One layer of the backward pass; delta = dL/d(pre-activation of layer l), d_{l+1} x N.
  auto layer_step = [&](int l, const Eigen::Ref<const MatrixXd>& delta) {
    Eigen::Map<MatrixXd> gW(grad.data() + weight_offset(l), sizes_[l + 1], sizes_[l]);
    Eigen::Map<VectorXd> gb(grad.data() + bias_offset(l), sizes_[l + 1]);
    const auto& input = activation(l);
    if (OwnKernel()) {
      WeightGradient<double>(delta, input, accumulate, gW);
    } else if (accumulate) {
      gW.noalias() += delta * input.transpose();
    } else {
      gW.noalias() = delta * input.transpose();
    }
    if (accumulate) {
      gb += delta.rowwise().sum();
    } else {
      gb = delta.rowwise().sum();
    }
    if (l > 0) {
      MatrixXd& prev = ws->deltas[l - 1];
      // ReLU'(pre) = 1 where the output is > 0, else 0 (the derivative at 0 is taken as 0).
      if (OwnKernel()) {
        ws->weight_t.resize(L);
        LayerBackward<double>(weight(l), delta, ws->weight_t[l], prev, &input);
      } else {
        prev.noalias() = weight(l).transpose() * delta;
        prev.array() *= (input.array() > 0.0).template cast<double>();
      }
    } else if (dX != nullptr) {
      EnsureShape(*dX, input_dim(), N);
      dX->noalias() = weight(0).transpose() * delta;
    }
  };
  layer_step(L - 1, dY);
  for (int l = L - 2; l >= 0; --l) layer_step(l, ws->deltas[l]);
}

}  // namespace wcs::policy
