#include "wcs/channel/channel_model.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <muParser.h>

#include "wcs/common/check.h"
#include "wcs/common/random.h"

namespace wcs::channel {

const char* ToString(FadingModel f) {
  return f == FadingModel::kGaussMarkov ? "gauss-markov" : "iid-exponential";
}

const char* ToString(SuccessModel s) {
  switch (s) {
    case SuccessModel::kSinrThreshold: return "sinr-threshold";
    case SuccessModel::kExpression: return "expression";
    default: return "exponential";
  }
}

bool ChannelModel::IsPaperChannel() const {
  return fading == FadingModel::kIidExponential && correlation.empty() && shadowing_db == 0.0 &&
         distance.empty() && success == SuccessModel::kExponential && interference.size() == 0;
}

double PathLossGain(double distance, double alpha) { return std::pow(std::max(distance, 1.0), -alpha); }

std::vector<double> ChannelModel::PathGains(int m) const {
  std::vector<double> a(m, 1.0);
  if (!distance.empty())
    for (int i = 0; i < m; ++i) a[i] = PathLossGain(distance[i], path_loss_exponent);
  return a;
}

Layout MakeLayout(int m, double area, std::uint64_t seed, const std::vector<double>& distance) {
  Layout l;
  l.tx.resize(m, 2);
  l.rx.resize(m, 2);
  random::RandomStream s(seed, random::Purpose::kLayout, 0, 0);
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  for (int j = 0; j < m; ++j) {
    const double x = area * s.Uniform(), y = area * s.Uniform(), angle = kTwoPi * s.Uniform();
    const double d = distance.empty() ? 1.0 : distance[j];
    l.tx(j, 0) = x;
    l.tx(j, 1) = y;
    l.rx(j, 0) = x + d * std::cos(angle);
    l.rx(j, 1) = y + d * std::sin(angle);
  }
  return l;
}

Eigen::MatrixXd LayoutGains(const Layout& layout, double alpha) {
  const Eigen::Index m = layout.tx.rows();
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(m, m);
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < m; ++j)
      if (i != j) G(i, j) = PathLossGain((layout.tx.row(j) - layout.rx.row(i)).norm(), alpha);
  return G;
}

void Interference(const Eigen::MatrixXd& G, const Eigen::Ref<const Eigen::MatrixXd>& p,
                  Eigen::Ref<Eigen::MatrixXd> I) {
  WCS_CHECK(G.rows() == p.rows() && G.cols() == p.rows() && I.rows() == p.rows() && I.cols() == p.cols(),
            "Interference: bad sizes");
  const Eigen::Index m = p.rows();
  for (Eigen::Index e = 0; e < p.cols(); ++e)
    for (Eigen::Index i = 0; i < m; ++i) {
      double s = 0.0;
      for (Eigen::Index j = 0; j < m; ++j)
        if (j != i) s += G(i, j) * p(j, e);
      I(i, e) = s;
    }
}

// ---------------------------------------------------------------------------------------------
// Success expressions

struct SuccessExpression::Impl {
  mu::Parser parser;
  double h = 0, p = 0, interference = 0;
  std::string text;
};

namespace {

constexpr const char* kKey = "channel.success.expression";

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

SuccessExpression::SuccessExpression(const std::string& expression, double p_max) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.text = expression;
  if (expression.find_first_not_of(" \t") == std::string::npos)
    throw InputError(kKey, "expected an expression of h, p and interference, got an empty string");
  for (std::size_t i = 0; i < expression.size(); ++i)
    if (static_cast<unsigned char>(expression[i]) < 0x20 && expression[i] != ' ' && expression[i] != '\t')
      throw InputError(kKey, "expected an expression of printable characters, got a control character at character " +
                                 std::to_string(i + 1));
  try {
    s.parser.DefineVar("h", &s.h);
    s.parser.DefineVar("p", &s.p);
    s.parser.DefineVar("interference", &s.interference);
    s.parser.SetExpr(expression);
    s.parser.Eval();
    if (s.parser.GetNumResults() != 1)
      throw InputError(kKey, "expected one expression, got " + std::to_string(s.parser.GetNumResults()) +
                                 " separated by commas in '" + expression + "'");
  } catch (const mu::Parser::exception_type& e) {
    std::string what = "in '" + expression + "'";
    if (e.GetPos() >= 0) what += " at character " + std::to_string(e.GetPos() + 1);
    if (e.GetCode() == mu::ecUNASSIGNABLE_TOKEN && !e.GetToken().empty())
      what += ": unknown name '" + e.GetToken() + "', expected h, p, interference, a function or _pi, _e";
    else
      what += ": " + e.GetMsg();
    throw InputError(kKey, what);
  }
  // The law must be a probability wherever the run can take it: a grid over the range.
  const double hs[] = {0, 1e-3, 0.01, 0.1, 0.3, 0.5, 1, 2, 3, 5, 10, 20};
  const double is[] = {0, 0.1, 1, 10};
  for (double h : hs)
    for (int k = 0; k <= 8; ++k)
      for (double in : is) {
        const double p = p_max * k / 8.0;
        s.h = h;
        s.p = p;
        s.interference = in;
        const double q = s.parser.Eval();
        if (!(q >= 0.0 && q <= 1.0))
          throw InputError(kKey, "expected a probability in [0, 1] for h >= 0, 0 <= p <= power_budget and "
                                 "interference >= 0, got " + Num(q) + " at h = " + Num(h) + ", p = " + Num(p) +
                                 ", interference = " + Num(in) + " in '" + expression + "'");
      }
}

SuccessExpression::~SuccessExpression() = default;

double SuccessExpression::operator()(double h, double p, double interference) const {
  Impl& s = *impl_;
  s.h = h;
  s.p = p;
  s.interference = interference;
  const double q = s.parser.Eval();
  if (!(q >= 0.0 && q <= 1.0)) {
    std::ostringstream os;
    os << kKey << ": the success probability '" << s.text << "' is " << q << " at h = " << h << ", p = " << p
       << ", interference = " << interference << ", expected a value in [0, 1]";
    throw NumericalError(os.str());
  }
  return q;
}

}  // namespace wcs::channel
