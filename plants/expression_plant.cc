#include "wcs/plants/expression_plant.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>
#include <thread>

#include <muParser.h>

#include "plants/expression_tape.h"

namespace wcs::plants {

bool ExpressionModel::operator==(const ExpressionModel& o) const {
  auto same_vec = [](const Vector& a, const Vector& b) {
    return a.size() == b.size() && (a.size() == 0 || a == b);
  };
  return states == o.states && inputs == o.inputs && params == o.params && f == o.f && dfdx == o.dfdx &&
         dfdu == o.dfdu && same_vec(x_op, o.x_op) && same_vec(u_op, o.u_op);
}

namespace {

// Slots are few (a handful per thread of the machine), so a plant stays small even when a
// scenario generates thousands.
int SlotCount() {
  const int want = std::max({8, 2 * omp_get_max_threads(), omp_get_num_procs()});
  return std::min(want, 256);
}

std::string Quote(const std::string& s) { return "\"" + s + "\""; }

std::string JoinNames(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s.empty() ? "none" : s;
}

std::string Num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

bool IsIdentifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

// Position of an assignment '=' (not part of ==, <=, >=, !=), or npos.
std::size_t AssignmentPosition(const std::string& e) {
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (e[i] != '=') continue;
    const char prev = i > 0 ? e[i - 1] : ' ';
    const char next = i + 1 < e.size() ? e[i + 1] : ' ';
    if (next == '=' || prev == '=' || prev == '<' || prev == '>' || prev == '!') continue;
    return i;
  }
  return std::string::npos;
}

// muparser's message without its own "at position N" (0-based), which we report from 1.
std::string StripPosition(std::string msg) {
  for (const char* pat : {" found at position ", " at position "}) {
    const std::size_t p = msg.find(pat);
    if (p == std::string::npos) continue;
    std::size_t end = p + std::char_traits<char>::length(pat);
    while (end < msg.size() && std::isdigit(static_cast<unsigned char>(msg[end]))) ++end;
    msg.erase(p, end - p);
  }
  while (!msg.empty() && (msg.back() == '.' || msg.back() == ' ')) msg.pop_back();
  if (!msg.empty()) msg[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(msg[0])));
  return msg;
}

// Where an expression sits in the model: field and indices, and its name for messages.
struct Site {
  std::string field;  // "f", "jacobian.dfdx", "jacobian.dfdu"
  int row = -1;
  int col = -1;
  std::string Name() const {
    std::string s = field;
    if (row >= 0) s += "[" + std::to_string(row) + "]";
    if (col >= 0) s += "[" + std::to_string(col) + "]";
    return s;
  }
};

// Deterministic test offsets in (-0.5, 0.5), different for every coordinate and point.
double TestOffset(int point, int coord) {
  return 0.5 * std::sin(12.9898 * (coord + 1) + 78.233 * (point + 1));
}

constexpr int kTestPoints = 3;

}  // namespace

// One complete set of compiled parsers with the storage their variables are bound to. `vars`
// holds x (n) then u (q); its address never changes after the parsers are bound.
struct ExpressionPlant::Workspace {
  std::unique_ptr<double[]> vars;
  std::vector<double> tape_work;  // registers of tape_ (RhsBatch), registers() x kBlock
  mu::Parser f;    // all of f, comma-separated: n results
  mu::Parser jac;  // dfdx row by row, then dfdu row by row: n (n + q) results
};

struct alignas(64) ExpressionPlant::Slot {
  std::atomic<bool> busy{false};
  std::atomic<Workspace*> ws{nullptr};
};

// A workspace held by one call; released by the destructor.
class ExpressionPlant::Lease {
 public:
  Lease(Slot* slot, Workspace* ws) : slot_(slot), ws_(ws) {}
  Lease(Lease&& o) noexcept : slot_(o.slot_), ws_(o.ws_) { o.slot_ = nullptr; }
  Lease(const Lease&) = delete;
  Lease& operator=(const Lease&) = delete;
  Lease& operator=(Lease&&) = delete;
  ~Lease() {
    if (slot_) slot_->busy.store(false, std::memory_order_release);
  }
  Workspace* ws() const { return ws_; }
  void set_ws(Workspace* ws) { ws_ = ws; }

 private:
  Slot* slot_;
  Workspace* ws_;
};

