#include "wcs/rl/dp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "wcs/common/check.h"

namespace wcs::rl {

namespace {

std::string Num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// E_z V(c + sigma z) over the tensor Gauss-Hermite rule, V from the G values `g`.
double Smooth(const policy::DpGrid& grid, const double* g, const double* c, const double* sigma,
              const std::vector<double>& z, const std::vector<double>& w) {
  const int m = static_cast<int>(grid.axes.size());
  const int n = static_cast<int>(z.size());
  double sum = 0.0;
  if (m == 1) {
    for (int a = 0; a < n; ++a) {
      const double d = c[0] + sigma[0] * z[a];
      sum += w[a] * grid.Interpolate(g, &d);
    }
    return sum;
  }
  for (int a = 0; a < n; ++a) {
    double row = 0.0;
    for (int b = 0; b < n; ++b) {
      const double d[2] = {c[0] + sigma[0] * z[a], c[1] + sigma[1] * z[b]};
      row += w[b] * grid.Interpolate(g, d);
    }
    sum += w[a] * row;
  }
  return sum;
}

}  // namespace

void GaussHermiteNormal(int n, std::vector<double>* nodes, std::vector<double>* weights) {
  WCS_REQUIRE(n >= 1 && n <= 200, "Gauss-Hermite nodes: expected 1 to 200, got " << n);
  // Golub-Welsch for the probabilists' Hermite polynomials: Jacobi matrix with off-diagonal sqrt(k).
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
  for (int k = 1; k < n; ++k) J(k, k - 1) = J(k - 1, k) = std::sqrt(static_cast<double>(k));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(J);
  nodes->resize(n);
  weights->resize(n);
  double total = 0.0;
  for (int k = 0; k < n; ++k) {
    (*nodes)[k] = es.eigenvalues()[k];
    (*weights)[k] = es.eigenvectors()(0, k) * es.eigenvectors()(0, k);
    total += (*weights)[k];
  }
  for (double& v : *weights) v /= total;
  // Exactly symmetric, so that even functions stay even.
  for (int k = 0; k < n / 2; ++k) {
    const double x = 0.5 * ((*nodes)[n - 1 - k] - (*nodes)[k]), v = 0.5 * ((*weights)[k] + (*weights)[n - 1 - k]);
    (*nodes)[k] = -x;
    (*nodes)[n - 1 - k] = x;
    (*weights)[k] = (*weights)[n - 1 - k] = v;
  }
  if (n % 2) (*nodes)[n / 2] = 0.0;
}

void FadingRule(int n, double rate, std::vector<double>* nodes, std::vector<double>* weights) {
  WCS_REQUIRE(n >= 2 && n <= 10000, "fading bins: expected 2 to 10000, got " << n);
  // In v = exp(-rate h) (uniform on (0, 1) for h ~ Exp(rate)), bins [v_{j+1}, v_j] with
  // v_j = exp(-j c), c = 12 ln 2 / n: equal widths c / rate in h, the last one [0, v_{n-1}]
  // (h from (n-1) c / rate to infinity). Three Gauss-Legendre points in v per bin.
  static const double x[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
  static const double w[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
  const double c = 12.0 * std::log(2.0) / n;
  nodes->clear();
  weights->clear();
  for (int j = 0; j < n; ++j) {
    const double hi = std::exp(-j * c), lo = j + 1 < n ? std::exp(-(j + 1) * c) : 0.0;
    for (int k = 0; k < 3; ++k) {
      const double v = lo + (hi - lo) * 0.5 * (x[k] + 1.0);
      nodes->push_back(-std::log(v) / rate);
      weights->push_back(w[k] * 0.5 * (hi - lo));
    }
  }
}

double ConstantAllocationCost(const std::vector<policy::DpPlant>& plants, const std::vector<double>& p, int horizon) {
  WCS_CHECK(p.size() == plants.size(), "ConstantAllocationCost: " << p.size() << " powers for " << plants.size() << " plants");
  double J = 0.0;
  for (std::size_t i = 0; i < plants.size(); ++i) {
    const policy::DpPlant& pl = plants[i];
    const double q = p[i] / (pl.fading_rate + p[i]);
    const double a = q * pl.a_closed * pl.a_closed + (1 - q) * pl.a_open * pl.a_open;
    double s = pl.initial_var;
    for (int t = 1; t <= horizon; ++t) {
      s = a * s + pl.noise_var;
      J += pl.cost_q * s;
    }
  }
  return J;
}

std::vector<policy::DpPlant> DpPlants(const System& system, const std::string& where) {
  const ScenarioSpec& spec = system.spec();
  WCS_REQUIRE(system.m() == 1 || system.m() == 2,
              where << ": plants: expected 1 or 2 plants (wcs dp), got " << system.m());
  WCS_REQUIRE(spec.dynamics != Dynamics::kNonlinear,
              where << ": dynamics: expected linear or linearised (wcs dp), got " << ToString(spec.dynamics));
  WCS_REQUIRE(spec.observation_state_variance == 0.0,
              where << ": observation.state_variance: expected 0 (wcs dp needs exact observations), got "
                    << Num(spec.observation_state_variance));
  WCS_REQUIRE(spec.fading_delay == 0,
              where << ": observation.fading_delay: expected 0 (wcs dp needs the current fading), got " << spec.fading_delay);
  WCS_REQUIRE(spec.observation_fading_variance == 0.0,
              where << ": observation.fading_variance: expected 0 (wcs dp needs exact observations), got "
                    << Num(spec.observation_fading_variance));
  WCS_REQUIRE(spec.loss_action == LossAction::kOperatingPoint,
              where << ": loss_action: expected operating-point (wcs dp: under hold the last input is part of the state), got "
                    << ToString(spec.loss_action));
  WCS_REQUIRE(spec.estimator == Estimator::kNone,
              where << ": observation.estimator: expected none (wcs dp needs exact observations), got " << ToString(spec.estimator));
  WCS_REQUIRE(spec.channel_delay == 0,
              where << ": channel.delay: expected 0 (wcs dp: under a delay the packet in flight is part of the state), got "
                    << spec.channel_delay);
  for (int i = 0; i < system.m(); ++i)
    WCS_REQUIRE(system.plants()[i].input_limits.size() == 0,
                where << ": plants[" << i << "].input_limits: expected none (wcs dp: its value function assumes "
                                            "unsaturated inputs), got limits on plant '" << system.plants()[i].name << "'");
  WCS_REQUIRE(!system.layout().scheduled(),
              where << ": channel.channels: expected every plant to transmit (absent or " << system.m()
                    << ", wcs dp has no scheduling), got " << spec.channels);
  const channel::ChannelModel& ch = spec.channel;
  // Gauss-Markov fading alone (no shadowing, path loss, other success law or interference) is
  // handled for one plant, by GaussMarkovCost (the fading is then part of the state).
  channel::ChannelModel iid = ch;
  iid.fading = channel::FadingModel::kIidExponential;
  iid.correlation.clear();
  const bool gauss_markov = ch.fading == channel::FadingModel::kGaussMarkov && iid.IsPaperChannel();
  WCS_REQUIRE(!gauss_markov || system.m() == 1,
              where << ": channel.fading.model: expected iid-exponential with two plants (wcs dp handles "
                       "Gauss-Markov fading for one plant only: the fading of each plant adds a dimension to the "
                       "state), got gauss-markov");
  WCS_REQUIRE(ch.IsPaperChannel() || gauss_markov,
              where << ": channel: expected the paper's channel (wcs dp handles i.i.d. exponential fading, or "
                       "Gauss-Markov fading for one plant, with the exponential success law only), got fading "
                    << channel::ToString(ch.fading) << (ch.shadowing_db > 0 ? " with shadowing" : "")
                    << (ch.distance.empty() ? "" : " with path loss") << ", success " << channel::ToString(ch.success)
                    << (ch.interference.size() != 0 ? " with interference" : ""));
  std::vector<policy::DpPlant> out;
  for (int i = 0; i < system.m(); ++i) {
    const PlantModel& pm = system.plants()[i];
    WCS_REQUIRE(pm.n == 1, where << ": plants[" << i << "] (" << pm.name
                                 << "): expected a scalar plant (state dimension 1, wcs dp), got dimension " << pm.n);
    policy::DpPlant p;
    p.a_open = pm.discretisation.A(0, 0);
    p.a_closed = (pm.discretisation.A - pm.discretisation.B * pm.K)(0, 0);
    p.cost_q = pm.cost_Q(0, 0);
    p.noise_var = (pm.W_factor * pm.W_factor.transpose())(0, 0);
    p.initial_var = (pm.S0_factor * pm.S0_factor.transpose())(0, 0);
    p.fading_rate = pm.fading_rate;
    p.x_op = pm.x_op[0];
    const double v = std::max(p.noise_var, p.initial_var);
    p.scale = v > 0 ? std::sqrt(v) : 1.0;
    out.push_back(p);
  }
  return out;
}

double DpFadingCorrelation(const System& system, bool* gauss_markov) {
  const channel::ChannelModel& ch = system.spec().channel;
  *gauss_markov = ch.fading == channel::FadingModel::kGaussMarkov;
  return *gauss_markov && !ch.correlation.empty() ? ch.correlation[0] : 0.0;
}

namespace {

// The 4-point Lagrange stencil of u on the uniform grid 0, du, ..., (n-1) du (n >= 4): the first
// node and the weights; beyond the last node, the last node's value.
void Stencil(double u, double du, int n, int* first, double w[4]) {
  if (u >= (n - 1) * du) {
    *first = n - 4;
    w[0] = w[1] = w[2] = 0.0;
    w[3] = 1.0;
    return;
  }
  const int k = std::clamp(static_cast<int>(u / du), 1, n - 3);  // the interval [k, k + 1]
  *first = k - 1;
  const double t = u / du - (k - 1);  // in node units from the stencil's first node
  for (int a = 0; a < 4; ++a) {
    double v = 1.0;
    for (int b = 0; b < 4; ++b)
      if (b != a) v *= (t - b) / (a - b);
    w[a] = v;
  }
}

}  // namespace

double GaussMarkovCost(const policy::DpPlant& plant, double rho, double p, int horizon, const GaussMarkovOptions& o) {
  WCS_REQUIRE(std::isfinite(rho) && rho >= 0 && rho < 1, "correlation: expected rho in [0, 1), got " << rho);
  WCS_REQUIRE(std::isfinite(p) && p >= 0, "power: expected p >= 0, got " << p);
  WCS_REQUIRE(horizon >= 1 && horizon <= 100000, "horizon: expected 1 to 100000 steps, got " << horizon);
  WCS_REQUIRE(o.nodes >= 4 && o.nodes <= 20000, "nodes: expected 4 to 20000, got " << o.nodes);
  WCS_REQUIRE(std::isfinite(o.u_max) && o.u_max > 0 && o.u_max <= 1000, "u_max: expected (0, 1000], got " << o.u_max);
  WCS_REQUIRE(o.quadrature >= 1 && o.quadrature <= 200, "quadrature: expected 1 to 200 nodes, got " << o.quadrature);
  const int n = o.nodes;
  const double du = o.u_max / (n - 1), s = std::sqrt(1.0 - rho * rho), r2 = std::sqrt(0.5);
  std::vector<double> z, wz;
  GaussHermiteNormal(o.quadrature, &z, &wz);
  const int nq = o.quadrature;
  // The transition as a matrix on the grid: row j is E[F(u') | u_j] = sum_k M(j, k) F(u_k).
  // Row n is the stationary law's expectation E[F(u_0)] (u_0 ~ Exp(1): the same rule at rho = 0).
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 1, n);
  for (int j = 0; j <= n; ++j) {
    const double c = j < n ? rho * std::sqrt(j * du) : 0.0, sd = j < n ? s : 1.0;
    for (int a = 0; a < nq; ++a)
      for (int b = 0; b < nq; ++b) {
        const double re = c + sd * r2 * z[a], im = sd * r2 * z[b];
        int first;
        double w[4];
        Stencil(re * re + im * im, du, n, &first, w);
        for (int k = 0; k < 4; ++k) M(j, first + k) += wz[a] * wz[b] * w[k];
      }
  }
  const double ac2 = plant.a_closed * plant.a_closed, ao2 = plant.a_open * plant.a_open;
  Eigen::VectorXd m(n), alpha = Eigen::VectorXd::Zero(n), beta = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    const double q = -std::expm1(-(j * du / plant.fading_rate) * p);
    m[j] = q * ac2 + (1 - q) * ao2;
  }
  const auto T = M.topRows(n);
  for (int t = horizon - 1; t >= 0; --t) {
    const Eigen::VectorXd abar = T * alpha, bbar = T * beta;
    for (int j = 0; j < n; ++j) {
      const double g = plant.cost_q + abar[j];
      alpha[j] = g * m[j];
      beta[j] = g * plant.noise_var + bbar[j];
    }
  }
  return plant.initial_var * M.row(n).dot(alpha) + M.row(n).dot(beta);
}

GaussMarkovStudy GaussMarkovCostWithErrorBound(const policy::DpPlant& plant, double rho, double p, int horizon,
                                               const GaussMarkovOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  GaussMarkovStudy st;
  st.value = GaussMarkovCost(plant, rho, p, horizon, o);
  std::vector<std::pair<std::string, GaussMarkovOptions>> runs;
  GaussMarkovOptions r = o;
  r.nodes = 2 * o.nodes - 1;
  runs.push_back({"grid step halved (" + std::to_string(r.nodes) + " nodes)", r});
  r = o;
  r.u_max = 1.5 * o.u_max;
  r.nodes = 1 + static_cast<int>(std::lround(1.5 * (o.nodes - 1)));
  runs.push_back({"grid end x1.5 at the same step (u_max " + Num(r.u_max) + ", " + std::to_string(r.nodes) + " nodes)", r});
  r = o;
  r.quadrature = 2 * o.quadrature;
  runs.push_back({"Gauss-Hermite nodes doubled (" + std::to_string(r.quadrature) + " per component)", r});
  double sum = 0.0;
  for (const auto& [what, ro] : runs) {
    const auto r0 = std::chrono::steady_clock::now();
    DpRefinement ref;
    ref.what = what;
    ref.value = GaussMarkovCost(plant, rho, p, horizon, ro);
    ref.delta = ref.value - st.value;
    ref.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
    sum += std::abs(ref.delta);
    st.refinements.push_back(ref);
  }
  st.bound = 2.0 * sum;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

DpSolution SolveDp(const System& system, int horizon, const DpOptions& o, const std::string& where) {
  WCS_REQUIRE(horizon >= 1 && horizon <= 100000, "horizon: expected 1 to 100000 steps, got " << horizon);
  WCS_REQUIRE(o.nodes >= 4 && o.nodes <= 2000, "nodes: expected 4 to 2000 per plant, got " << o.nodes);
  WCS_REQUIRE(std::isfinite(o.box) && o.box > 1.0 && o.box <= 1e12, "box: expected a half-width in (1, 1e12] scales, got " << o.box);
  WCS_REQUIRE(o.fading_points >= 2 && o.fading_points <= 10000, "fading bins: expected 2 to 10000, got " << o.fading_points);
  WCS_REQUIRE(o.noise_points >= 1 && o.noise_points <= 200, "noise points: expected 1 to 200, got " << o.noise_points);
  WCS_REQUIRE(o.action_points >= 3 && o.action_points <= 100000, "action points: expected 3 to 100000, got " << o.action_points);
  WCS_REQUIRE(o.threads >= 1 && o.threads <= 1024, "threads: expected 1 to 1024, got " << o.threads);
  const auto t0 = std::chrono::steady_clock::now();

  DpSolution sol;
  policy::DpTable& tb = sol.table;
  tb.scenario = system.spec().name;
  tb.horizon = horizon;
  tb.p_max = system.spec().p_max;
  tb.action_points = o.action_points;
  tb.plants = DpPlants(system, where);
  bool gauss_markov = false;
  DpFadingCorrelation(system, &gauss_markov);
  WCS_REQUIRE(!gauss_markov, where << ": channel.fading.model: expected iid-exponential (the grid dynamic program; "
                                      "Gauss-Markov fading of one plant is GaussMarkovCost's), got gauss-markov");
  const int m = tb.m();
  for (const policy::DpPlant& p : tb.plants) {
    policy::DpAxis ax;
    ax.nodes = o.nodes;
    ax.scale = p.scale;
    ax.xi_max = std::asinh(o.box);
    tb.grid.axes.push_back(ax);
  }
  const policy::DpGrid& grid = tb.grid;
  const int Ng = grid.size();
  const int K = o.action_points;
  const double P = tb.p_max;

  std::vector<double> z, wz;
  GaussHermiteNormal(o.noise_points, &z, &wz);
  std::vector<std::vector<double>> hb(m), hw(m);
  for (int i = 0; i < m; ++i) FadingRule(o.fading_points, tb.plants[i].fading_rate, &hb[i], &hw[i]);
  const int nf = static_cast<int>(hb[0].size());
  // m = 1: the one plant gets p_max; qbar = E[1 - exp(-h p_max)] by the same rule.
  double qbar = 0.0;
  if (m == 1)
    for (int j = 0; j < nf; ++j) qbar += hw[0][j] * -std::expm1(-hb[0][j] * P);
  // Success probabilities of the action grid for every bin of each plant.
  std::vector<double> Q1, Q2;
  if (m == 2) {
    Q1.resize(static_cast<std::size_t>(nf) * K);
    Q2.resize(static_cast<std::size_t>(nf) * K);
    for (int j = 0; j < nf; ++j) {
      policy::DpActionGrid(hb[0][j], hb[1][j], P, K, &Q1[static_cast<std::size_t>(j) * K], &Q2[static_cast<std::size_t>(j) * K]);
    }
  }
  double noise_cost = 0.0;
  double sigma_w[2] = {0, 0}, sigma_0[2] = {0, 0};
  for (int i = 0; i < m; ++i) {
    noise_cost += tb.plants[i].cost_q * tb.plants[i].noise_var;
    sigma_w[i] = std::sqrt(tb.plants[i].noise_var);
    sigma_0[i] = std::sqrt(tb.plants[i].initial_var);
  }

  tb.next_value.assign(horizon, std::vector<double>());
  std::vector<double> g_next(Ng, 0.0), g_v(Ng, 0.0);
  long long violations = 0;
  for (int t = horizon - 1; t >= 0; --t) {
    tb.next_value[t] = g_next;
    const double* gn = t + 1 < horizon ? g_next.data() : nullptr;
    long long bad = 0;
#pragma omp parallel for num_threads(o.threads) schedule(static) reduction(+ : bad)
    for (int node = 0; node < Ng; ++node) {
      double d[2] = {0, 0}, C[4];
      grid.Node(node, d);
      policy::DpOutcomeCosts(tb, gn, d, C);
      double V;
      if (m == 1) {
        V = noise_cost + C[0] + qbar * (C[1] - C[0]);
        if (C[1] > C[0] + 1e-9 * std::abs(C[0])) ++bad;
      } else {
        const double tol = 1e-9 * std::max(std::abs(C[0]), 1.0);
        if (C[1] > C[0] + tol || C[2] > C[0] + tol || C[3] > C[1] + tol || C[3] > C[2] + tol) ++bad;
        double acc = 0.0, p1;
        for (int j1 = 0; j1 < nf; ++j1) {
          double row = 0.0;
          const double* q1 = &Q1[static_cast<std::size_t>(j1) * K];
          for (int j2 = 0; j2 < nf; ++j2)
            row += hw[1][j2] *
                   policy::DpBestSplit(C, hb[0][j1], hb[1][j2], P, K, q1, &Q2[static_cast<std::size_t>(j2) * K], &p1);
          acc += hw[0][j1] * row;
        }
        V = noise_cost + C[0] + acc;
      }
      g_v[node] = V / policy::DpGrid::Omega(grid.axes, d);
    }
    violations += bad;
    if (t > 0) {
#pragma omp parallel for num_threads(o.threads) schedule(static)
      for (int node = 0; node < Ng; ++node) {
        double d[2] = {0, 0};
        grid.Node(node, d);
        g_next[node] = Smooth(grid, g_v.data(), d, sigma_w, z, wz) / policy::DpGrid::Omega(grid.axes, d);
      }
    } else {
      const double zero[2] = {0, 0};
      sol.value = Smooth(grid, g_v.data(), zero, sigma_0, z, wz);
    }
  }
  WCS_CHECK(std::isfinite(sol.value), "the dynamic program's value is not finite (" << sol.value << ")");
  tb.value = sol.value;
  sol.monotonicity_violations = violations;
  sol.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sol;
}

DpErrorStudy SolveDpWithErrorBound(const System& system, int horizon, const DpOptions& options, const std::string& where) {
  DpErrorStudy st;
  st.base = SolveDp(system, horizon, options, where);
  std::vector<std::pair<std::string, DpOptions>> runs;
  DpOptions o = options;
  o.nodes = 2 * options.nodes - 1;
  runs.push_back({"state grid step halved (nodes " + std::to_string(o.nodes) + ")", o});
  o = options;
  o.box = 10 * options.box;
  o.nodes = 1 + static_cast<int>(std::ceil((options.nodes - 1) * std::asinh(o.box) / std::asinh(options.box)));
  runs.push_back({"state box x10 at the same step (box " + Num(o.box) + ", nodes " + std::to_string(o.nodes) + ")", o});
  o = options;
  o.fading_points = 2 * options.fading_points;
  runs.push_back({"fading bins halved in width (" + std::to_string(o.fading_points) + " bins per plant)", o});
  o = options;
  o.noise_points = 2 * options.noise_points;
  runs.push_back({"Gauss-Hermite nodes doubled (" + std::to_string(o.noise_points) + " per plant)", o});
  if (st.base.table.m() == 2) {
    o = options;
    o.action_points = 2 * options.action_points - 1;
    runs.push_back({"action grid step halved (" + std::to_string(o.action_points) + " points)", o});
  }
  double sum = 0.0;
  for (const auto& [what, ro] : runs) {
    const DpSolution s = SolveDp(system, horizon, ro, where);
    DpRefinement r;
    r.what = what;
    r.options = ro;
    r.value = s.value;
    r.delta = s.value - st.base.value;
    r.seconds = s.seconds;
    sum += std::abs(r.delta);
    st.refinements.push_back(r);
  }
  st.bound = 2.0 * sum;
  st.base.table.error_bound = st.bound;
  return st;
}

}  // namespace wcs::rl
