#pragma once
// Plants whose right-hand side is given as text expressions (scenario files, `model: expression`),
// evaluated with muparser.

#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "wcs/common/check.h"
#include "wcs/plants/plant.h"

namespace wcs::plants {

namespace detail {
class ExpressionTape;
}

/// What an expression plant is: names, parameter values, one expression per state and
/// optionally the Jacobian's expressions. Plain data, compared field by field.
///
///   dx_i/dt = f[i](states, inputs, params),   i = 0..n-1
///
/// Expressions use muparser's syntax (+ - * / ^, comparisons, && ||, c ? a : b, the functions
/// sin cos tan asin acos atan atan2 sinh cosh tanh asinh acosh atanh exp ln log log2 log10 sqrt
/// abs sign rint min max sum avg and the constants _pi and _e). Assignments (`x = 1`) and
/// comma-separated lists are rejected.
struct ExpressionModel {
  std::vector<std::string> states;                      ///< n names, in state order
  std::vector<std::string> inputs;                      ///< q names, in input order
  std::vector<std::pair<std::string, double>> params;   ///< constants, in file order
  std::vector<std::string> f;                           ///< n expressions, f[i] = dx_i/dt
  /// Optional analytic Jacobian: both empty (central differences are used), or dfdx n x n and
  /// dfdu n x q with dfdx[i][j] = d f[i] / d states[j], dfdu[i][j] = d f[i] / d inputs[j].
  std::vector<std::vector<std::string>> dfdx;
  std::vector<std::vector<std::string>> dfdu;
  Vector x_op;  ///< x* (n); empty means zeros
  Vector u_op;  ///< u* (q); empty means zeros

  bool has_jacobian() const { return !dfdx.empty() || !dfdu.empty(); }
  bool operator==(const ExpressionModel& o) const;
  bool operator!=(const ExpressionModel& o) const { return !(*this == o); }
};

/// An error in an ExpressionModel, with where it is, so the scenario loader can add the file,
/// line and key path: `field` is "states", "inputs", "params", "f", "jacobian", "jacobian.dfdx",
/// "jacobian.dfdu", "operating_point.x" or "operating_point.u"; `row` and `col` index into it
/// (-1 when the error is about the whole field or row). what() is the full message, starting
/// with "plant 'LABEL': ".
class ExpressionError : public InputError {
 public:
  ExpressionError(const std::string& message, std::string field, int row, int col)
      : InputError(message), field_(std::move(field)), row_(row), col_(col) {}
  const std::string& field() const { return field_; }
  int row() const { return row_; }
  int col() const { return col_; }

 private:
  std::string field_;
  int row_;
  int col_;
};

/// A Plant evaluated from an ExpressionModel with muparser.
///
/// Every expression is parsed and compiled to muparser bytecode once per workspace; a call of
/// Rhs() or Jacobian() only copies (x, u) into the workspace's bound variables and runs the
/// bytecode, without parsing or allocating. Parameters are muparser constants, folded into the
/// bytecode.
///
/// Threads: a muparser Parser is not safe to share (its evaluation stack and bound variables are
/// per instance), while a Plant is shared by every thread. So the plant keeps a pool of
/// workspaces (each one full set of compiled parsers and variable storage). A call takes a free
/// one with an atomic flag, starting at the slot of its OpenMP thread number, so that each
/// OpenMP thread keeps using its own; a workspace is created under a lock the first time a slot
/// is needed (the first call of each thread, which therefore allocates), and reused from then on.
///
/// Linearity: is_linear() is true when f is affine in (x, u), checked at construction by
/// comparing f at deterministic test points with its central-difference linearisation at the
/// operating point (relative 1e-8). Such a plant may be used with `dynamics: linear`.
class ExpressionPlant final : public Plant {
 public:
  /// Compiles and checks `model` (names, counts, syntax, finite values, equilibrium and, when
  /// given, the Jacobian against central differences at the operating point). `label` names the
  /// plant in messages. Throws ExpressionError.
  ExpressionPlant(ExpressionModel model, std::string label);
  ~ExpressionPlant() override;
  ExpressionPlant(const ExpressionPlant&) = delete;
  ExpressionPlant& operator=(const ExpressionPlant&) = delete;

  std::string model() const override { return "expression"; }
  int state_dim() const override { return static_cast<int>(model_.states.size()); }
  int input_dim() const override { return static_cast<int>(model_.inputs.size()); }
  void Rhs(const double* x, const double* u, double* dx) const override;
  /// All copies through the compiled tape (plants/expression_tape.h): f translated once from
  /// muparser's bytecode into block operations over up to 128 copies at a time, with the
  /// interpreter's results (the sine and cosine within 4 ulp). Falls back to Rhs copy by copy
  /// when the bytecode has something the tape does not translate.
  void RhsBatch(int count, const double* x, int x_stride, const double* u, int u_stride, double* dx,
                int dx_stride) const override;
  /// True when RhsBatch runs the compiled tape (not the per-copy fallback).
  bool has_batched_rhs() const;
  bool has_jacobian() const override { return model_.has_jacobian(); }
  void Jacobian(const double* x, const double* u, Matrix& dfdx, Matrix& dfdu) const override;
  bool is_linear() const override { return linear_; }

  /// The model with x_op and u_op filled in.
  const ExpressionModel& expressions() const { return model_; }
  const std::string& label() const { return label_; }

  /// Names muparser reserves (its functions and constants); states, inputs and parameters must
  /// not use them.
  static std::vector<std::string> ReservedNames();

 private:
  struct Workspace;
  struct Slot;
  class Lease;

  std::unique_ptr<Workspace> MakeWorkspace() const;
  Lease Acquire() const;

  ExpressionModel model_;
  std::string label_;
  bool linear_ = false;
  std::unique_ptr<detail::ExpressionTape> tape_;  // f as block operations; null when not translated
  std::unique_ptr<Slot[]> slots_;
  int slot_count_ = 0;
  mutable std::mutex mutex_;  // guards owned_
  mutable std::vector<std::unique_ptr<Workspace>> owned_;
};

}  // namespace wcs::plants