std::vector<std::string> ExpressionPlant::ReservedNames() {
  const mu::Parser p;
  std::vector<std::string> names;
  for (const auto& kv : p.GetFunDef()) names.push_back(kv.first);
  for (const auto& kv : p.GetConst()) names.push_back(kv.first);
  return names;
}

namespace {

class Checker {
 public:
  Checker(const ExpressionModel& m, const std::string& label) : m_(m), label_(label) {}

  [[noreturn]] void Fail(const std::string& field, int row, int col, const std::string& what) const {
    throw ExpressionError("plant '" + label_ + "': " + what, field, row, col);
  }

  void CheckNames() const {
    if (m_.states.empty()) Fail("states", -1, -1, "expected at least one state name, got an empty list");
    if (m_.inputs.empty()) Fail("inputs", -1, -1, "expected at least one input name, got an empty list");
    const std::vector<std::string> reserved = ExpressionPlant::ReservedNames();
    struct Seen {
      std::string name, kind;
    };
    std::vector<Seen> seen;
    auto check = [&](const std::string& field, int i, const std::string& name, const std::string& kind) {
      if (!IsIdentifier(name))
        Fail(field, i, -1,
             "expected a name of letters, digits and _ that does not start with a digit, got '" + name + "'");
      if (std::find(reserved.begin(), reserved.end(), name) != reserved.end())
        Fail(field, i, -1,
             "expected a name of your own, got '" + name + "', which is a muparser built-in (reserved: " +
                 JoinNames(reserved) + ")");
      for (const Seen& s : seen)
        if (s.name == name)
          Fail(field, i, -1, "expected distinct names, got '" + name + "' again (already " + s.kind + ")");
      seen.push_back({name, kind});
    };
    for (std::size_t i = 0; i < m_.states.size(); ++i) check("states", static_cast<int>(i), m_.states[i], "a state");
    for (std::size_t i = 0; i < m_.inputs.size(); ++i) check("inputs", static_cast<int>(i), m_.inputs[i], "an input");
    for (std::size_t i = 0; i < m_.params.size(); ++i) {
      check("params", static_cast<int>(i), m_.params[i].first, "a parameter");
      if (!std::isfinite(m_.params[i].second))
        Fail("params", static_cast<int>(i), -1, "expected a finite number, got " + Num(m_.params[i].second));
    }
  }

  void CheckShapes() const {
    const std::size_t n = m_.states.size(), q = m_.inputs.size();
    if (m_.f.size() != n)
      Fail("f", -1, -1,
           "expected " + std::to_string(n) + " expressions (one per state: " + JoinNames(m_.states) + "), got " +
               std::to_string(m_.f.size()));
    if (m_.has_jacobian()) {
      if (m_.dfdx.empty()) Fail("jacobian", -1, -1, "expected both dfdx and dfdu, got dfdu only");
      if (m_.dfdu.empty()) Fail("jacobian", -1, -1, "expected both dfdx and dfdu, got dfdx only");
      auto shape = [&](const std::string& field, const std::vector<std::vector<std::string>>& J, std::size_t cols,
                       const std::string& per) {
        if (J.size() != n)
          Fail(field, -1, -1,
               "expected " + std::to_string(n) + " rows (one per state: " + JoinNames(m_.states) + "), got " +
                   std::to_string(J.size()));
        for (std::size_t r = 0; r < n; ++r)
          if (J[r].size() != cols)
            Fail(field, static_cast<int>(r), -1,
                 "expected " + std::to_string(cols) + " entries (one per " + per + "), got " +
                     std::to_string(J[r].size()));
      };
      shape("jacobian.dfdx", m_.dfdx, n, "state: " + JoinNames(m_.states));
      shape("jacobian.dfdu", m_.dfdu, q, "input: " + JoinNames(m_.inputs));
    }
    if (m_.x_op.size() != 0 && static_cast<std::size_t>(m_.x_op.size()) != n)
      Fail("operating_point.x", -1, -1,
           "expected " + std::to_string(n) + " values (one per state), got " + std::to_string(m_.x_op.size()));
    if (m_.u_op.size() != 0 && static_cast<std::size_t>(m_.u_op.size()) != q)
      Fail("operating_point.u", -1, -1,
           "expected " + std::to_string(q) + " values (one per input), got " + std::to_string(m_.u_op.size()));
    for (Eigen::Index j = 0; j < m_.x_op.size(); ++j)
      if (!std::isfinite(m_.x_op[j]))
        Fail("operating_point.x", static_cast<int>(j), -1, "expected a finite number, got " + Num(m_.x_op[j]));
    for (Eigen::Index j = 0; j < m_.u_op.size(); ++j)
      if (!std::isfinite(m_.u_op[j]))
        Fail("operating_point.u", static_cast<int>(j), -1, "expected a finite number, got " + Num(m_.u_op[j]));
  }

