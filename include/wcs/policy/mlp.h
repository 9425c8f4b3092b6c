#pragma once
// A multilayer perceptron with ReLU hidden layers and a linear output, evaluated batch-first,
// with its exact gradient by backpropagation.

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace wcs::policy {

/// How the weights are drawn at initialisation. Biases always start at zero.
enum class MlpInitScheme {
  kHeUniform,  ///< W_ij ~ U(-sqrt(6 / fan_in), +sqrt(6 / fan_in)) (Kaiming uniform for ReLU)
  kHeNormal,   ///< W_ij ~ N(0, 2 / fan_in) (Kaiming normal for ReLU)
};

/// Arithmetic of the forward and backward passes. The parameters (and so the optimiser and the
/// policy files) are always double; with kFloat32 the passes run on a single-precision copy of
/// the weights (refreshed whenever the parameters are set) and single-precision activations,
/// and the gradient is accumulated in double per layer.
enum class MlpPrecision { kFloat64, kFloat32 };

/// Initialisation settings. The draws are a pure function of `seed` (see Mlp::Initialize).
struct MlpInit {
  MlpInitScheme scheme = MlpInitScheme::kHeUniform;
  std::uint64_t seed = 0;
  /// Factor applied to the last (linear) layer's weights after drawing, e.g. 0.01 so that the
  /// initial outputs are close to zero (a near-uniform softmax). Must be >= 0.
  double last_layer_scale = 1.0;
};

/// Per-thread workspace of an Mlp: the activations of the last Forward and the backpropagated
/// errors. Sized on the first Forward for a batch of N columns and reused without allocation as
/// long as N does not change. One workspace per thread; the Mlp itself stays constant.
/// Allocation: with an unchanged N, Forward and Backward allocate nothing themselves (checked by
/// tests/policy/no_allocation_test.cc). Eigen's matrix product may still heap-allocate its two
/// packing buffers per product call when a block exceeds EIGEN_STACK_ALLOCATION_LIMIT (128 KiB;
/// with 64-unit layers, for N > 256): a fixed number of allocations per call, never per sample.
struct MlpWorkspace {
  /// activations[0] = X (d_0 x N, a copy of the input); activations[l] = ReLU output of hidden
  /// layer l (d_l x N) for 0 < l < L; activations[L] = Y (d_L x N, linear output).
  std::vector<Eigen::MatrixXd> activations;
  /// deltas[l] = dLoss / d(pre-activation of layer l + 1) (d_{l+1} x N), for l = 0..L-2 (the
  /// output layer's delta is dL/dY itself, supplied by the caller).
  std::vector<Eigen::MatrixXd> deltas;
  /// With MlpPrecision::kFloat32: the activations and deltas in single precision (the layout
  /// above); `activations` then holds only the output, in double (its other entries are empty).
  std::vector<Eigen::MatrixXf> activations_f;
  std::vector<Eigen::MatrixXf> deltas_f;
  Eigen::MatrixXf gradient_f;  ///< one layer's weight gradient before it is added in double
  std::vector<Eigen::MatrixXd> weight_t;  ///< per layer, W' for the backward pass (policy/gemm.h)
  std::vector<Eigen::MatrixXf> weight_t_f;

  /// The output of the last Forward, d_out x N.
  const Eigen::MatrixXd& output() const { return activations.back(); }
  /// Number of columns the workspace is sized for (-1 before the first Forward).
  Eigen::Index batch_size() const { return activations.empty() ? -1 : activations.back().cols(); }
};

/// y = f(x) with L affine layers of sizes d_0 (input) -> d_1 -> ... -> d_L (output):
///   z_0 = x,  z_l = ReLU(W_l z_{l-1} + b_l) for l = 1..L-1,  y = W_L z_{L-1} + b_L,
/// with W_l of size d_l x d_{l-1} and b_l of size d_l (1-based layer numbering in the equations;
/// 0-based `layer` arguments in the API, layer 0 being W_1, b_1).
///
/// Parameter layout: all parameters live in one contiguous vector theta (so an optimiser treats
/// them as one vector), in the paper's order theta = [vec(W_1); b_1; vec(W_2); b_2; ...;
/// vec(W_L); b_L], each W_l stored column-major (Eigen's default). Gradients use the same layout.
/// The layer sizes plus theta describe the network completely (serialisation).
///
/// Batch-first: inputs are d_in x N (one column per sample), outputs d_out x N. The Mlp is a
/// constant model and thread-safe; all mutable state lives in an MlpWorkspace.
class Mlp {
 public:
  /// A network with the given sizes {d_in, d_1, ..., d_out} (at least two entries, all > 0) and all
  /// parameters zero; call Initialize. Throws wcs::InputError for bad sizes.
  explicit Mlp(std::vector<int> layer_sizes);
  /// A network with the given sizes and parameters (e.g. read back from a file). `params` must have
  /// NumParams(layer_sizes) entries.
  Mlp(std::vector<int> layer_sizes, Eigen::VectorXd params);

  /// Sizes {d_in, hidden..., d_out}; the default hidden part is two layers of 64.
  static std::vector<int> LayerSizes(int d_in, int d_out, const std::vector<int>& hidden = {64, 64});
  /// Number of parameters of a network with these sizes: sum_l d_l (d_{l-1} + 1).
  static Eigen::Index NumParams(const std::vector<int>& layer_sizes);

  /// Draws all weights by `init.scheme` (biases zero) and scales the last layer's weights by
  /// `init.last_layer_scale`. Layer l's draws come from
  /// random::RandomStream(init.seed, Purpose::kTraining, kInitStreamEpisode, l), so the result
  /// depends on the seed only (not on threads or call order).
  void Initialize(const MlpInit& init);
  /// Episode coordinate of the initialisation streams: a fixed tag far from any real episode
  /// index, so initial weights are independent of the learner's other kTraining draws.
  static constexpr std::uint64_t kInitStreamEpisode = 0x6d6c70696e6974ULL;  // "mlpinit"

  const std::vector<int>& layer_sizes() const { return sizes_; }
  int input_dim() const { return sizes_.front(); }
  int output_dim() const { return sizes_.back(); }
  /// Number of affine layers L (hidden layers + 1).
  int num_layers() const { return static_cast<int>(sizes_.size()) - 1; }
  Eigen::Index num_params() const { return params_.size(); }

  /// theta, num_params() entries, in the layout described above.
  const Eigen::VectorXd& params() const { return params_; }
  /// Writable view of theta (fixed size; for optimiser steps in place).
  Eigen::Map<Eigen::VectorXd> mutable_params() { return {params_.data(), params_.size()}; }
  /// Replaces theta; `params` must have num_params() entries.
  void set_params(const Eigen::Ref<const Eigen::VectorXd>& params);

  /// Arithmetic of Forward and Backward (default kFloat64). With kFloat32, edits through
  /// mutable_params() / mutable_weight() / mutable_bias() reach the passes only after the next
  /// set_params() or set_precision().
  MlpPrecision precision() const { return precision_; }
  void set_precision(MlpPrecision precision);

  /// Offsets of W_l and b_l in theta (0-based layer).
  Eigen::Index weight_offset(int layer) const { return weight_offset_[layer]; }
  Eigen::Index bias_offset(int layer) const {
    return weight_offset_[layer] + Eigen::Index{sizes_[layer + 1]} * sizes_[layer];
  }
  /// Views of W_l (d_{l+1} x d_l in 0-based sizes) and b_l into theta.
  Eigen::Map<const Eigen::MatrixXd> weight(int layer) const;
  Eigen::Map<const Eigen::VectorXd> bias(int layer) const;
  Eigen::Map<Eigen::MatrixXd> mutable_weight(int layer);
  Eigen::Map<Eigen::VectorXd> mutable_bias(int layer);

  /// Y = f(X) for X of size d_in x N. Stores the activations in `ws` (resizing it only when N or
  /// the network changed) and returns a reference to ws->output() (d_out x N), valid until the
  /// next Forward on the same workspace.
  const Eigen::MatrixXd& Forward(const Eigen::Ref<const Eigen::MatrixXd>& X, MlpWorkspace* ws) const;

  /// Where a forward pass stores a batch's activations when they must outlive a workspace (the
  /// rollout keeps every step's for the gradient phase): view l is layer l, d_l x N, the layout of
  /// MlpWorkspace::activations. float64: `d` holds the L + 1 layers. float32: `f` holds the
  /// L + 1 layers in single precision and `d` only the output, `d[L]` (the other entries of `d`
  /// may be empty views). The views may be column blocks of larger matrices.
  struct ActivationSink {
    std::vector<Eigen::Map<Eigen::MatrixXd>> d;
    std::vector<Eigen::Map<Eigen::MatrixXf>> f;
  };
  /// The forward pass of Forward, written to `sink` instead of a workspace (so the activations are
  /// not copied out afterwards); the same arithmetic, so the same values to the bit. X may be
  /// `sink.d[0]` itself (float64: the input is then not copied). The output is `sink.d[L]`.
  void ForwardInto(const Eigen::Ref<const Eigen::MatrixXd>& X, ActivationSink& sink) const;

  /// Backpropagation for the last Forward on `ws`: given G = dLoss/dY (d_out x N) of a scalar loss
  /// that depends on Y = f(X), writes dLoss/dtheta (num_params(), summed over the N columns, in
  /// theta's layout) to `grad`, overwriting it, or adding to it when `accumulate` is true. If `dX`
  /// is not null it receives dLoss/dX (d_in x N; resized if needed). The ReLU derivative at 0 is 0.
  void Backward(const Eigen::Ref<const Eigen::MatrixXd>& dY, MlpWorkspace* ws,
                Eigen::Ref<Eigen::VectorXd> grad, Eigen::MatrixXd* dX = nullptr,
                bool accumulate = false) const;

  /// Views of one batch's activations kept outside a workspace (layer l: d_l x N), e.g. the
  /// columns of a rollout's stored activations.
  using ActivationViews = std::vector<Eigen::Map<const Eigen::MatrixXd>>;
  using ActivationViewsF = std::vector<Eigen::Map<const Eigen::MatrixXf>>;
  /// The same backpropagation from activations a Forward stored elsewhere (activations[l] as
  /// MlpWorkspace::activations[l] would hold them): no copy into the workspace, which only
  /// provides the deltas (sized here).
  void BackwardFrom(const ActivationViews& activations, const Eigen::Ref<const Eigen::MatrixXd>& dY,
                    MlpWorkspace* ws, Eigen::Ref<Eigen::VectorXd> grad, Eigen::MatrixXd* dX = nullptr,
                    bool accumulate = false) const;
  /// The same from single-precision activations (MlpPrecision::kFloat32 only).
  void BackwardFrom(const ActivationViewsF& activations, const Eigen::Ref<const Eigen::MatrixXd>& dY,
                    MlpWorkspace* ws, Eigen::Ref<Eigen::VectorXd> grad, Eigen::MatrixXd* dX = nullptr,
                    bool accumulate = false) const;

 private:
  void ComputeOffsets();
  void RefreshSinglePrecision();
  template <typename Activation>
  void BackwardImpl(const Activation& activation, Eigen::Index N, const Eigen::Ref<const Eigen::MatrixXd>& dY,
                    MlpWorkspace* ws, Eigen::Ref<Eigen::VectorXd> grad, Eigen::MatrixXd* dX, bool accumulate) const;
  template <typename Activation>
  void BackwardImplF(const Activation& activation, Eigen::Index N, const Eigen::Ref<const Eigen::MatrixXd>& dY,
                     MlpWorkspace* ws, Eigen::Ref<Eigen::VectorXd> grad, Eigen::MatrixXd* dX, bool accumulate) const;

  std::vector<int> sizes_;
  std::vector<Eigen::Index> weight_offset_;  // per layer
  Eigen::VectorXd params_;
  MlpPrecision precision_ = MlpPrecision::kFloat64;
  std::vector<Eigen::MatrixXf> weight_f_;  // kFloat32: W_l in single precision
  std::vector<Eigen::VectorXf> bias_f_;
};

}  // namespace wcs::policy
