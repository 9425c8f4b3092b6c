#include "plants/expression_tape.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <muParserBase.h>
#include <muParserBytecode.h>
#include <muParserTemplateMagic.h>

#if WCS_HAVE_LIBMVEC
#include <immintrin.h>
// glibc's libmvec sine and cosine: SSE2 (2 lanes), AVX2 (4), AVX-512 (8); at most 4 ulp.
extern "C" __m128d _ZGVbN2v_sin(__m128d);
extern "C" __m128d _ZGVbN2v_cos(__m128d);
#if defined(__AVX2__)
extern "C" __m256d _ZGVdN4v_sin(__m256d);
extern "C" __m256d _ZGVdN4v_cos(__m256d);
#endif
#if defined(__AVX512F__)
extern "C" __m512d _ZGVeN8v_sin(__m512d);
extern "C" __m512d _ZGVeN8v_cos(__m512d);
#endif
#endif

namespace wcs::plants::detail {

namespace {

constexpr int kMaxArgs = 16;  // of a variable-argument function (sum, min, ...) the tape takes

enum class Kind {
  kConst,    // r = k1
  kVarMul,   // r = a * k1 + k2
  kPow2, kPow3, kPow4,
  kLe, kGe, kNeq, kEq, kLt, kGt, kAdd, kSub, kMul, kDiv, kPow, kAnd, kOr,
  kSin, kCos, kExp, kLog, kSqrt, kAbs, kTanh, kNeg,
  kCall0, kCall1, kCall2, kCall3, kCallN,  // muparser's callback, entry by entry
  kSelect,   // r = a != 0 ? b : c
};

}  // namespace

struct ExpressionTape::Op {
  Kind kind;
  int r = 0, a = 0, b = 0, c = 0;
  double k1 = 0.0, k2 = 0.0;
  mu::generic_callable_type fn{};
  int argc = 0;                // kCallN: number of arguments
  std::vector<int> args;       // kCallN: argument registers
};

namespace {

// The block kernels. sin/cos: glibc's vector routines in the widest lanes the build targets,
// std:: for the remainder, the same split as plants/cvode_batch_integrator.cc's SinArray.
void SinBlock(const double* x, double* y, int n) {
  int i = 0;
#if WCS_HAVE_LIBMVEC
#if defined(__AVX512F__)
  for (; i + 8 <= n; i += 8) _mm512_storeu_pd(y + i, _ZGVeN8v_sin(_mm512_loadu_pd(x + i)));
#endif
#if defined(__AVX2__)
  for (; i + 4 <= n; i += 4) _mm256_storeu_pd(y + i, _ZGVdN4v_sin(_mm256_loadu_pd(x + i)));
#endif
  for (; i + 2 <= n; i += 2) _mm_storeu_pd(y + i, _ZGVbN2v_sin(_mm_loadu_pd(x + i)));
#endif
  for (; i < n; ++i) y[i] = std::sin(x[i]);
}

void CosBlock(const double* x, double* y, int n) {
  int i = 0;
#if WCS_HAVE_LIBMVEC
#if defined(__AVX512F__)
  for (; i + 8 <= n; i += 8) _mm512_storeu_pd(y + i, _ZGVeN8v_cos(_mm512_loadu_pd(x + i)));
#endif
#if defined(__AVX2__)
  for (; i + 4 <= n; i += 4) _mm256_storeu_pd(y + i, _ZGVdN4v_cos(_mm256_loadu_pd(x + i)));
#endif
  for (; i + 2 <= n; i += 2) _mm_storeu_pd(y + i, _ZGVbN2v_cos(_mm_loadu_pd(x + i)));
#endif
  for (; i < n; ++i) y[i] = std::cos(x[i]);
}

// muparser's own callbacks for the functions with block kernels: the tape recognises them by
// address. Any other callback (user functions, a differently built muparser) is called through.
template <typename F>
bool Is(const mu::generic_callable_type& cb, F* f) {
  return cb._pUserData == nullptr && cb._pRawFun == reinterpret_cast<mu::erased_fun_type>(f);
}

Kind UnaryKind(const mu::generic_callable_type& cb) {
  using M = mu::MathImpl<double>;
  if (Is(cb, &M::Sin)) return Kind::kSin;
  if (Is(cb, &M::Cos)) return Kind::kCos;
  if (Is(cb, &M::Exp)) return Kind::kExp;
  if (Is(cb, &M::Log)) return Kind::kLog;
  if (Is(cb, &M::Sqrt)) return Kind::kSqrt;
  if (Is(cb, &M::Abs)) return Kind::kAbs;
  if (Is(cb, &M::Tanh)) return Kind::kTanh;
  if (Is(cb, &M::UnaryMinus)) return Kind::kNeg;
  return Kind::kCall1;
}

}  // namespace

ExpressionTape::ExpressionTape() = default;
ExpressionTape::~ExpressionTape() = default;
ExpressionTape::ExpressionTape(ExpressionTape&&) noexcept = default;
ExpressionTape& ExpressionTape::operator=(ExpressionTape&&) noexcept = default;

ExpressionTape ExpressionTape::Compile(const mu::ParserBase& parser, const double* vars, int num_vars) {
  ExpressionTape t;
  t.num_vars_ = num_vars;
  const mu::ParserByteCode& code = parser.GetByteCode();
  if (code.GetSize() == 0) return t;
  const mu::SToken* tok = code.GetBase();

  // Registers 0..num_vars-1 hold the variables; the others are taken from a free list as the
  // bytecode pushes values and given back when an operation consumes them.
  int next = num_vars;
  std::vector<int> free_regs;
  auto take = [&] {
    if (!free_regs.empty()) {
      const int r = free_regs.back();
      free_regs.pop_back();
      return r;
    }
    return next++;
  };
  auto give = [&](int r) {
    if (r >= num_vars) free_regs.push_back(r);
  };
  std::vector<int> stack;
  struct Branch {
    int cond = -1, then = -1;
  };
  std::vector<Branch> branches;
  auto var_index = [&](const double* p) -> int {
    const std::ptrdiff_t d = p - vars;
    return d >= 0 && d < num_vars ? static_cast<int>(d) : -1;
  };
  auto pop = [&]() -> int {
    const int r = stack.back();
    stack.pop_back();
    return r;
  };

  for (; tok->Cmd != mu::cmEND; ++tok) {
    Op op;
    switch (tok->Cmd) {
      case mu::cmLE: case mu::cmGE: case mu::cmNEQ: case mu::cmEQ: case mu::cmLT: case mu::cmGT:
      case mu::cmADD: case mu::cmSUB: case mu::cmMUL: case mu::cmDIV: case mu::cmPOW: case mu::cmLAND:
      case mu::cmLOR: {
        static const Kind kinds[] = {Kind::kLe, Kind::kGe, Kind::kNeq, Kind::kEq, Kind::kLt, Kind::kGt, Kind::kAdd,
                                     Kind::kSub, Kind::kMul, Kind::kDiv, Kind::kPow, Kind::kAnd, Kind::kOr};
        if (stack.size() < 2) return ExpressionTape();
        op.kind = kinds[tok->Cmd - mu::cmLE];
        op.b = pop();
        op.a = pop();
        give(op.a);
        give(op.b);
        op.r = take();
        break;
      }
      case mu::cmVAR: {
        const int v = var_index(tok->Val.ptr);
        if (v < 0) return ExpressionTape();
        stack.push_back(v);  // the variable's own register: nothing to compute
        continue;
      }
      case mu::cmVAL:
        op.kind = Kind::kConst;
        op.k1 = tok->Val.data2;
        op.r = take();
        break;
      case mu::cmVARMUL:
      case mu::cmVARPOW2:
      case mu::cmVARPOW3:
      case mu::cmVARPOW4: {
        op.a = var_index(tok->Val.ptr);
        if (op.a < 0) return ExpressionTape();
        op.kind = tok->Cmd == mu::cmVARMUL    ? Kind::kVarMul
                  : tok->Cmd == mu::cmVARPOW2 ? Kind::kPow2
                  : tok->Cmd == mu::cmVARPOW3 ? Kind::kPow3
                                              : Kind::kPow4;
        op.k1 = tok->Val.data;
        op.k2 = tok->Val.data2;
        op.r = take();
        break;
      }
      case mu::cmFUNC: {
        const int argc = tok->Fun.argc;
        op.fn = tok->Fun.cb;
        if (argc >= 0) {
          if (argc > 3 || static_cast<int>(stack.size()) < argc) return ExpressionTape();
          int in[3] = {0, 0, 0};
          for (int k = argc - 1; k >= 0; --k) in[k] = pop();
          for (int k = 0; k < argc; ++k) give(in[k]);
          op.a = in[0];
          op.b = in[1];
          op.c = in[2];
          op.kind = argc == 0 ? Kind::kCall0 : argc == 1 ? UnaryKind(tok->Fun.cb) : argc == 2 ? Kind::kCall2 : Kind::kCall3;
        } else {
          const int n = -argc;  // variable argument count, stored negated
          if (n < 1 || n > kMaxArgs || static_cast<int>(stack.size()) < n) return ExpressionTape();
          op.kind = Kind::kCallN;
          op.argc = n;
          op.args.assign(stack.end() - n, stack.end());
          stack.resize(stack.size() - static_cast<std::size_t>(n));
          for (int r : op.args) give(r);
        }
        op.r = take();
        break;
      }
      case mu::cmIF:
        if (stack.empty()) return ExpressionTape();
        branches.push_back({pop(), -1});
        continue;
      case mu::cmELSE:
        if (branches.empty() || stack.empty()) return ExpressionTape();
        branches.back().then = pop();
        continue;
      case mu::cmENDIF: {
        if (branches.empty() || branches.back().then < 0 || stack.empty()) return ExpressionTape();
        const Branch br = branches.back();
        branches.pop_back();
        op.kind = Kind::kSelect;
        op.a = br.cond;
        op.b = br.then;
        op.c = pop();
        give(op.a);
        give(op.b);
        give(op.c);
        op.r = take();
        break;
      }
      default:
        return ExpressionTape();  // strings, bulk functions, assignments, user operators
    }
    stack.push_back(op.r);
    t.ops_.push_back(std::move(op));
  }
  if (stack.empty() || !branches.empty()) return ExpressionTape();
  t.outputs_ = stack;
  t.num_regs_ = std::max(next, 1);
  t.valid_ = true;
  return t;
}

int ExpressionTape::calls() const {
  int n = 0;
  for (const Op& op : ops_)
    n += op.kind == Kind::kCall0 || op.kind == Kind::kCall1 || op.kind == Kind::kCall2 || op.kind == Kind::kCall3 ||
         op.kind == Kind::kCallN;
  return n;
}

void ExpressionTape::Eval(int count, const double* a, int a_stride, int split, const double* b, int b_stride,
                          double* out, int out_stride, double* work) const {
  const int nv = num_vars_, no = outputs();
  for (int c0 = 0; c0 < count; c0 += kBlock) {
    const int len = std::min(kBlock, count - c0);
    auto reg = [&](int r) { return work + static_cast<std::size_t>(r) * kBlock; };
    for (int v = 0; v < nv; ++v) {
      double* rv = reg(v);
      if (v < split) {
        const double* src = a + static_cast<std::size_t>(c0) * a_stride + v;
        for (int i = 0; i < len; ++i) rv[i] = src[static_cast<std::size_t>(i) * a_stride];
      } else {
        const double* src = b + static_cast<std::size_t>(c0) * b_stride + (v - split);
        for (int i = 0; i < len; ++i) rv[i] = src[static_cast<std::size_t>(i) * b_stride];
      }
    }
    for (const Op& op : ops_) {
      double* r = reg(op.r);  // may be one of the operands' registers: entry-wise, so safe
      const double* x = reg(op.a);
      const double* y = reg(op.b);
      const double* z = reg(op.c);
      switch (op.kind) {
        case Kind::kConst: for (int i = 0; i < len; ++i) r[i] = op.k1; break;
        case Kind::kVarMul: for (int i = 0; i < len; ++i) r[i] = x[i] * op.k1 + op.k2; break;
        case Kind::kPow2: for (int i = 0; i < len; ++i) r[i] = x[i] * x[i]; break;
        case Kind::kPow3: for (int i = 0; i < len; ++i) r[i] = x[i] * x[i] * x[i]; break;
        case Kind::kPow4: for (int i = 0; i < len; ++i) r[i] = x[i] * x[i] * x[i] * x[i]; break;
        case Kind::kLe: for (int i = 0; i < len; ++i) r[i] = x[i] <= y[i]; break;
        case Kind::kGe: for (int i = 0; i < len; ++i) r[i] = x[i] >= y[i]; break;
        case Kind::kNeq: for (int i = 0; i < len; ++i) r[i] = x[i] != y[i]; break;
        case Kind::kEq: for (int i = 0; i < len; ++i) r[i] = x[i] == y[i]; break;
        case Kind::kLt: for (int i = 0; i < len; ++i) r[i] = x[i] < y[i]; break;
        case Kind::kGt: for (int i = 0; i < len; ++i) r[i] = x[i] > y[i]; break;
        case Kind::kAdd: for (int i = 0; i < len; ++i) r[i] = x[i] + y[i]; break;
        case Kind::kSub: for (int i = 0; i < len; ++i) r[i] = x[i] - y[i]; break;
        case Kind::kMul: for (int i = 0; i < len; ++i) r[i] = x[i] * y[i]; break;
        case Kind::kDiv: for (int i = 0; i < len; ++i) r[i] = x[i] / y[i]; break;
        case Kind::kPow: for (int i = 0; i < len; ++i) r[i] = mu::MathImpl<double>::Pow(x[i], y[i]); break;
        case Kind::kAnd: for (int i = 0; i < len; ++i) r[i] = x[i] && y[i]; break;
        case Kind::kOr: for (int i = 0; i < len; ++i) r[i] = x[i] || y[i]; break;
        case Kind::kSin: SinBlock(x, r, len); break;
        case Kind::kCos: CosBlock(x, r, len); break;
        case Kind::kExp: for (int i = 0; i < len; ++i) r[i] = std::exp(x[i]); break;
        case Kind::kLog: for (int i = 0; i < len; ++i) r[i] = std::log(x[i]); break;
        case Kind::kSqrt: for (int i = 0; i < len; ++i) r[i] = std::sqrt(x[i]); break;
        case Kind::kAbs: for (int i = 0; i < len; ++i) r[i] = (x[i] >= 0) ? x[i] : -x[i]; break;
        case Kind::kTanh: for (int i = 0; i < len; ++i) r[i] = std::tanh(x[i]); break;
        case Kind::kNeg: for (int i = 0; i < len; ++i) r[i] = -x[i]; break;
        case Kind::kCall0: for (int i = 0; i < len; ++i) r[i] = op.fn.call_fun<0>(); break;
        case Kind::kCall1: for (int i = 0; i < len; ++i) r[i] = op.fn.call_fun<1>(x[i]); break;
        case Kind::kCall2: for (int i = 0; i < len; ++i) r[i] = op.fn.call_fun<2>(x[i], y[i]); break;
        case Kind::kCall3: for (int i = 0; i < len; ++i) r[i] = op.fn.call_fun<3>(x[i], y[i], z[i]); break;
        case Kind::kCallN: {
          double argv[kMaxArgs];
          const int n = op.argc;
          for (int i = 0; i < len; ++i) {
            for (int k = 0; k < n; ++k) argv[k] = reg(op.args[static_cast<std::size_t>(k)])[i];
            r[i] = op.fn.call_multfun(argv, n);
          }
          break;
        }
        case Kind::kSelect: for (int i = 0; i < len; ++i) r[i] = x[i] != 0 ? y[i] : z[i]; break;
      }
    }
    for (int k = 0; k < no; ++k) {
      const double* rk = reg(outputs_[static_cast<std::size_t>(k)]);
      double* dst = out + static_cast<std::size_t>(c0) * out_stride + k;
      for (int i = 0; i < len; ++i) dst[static_cast<std::size_t>(i) * out_stride] = rk[i];
    }
  }
}

}  // namespace wcs::plants::detail