  // Parses one expression alone, so that an error names it and its position; evaluates it at
  // (x*, u*) and checks the value is finite.
  void CheckExpression(const Site& site, const std::string& expr) const {
    const std::string where = site.Name() + " = " + Quote(expr);
    if (expr.find_first_not_of(" \t") == std::string::npos)
      Fail(site.field, site.row, site.col, "expected an expression, got an empty string");
    // muparser reads an expression as a C string: a NUL (or another control byte) would end it
    // early here but not once the expressions are joined, so no control character is accepted.
    for (std::size_t i = 0; i < expr.size(); ++i)
      if (static_cast<unsigned char>(expr[i]) < 0x20 && expr[i] != ' ' && expr[i] != '\t')
        Fail(site.field, site.row, site.col,
             "expected an expression of printable characters, got a control character (byte " +
                 std::to_string(static_cast<unsigned>(static_cast<unsigned char>(expr[i]))) + ") at character " +
                 std::to_string(i + 1));
    if (const std::size_t a = AssignmentPosition(expr); a != std::string::npos)
      Fail(site.field, site.row, site.col,
           "in " + Quote(expr) + " at character " + std::to_string(a + 1) +
               ": expected an expression, got an assignment '=' (use == to compare)");
    std::vector<double> vars(m_.states.size() + m_.inputs.size());
    mu::Parser p;
    try {
      Bind(p, vars.data());
      p.SetExpr(expr);
      Load(vars.data());
      const double v = p.Eval();
      if (p.GetNumResults() != 1)
        Fail(site.field, site.row, site.col,
             "in " + Quote(expr) + ": expected one expression, got " + std::to_string(p.GetNumResults()) +
                 " separated by commas");
      if (!std::isfinite(v))
        Fail(site.field, site.row, site.col,
             "expression " + Quote(expr) + " is " + Num(v) + " at the operating point (" + OperatingPoint() +
                 "), expected a finite value");
    } catch (const mu::Parser::exception_type& e) {
      std::string what = "in " + Quote(expr);
      const int pos = e.GetPos();
      // muparser counts from 0 and puts "end of expression" just past a trailing blank.
      if (pos >= 0 && static_cast<std::size_t>(pos) < expr.size())
        what += " at character " + std::to_string(pos + 1);
      else if (pos >= 0)
        what += " at the end";
      if (e.GetCode() == mu::ecUNASSIGNABLE_TOKEN && !e.GetToken().empty())
        what += ": unknown name '" + e.GetToken() + "', expected a state (" + JoinNames(m_.states) +
                "), an input (" + JoinNames(m_.inputs) + "), a parameter (" + JoinNames(ParamNames()) +
                "), a function or _pi, _e";
      else
        what += ": " + StripPosition(e.GetMsg());
      Fail(site.field, site.row, site.col, what);
    }
  }

  std::vector<std::string> ParamNames() const {
    std::vector<std::string> v;
    for (const auto& p : m_.params) v.push_back(p.first);
    return v;
  }

  // Binds states and inputs to vars[0..n+q) and defines the parameters as constants.
  void Bind(mu::Parser& p, double* vars) const {
    const std::size_t n = m_.states.size();
    for (std::size_t j = 0; j < n; ++j) p.DefineVar(m_.states[j], vars + j);
    for (std::size_t j = 0; j < m_.inputs.size(); ++j) p.DefineVar(m_.inputs[j], vars + n + j);
    for (const auto& [name, value] : m_.params) p.DefineConst(name, value);
  }

  void Load(double* vars) const {
    const std::size_t n = m_.states.size();
    for (std::size_t j = 0; j < n; ++j) vars[j] = m_.x_op[static_cast<Eigen::Index>(j)];
    for (std::size_t j = 0; j < m_.inputs.size(); ++j) vars[n + j] = m_.u_op[static_cast<Eigen::Index>(j)];
  }

