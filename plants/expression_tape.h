#pragma once
// Batched evaluation of a compiled muparser expression (internal to plants/).
//
// muparser compiles an expression to reverse-Polish bytecode and interprets it one value at a
// time: every evaluation pays the interpreter's dispatch for every token. An ExpressionTape is
// that same bytecode translated once into a straight-line program over registers that each hold
// a block of copies (episodes x plants), so one dispatch serves a whole block and every
// operation is a loop the compiler vectorises. It evaluates exactly the bytecode muparser built
// (after its own constant folding and optimisation), so it accepts every expression muparser
// does:
//
//   values and variables   cmVAL, cmVAR, cmVARMUL (a x + b), cmVARPOW2..4
//   binary operators       + - * / ^ < <= > >= == != && ||
//   functions              any of muparser's callbacks, fixed or variable argument count:
//                          sin, cos, exp, ln/log, sqrt, abs, tanh and unary minus run as block
//                          kernels, every other function is called entry by entry through the
//                          callback muparser bound
//   c ? a : b              both branches are evaluated for the whole block, then selected
//                          entry by entry (the expressions have no side effects, so the result
//                          is the interpreter's)
//
// Results agree with muparser's own Eval to the bit, except the block sine and cosine (glibc's
// vector routines, within 4 ulp of std::sin and std::cos, as the built-in pendulum's kernel).
// A bytecode the translation does not know (string functions, bulk-mode functions, assignment)
// makes Compile return an invalid tape; callers then keep the interpreter.

#include <memory>
#include <vector>

namespace mu {
class ParserBase;
}

namespace wcs::plants::detail {

class ExpressionTape {
 public:
  /// Entries per register: the block evaluated by one pass over the program.
  static constexpr int kBlock = 128;

  /// Translates the bytecode of `parser` (already compiled: Eval called once) whose variables
  /// are bound to vars[0..num_vars-1]. The tape's inputs are those variables by index.
  /// valid() is false when the bytecode holds something the translation does not handle.
  static ExpressionTape Compile(const mu::ParserBase& parser, const double* vars, int num_vars);

  ExpressionTape();
  ~ExpressionTape();
  ExpressionTape(ExpressionTape&&) noexcept;
  ExpressionTape& operator=(ExpressionTape&&) noexcept;

  bool valid() const { return valid_; }
  /// Number of results (comma-separated expressions).
  int outputs() const { return static_cast<int>(outputs_.size()); }
  int inputs() const { return num_vars_; }
  /// Number of operations that call a muparser callback entry by entry (functions without a
  /// block kernel); 0 when the whole program runs as block operations.
  int calls() const;
  /// Number of registers: the workspace Eval needs is registers() * kBlock doubles.
  int registers() const { return num_regs_; }

  /// For copies c = 0..count-1: variables 0..split-1 from a + c * a_stride, variables
  /// split..inputs()-1 from b + c * b_stride; results to out + c * out_stride (outputs()
  /// entries each). `work` holds registers() * kBlock doubles. Does not allocate or throw.
  void Eval(int count, const double* a, int a_stride, int split, const double* b, int b_stride, double* out,
            int out_stride, double* work) const;

  struct Op;

 private:
  bool valid_ = false;
  int num_vars_ = 0;
  int num_regs_ = 0;
  std::vector<Op> ops_;
  std::vector<int> outputs_;  // register of each result
};

}  // namespace wcs::plants::detail