  std::string OperatingPoint() const {
    std::string s;
    for (std::size_t j = 0; j < m_.states.size(); ++j)
      s += (s.empty() ? "" : ", ") + m_.states[j] + " = " + Num(m_.x_op[static_cast<Eigen::Index>(j)]);
    for (std::size_t j = 0; j < m_.inputs.size(); ++j)
      s += ", " + m_.inputs[j] + " = " + Num(m_.u_op[static_cast<Eigen::Index>(j)]);
    return s;
  }

 private:
  const ExpressionModel& m_;
  const std::string& label_;
};

std::string JoinExpressions(const std::vector<std::string>& exprs) {
  std::string s;
  for (std::size_t i = 0; i < exprs.size(); ++i) s += (i ? ", " : "") + exprs[i];
  return s;
}

}  // namespace

ExpressionPlant::ExpressionPlant(ExpressionModel model, std::string label)
    : model_(std::move(model)), label_(std::move(label)) {
  const Checker check(model_, label_);
  check.CheckNames();
  check.CheckShapes();
  const int n = state_dim(), q = input_dim();
  if (model_.x_op.size() == 0) model_.x_op = Vector::Zero(n);
  if (model_.u_op.size() == 0) model_.u_op = Vector::Zero(q);
  for (int i = 0; i < n; ++i) check.CheckExpression({"f", i, -1}, model_.f[static_cast<std::size_t>(i)]);
  if (model_.has_jacobian()) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j)
        check.CheckExpression({"jacobian.dfdx", i, j}, model_.dfdx[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]);
      for (int j = 0; j < q; ++j)
        check.CheckExpression({"jacobian.dfdu", i, j}, model_.dfdu[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]);
    }
  }
  SetOperatingPoint(model_.x_op, model_.u_op);

  const int slots = SlotCount();
  slots_ = std::make_unique<Slot[]>(static_cast<std::size_t>(slots));
  slot_count_ = slots;
  {
    std::unique_ptr<Workspace> ws = MakeWorkspace();
    detail::ExpressionTape tape = detail::ExpressionTape::Compile(ws->f, ws->vars.get(), n + q);
    if (tape.valid() && tape.outputs() == n) {
      tape_ = std::make_unique<detail::ExpressionTape>(std::move(tape));
      ws->tape_work.resize(static_cast<std::size_t>(tape_->registers()) * detail::ExpressionTape::kBlock);
    }
    slots_[0].ws.store(ws.get(), std::memory_order_release);
    owned_.push_back(std::move(ws));
  }

  // The operating point must be an equilibrium (the same rule as rl::PlantSpec::Validate, said
  // here with the expression that breaks it).
  const Vector f0 = Evaluate(model_.x_op, model_.u_op);
  const double tol = 1e-9 * std::max(1.0, model_.x_op.norm());
  if (!(f0.norm() <= tol)) {
    Eigen::Index worst = 0;
    f0.cwiseAbs().maxCoeff(&worst);
    check.Fail("operating_point", -1, -1,
               "expected an equilibrium f(x*, u*) = 0 (|f| <= " + Num(tol) + "), got f[" + std::to_string(worst) +
                   "] = " + Quote(model_.f[static_cast<std::size_t>(worst)]) + " = " + Num(f0[worst]) + " at " +
                   check.OperatingPoint());
  }

  // Test points z* + d around the operating point, d_j in (-0.5, 0.5) max(1, |z*_j|).
  const double base = std::cbrt(std::numeric_limits<double>::epsilon());
  std::vector<std::pair<Vector, Vector>> points = {{model_.x_op, model_.u_op}};
  for (int k = 0; k < kTestPoints; ++k) {
    Vector x = model_.x_op, u = model_.u_op;
    for (int j = 0; j < n; ++j) x[j] += TestOffset(k, j) * std::max(1.0, std::abs(x[j]));
    for (int j = 0; j < q; ++j) u[j] += TestOffset(k, n + j) * std::max(1.0, std::abs(u[j]));
    points.emplace_back(x, u);
  }
  // Central differences at (x, u) with the step rule of plants/linearisation.cc.
  auto central = [&](const Vector& x0, const Vector& u0, Matrix& Jx, Matrix& Ju, Vector& h) {
    Jx.resize(n, n);
    Ju.resize(n, q);
    h.resize(n + q);
    Vector x = x0, u = u0;
    for (int j = 0; j < n + q; ++j) {
      double& z = j < n ? x[j] : u[j - n];
      const double z0 = z;
      h[j] = base * std::max(1.0, std::abs(z0));
      z = z0 + h[j];
      const Vector fp = Evaluate(x, u);
      z = z0 - h[j];
      const Vector fm = Evaluate(x, u);
      z = z0;
      const Vector col = (fp - fm) / (2.0 * h[j]);
      if (j < n) Jx.col(j) = col;
      else Ju.col(j - n) = col;
    }
  };

  // A given Jacobian must agree with central differences wherever both are finite.
  if (model_.has_jacobian()) {
    for (std::size_t k = 0; k < points.size(); ++k) {
      const auto& [x, u] = points[k];
      const Vector fx = Evaluate(x, u);
      Matrix Ax, Au, Jx, Ju;
      Vector h;
      Jacobian(x.data(), u.data(), Ax, Au);
      central(x, u, Jx, Ju, h);
      if (!fx.allFinite() || !Ax.allFinite() || !Au.allFinite() || !Jx.allFinite() || !Ju.allFinite()) continue;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n + q; ++j) {
          const double a = j < n ? Ax(i, j) : Au(i, j - n);
          const double d = j < n ? Jx(i, j) : Ju(i, j - n);
          // Central differences are good to about 1e-10 relative; rounding adds eps |f| / h.
          const double tol_ij = 1e-6 * (1.0 + std::abs(d)) +
                                1e3 * std::numeric_limits<double>::epsilon() * (1.0 + std::abs(fx[i])) / h[j];
          if (std::abs(a - d) <= tol_ij) continue;
          const bool dx = j < n;
          const std::string var = dx ? model_.states[static_cast<std::size_t>(j)] : model_.inputs[static_cast<std::size_t>(j - n)];
          std::string at;
          for (int c = 0; c < n; ++c) at += (c ? ", " : "") + model_.states[static_cast<std::size_t>(c)] + " = " + Num(x[c]);
          for (int c = 0; c < q; ++c) at += ", " + model_.inputs[static_cast<std::size_t>(c)] + " = " + Num(u[c]);
          const std::string& expr = dx ? model_.dfdx[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]
                                       : model_.dfdu[static_cast<std::size_t>(i)][static_cast<std::size_t>(j - n)];
          check.Fail(dx ? "jacobian.dfdx" : "jacobian.dfdu", i, dx ? j : j - n,
                     "expected d f[" + std::to_string(i) + "] / d " + var + ", got " + Quote(expr) + " = " + Num(a) +
                         " at " + (k == 0 ? "the operating point" : "the test point") + " (" + at +
                         ") where central differences give " + Num(d));
        }
    }
  }

  // Affine in (x, u)? Then f(z) = f(z*) + J (z - z*) at every test point, to rounding.
  {
    Matrix Jx, Ju;
    Vector h;
    central(model_.x_op, model_.u_op, Jx, Ju, h);
    bool affine = Jx.allFinite() && Ju.allFinite();
    for (std::size_t k = 1; affine && k < points.size(); ++k) {
      const auto& [x, u] = points[k];
      const Vector dx = x - model_.x_op, du = u - model_.u_op;
      const Vector fz = Evaluate(x, u);
      const Vector lin = f0 + Jx * dx + Ju * du;
      const double scale = 1.0 + fz.lpNorm<Eigen::Infinity>() + f0.lpNorm<Eigen::Infinity>() +
                           (Jx.cwiseAbs() * dx.cwiseAbs() + Ju.cwiseAbs() * du.cwiseAbs()).lpNorm<Eigen::Infinity>();
      affine = fz.allFinite() && (fz - lin).lpNorm<Eigen::Infinity>() <= 1e-8 * scale;
    }
    linear_ = affine;
  }
}

ExpressionPlant::~ExpressionPlant() = default;

std::unique_ptr<ExpressionPlant::Workspace> ExpressionPlant::MakeWorkspace() const {
  const int n = state_dim(), q = input_dim();
  auto ws = std::make_unique<Workspace>();
  ws->vars = std::make_unique<double[]>(static_cast<std::size_t>(n + q));
  const Checker check(model_, label_);
  check.Bind(ws->f, ws->vars.get());
  ws->f.SetExpr(JoinExpressions(model_.f));
  check.Load(ws->vars.get());
  int results = 0;
  ws->f.Eval(results);  // compiles to bytecode now, not in the first Rhs
  WCS_CHECK(results == n, "expected " << n << " results from f, got " << results);
  if (model_.has_jacobian()) {
    std::vector<std::string> all;
    for (const auto& row : model_.dfdx) all.insert(all.end(), row.begin(), row.end());
    for (const auto& row : model_.dfdu) all.insert(all.end(), row.begin(), row.end());
    check.Bind(ws->jac, ws->vars.get());
    ws->jac.SetExpr(JoinExpressions(all));
    ws->jac.Eval(results);
    WCS_CHECK(results == n * (n + q), "expected " << n * (n + q) << " Jacobian results, got " << results);
  }
  if (tape_) ws->tape_work.resize(static_cast<std::size_t>(tape_->registers()) * detail::ExpressionTape::kBlock);
  return ws;
}

ExpressionPlant::Lease ExpressionPlant::Acquire() const {
  const int count = slot_count_;
  const int hint = omp_get_thread_num() % count;
  for (;;) {
    for (int k = 0; k < count; ++k) {
      Slot& s = slots_[static_cast<std::size_t>((hint + k) % count)];
      if (s.busy.load(std::memory_order_relaxed) || s.busy.exchange(true, std::memory_order_acquire)) continue;
      Lease lease(&s, s.ws.load(std::memory_order_acquire));
      if (lease.ws() == nullptr) {
        // First use of this slot: compile a workspace for it (allocates, once per slot). Should
        // that throw, `lease` frees the slot again.
        std::unique_ptr<Workspace> made = MakeWorkspace();
        Workspace* ws = made.get();
        {
          const std::lock_guard<std::mutex> lock(mutex_);
          owned_.push_back(std::move(made));
        }
        s.ws.store(ws, std::memory_order_release);
        lease.set_ws(ws);
      }
      return lease;
    }
    std::this_thread::yield();  // more threads than slots are evaluating: wait for one
  }
}

void ExpressionPlant::Rhs(const double* x, const double* u, double* dx) const {
  const int n = state_dim(), q = input_dim();
  try {
    const Lease lease = Acquire();
    Workspace& ws = *lease.ws();
    std::copy(x, x + n, ws.vars.get());
    std::copy(u, u + q, ws.vars.get() + n);
    int results = 0;
    const double* r = ws.f.Eval(results);
    std::copy(r, r + n, dx);
  } catch (...) {
    // Only a failed first compilation for a new slot (out of memory) can get here; CVODE and
    // the callers report non-finite values.
    std::fill(dx, dx + n, std::numeric_limits<double>::quiet_NaN());
  }
}

bool ExpressionPlant::has_batched_rhs() const { return tape_ != nullptr; }

void ExpressionPlant::RhsBatch(int count, const double* x, int x_stride, const double* u, int u_stride, double* dx,
                               int dx_stride) const {
  if (!tape_) {
    Plant::RhsBatch(count, x, x_stride, u, u_stride, dx, dx_stride);
    return;
  }
  const int n = state_dim();
  try {
    const Lease lease = Acquire();
    tape_->Eval(count, x, x_stride, n, u, u_stride, dx, dx_stride, lease.ws()->tape_work.data());
  } catch (...) {
    // As in Rhs: only a failed first compilation for a new slot can get here.
    for (int c = 0; c < count; ++c)
      std::fill(dx + static_cast<std::size_t>(c) * dx_stride, dx + static_cast<std::size_t>(c) * dx_stride + n,
                std::numeric_limits<double>::quiet_NaN());
  }
}

void ExpressionPlant::Jacobian(const double* x, const double* u, Matrix& dfdx, Matrix& dfdu) const {
  WCS_CHECK(has_jacobian(), "plant '" << label_ << "' has no Jacobian expressions");
  const int n = state_dim(), q = input_dim();
  dfdx.resize(n, n);
  dfdu.resize(n, q);
  try {
    const Lease lease = Acquire();
    Workspace& ws = *lease.ws();
    std::copy(x, x + n, ws.vars.get());
    std::copy(u, u + q, ws.vars.get() + n);
    int results = 0;
    const double* r = ws.jac.Eval(results);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) dfdx(i, j) = *r++;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < q; ++j) dfdu(i, j) = *r++;
  } catch (...) {
    // As in Rhs: called from CVODE, so never throws; non-finite entries are reported there.
    dfdx.setConstant(std::numeric_limits<double>::quiet_NaN());
    dfdu.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
}

}  // namespace wcs::plants
