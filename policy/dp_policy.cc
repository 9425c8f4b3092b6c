#include "wcs/policy/dp_policy.h"

#include <algorithm>
#include <cmath>

#include "wcs/common/check.h"

namespace wcs::policy {

double DpAxis::node(int k) const { return scale * std::sinh(k * step()); }
double DpAxis::box() const { return scale * std::sinh(xi_max); }

int DpGrid::size() const {
  int n = 1;
  for (const DpAxis& a : axes) n *= a.nodes;
  return n;
}

void DpGrid::Node(int index, double* d) const {
  for (int i = static_cast<int>(axes.size()) - 1; i >= 0; --i) {
    d[i] = axes[i].node(index % axes[i].nodes);
    index /= axes[i].nodes;
  }
}

double DpGrid::Omega(const std::vector<DpAxis>& axes, const double* d) {
  double w = 1.0;
  for (std::size_t i = 0; i < axes.size(); ++i) w += (d[i] / axes[i].scale) * (d[i] / axes[i].scale);
  return w;
}

namespace {

// The Catmull-Rom stencil of one axis at |d| = a (inside the box), folded onto real nodes:
// index -1 is node 1 (even function), index N is the ghost 2 v_{N-1} - v_{N-2}. Up to 5 terms.
int Stencil(const DpAxis& ax, double a, int* idx, double* w) {
  const double u = std::asinh(a / ax.scale) / ax.step();
  int k = static_cast<int>(std::floor(u));
  k = std::clamp(k, 0, ax.nodes - 2);
  const double f = std::min(1.0, std::max(0.0, u - k));
  const double f2 = f * f, f3 = f2 * f;
  const double cw[4] = {0.5 * (-f3 + 2 * f2 - f), 0.5 * (3 * f3 - 5 * f2 + 2), 0.5 * (-3 * f3 + 4 * f2 + f),
                        0.5 * (f3 - f2)};
  int n = 0;
  auto add = [&](int j, double v) {
    for (int r = 0; r < n; ++r)
      if (idx[r] == j) {
        w[r] += v;
        return;
      }
    idx[n] = j;
    w[n] = v;
    ++n;
  };
  for (int j = 0; j < 4; ++j) {
    int i = k - 1 + j;
    if (i < 0) add(-i, cw[j]);
    else if (i >= ax.nodes) {
      add(ax.nodes - 1, 2 * cw[j]);
      add(ax.nodes - 2, -cw[j]);
    } else add(i, cw[j]);
  }
  return n;
}

}  // namespace

double DpGrid::Interpolate(const double* g, const double* d) const {
  const int m = static_cast<int>(axes.size());
  double a[2], c = 1.0;
  for (int i = 0; i < m; ++i) {
    a[i] = std::abs(d[i]);
    const double box = axes[i].box();
    if (a[i] > box) c = std::min(c, box / a[i]);
  }
  for (int i = 0; i < m; ++i) a[i] *= c;
  int i1[5], i2[5];
  double w1[5], w2[5];
  const int n1 = Stencil(axes[0], a[0], i1, w1);
  double G = 0.0;
  if (m == 1) {
    for (int r = 0; r < n1; ++r) G += w1[r] * g[i1[r]];
  } else {
    const int n2 = Stencil(axes[1], a[1], i2, w2);
    const int N2 = axes[1].nodes;
    for (int r = 0; r < n1; ++r) {
      double row = 0.0;
      const double* gr = g + static_cast<std::ptrdiff_t>(i1[r]) * N2;
      for (int s = 0; s < n2; ++s) row += w2[s] * gr[i2[s]];
      G += w1[r] * row;
    }
  }
  return G * Omega(axes, d);
}

void DpOutcomeCosts(const DpTable& table, const double* g, const double* d, double* C) {
  const int m = table.m();
  const int outcomes = 1 << m;
  for (int s = 0; s < outcomes; ++s) {
    double mu[2], c = 0.0;
    for (int i = 0; i < m; ++i) {
      const DpPlant& pl = table.plants[i];
      mu[i] = ((s >> i) & 1 ? pl.a_closed : pl.a_open) * d[i];
      c += pl.cost_q * mu[i] * mu[i];
    }
    C[s] = c + (g ? table.grid.Interpolate(g, mu) : 0.0);
  }
}

void DpActionGrid(double h1, double h2, double p_max, int K, double* q1, double* q2) {
  for (int k = 0; k < K; ++k) {
    const double p = p_max * k / (K - 1);
    q1[k] = -std::expm1(-h1 * p);
    q2[k] = -std::expm1(-h2 * (p_max - p));
  }
}

double DpBestSplit(const double* C, double h1, double h2, double p_max, int K, const double* q1, const double* q2,
                   double* p1) {
  const double D1 = C[1] - C[0], D2 = C[2] - C[0], E = C[3] - C[2] - C[1] + C[0];
  auto F = [&](double a, double b) { return a * D1 + b * D2 + a * b * E; };
  int best = 0;
  double fbest = F(q1[0], q2[0]);
  for (int k = 1; k < K; ++k) {
    const double f = F(q1[k], q2[k]);
    if (f < fbest) {
      fbest = f;
      best = k;
    }
  }
  const double dp = p_max / (K - 1);
  double pbest = dp * best;
  if (best > 0 && best < K - 1) {
    const double fm = F(q1[best - 1], q2[best - 1]), fp = F(q1[best + 1], q2[best + 1]);
    const double curv = fm - 2 * fbest + fp;
    if (curv > 0) {
      const double delta = std::clamp(0.5 * (fm - fp) / curv, -1.0, 1.0);
      const double p = pbest + delta * dp;
      const double f = F(-std::expm1(-h1 * p), -std::expm1(-h2 * (p_max - p)));
      if (f < fbest) {
        fbest = f;
        pbest = p;
      }
    }
  }
  *p1 = pbest;
  return fbest;
}

DpPolicy::DpPolicy(const SystemLayout& layout, std::shared_ptr<const DpTable> table, std::string source)
    : layout_(layout), table_(std::move(table)), source_(std::move(source)) {
  WCS_CHECK(table_ && (table_->m() == 1 || table_->m() == 2) && table_->m() == layout_.m(),
            "DpPolicy: the table's plants do not match the system");
  for (const PlantSlot& s : layout_.plants) WCS_CHECK(s.dim == 1, "DpPolicy: plant " << s.name << " is not scalar");
}

void DpPolicy::Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const {
  const DpTable& tb = *table_;
  if (obs.step < 0 || obs.step >= tb.horizon)
    throw InputError(source_ + ": horizon: the table has steps 0.." + std::to_string(tb.horizon - 1) +
                     ", the run is at step " + std::to_string(obs.step));
  const int m = tb.m();
  const double P = layout_.p_max;
  if (m == 1) {
    p.setConstant(P);
    return;
  }
  const double* g = tb.next_value[obs.step].data();
  const int K = tb.action_points;
  std::vector<double> q1(K), q2(K);
  for (Eigen::Index e = 0; e < obs.episodes(); ++e) {
    double d[2], C[4];
    for (int i = 0; i < 2; ++i) d[i] = obs.x(layout_.plants[i].offset, e) - tb.plants[i].x_op;
    DpOutcomeCosts(tb, obs.step + 1 < tb.horizon ? g : nullptr, d, C);
    // Observations are exact here (the table's scenario has no observation noise); h > 0.
    const double h1 = std::max(0.0, obs.h(0, e)), h2 = std::max(0.0, obs.h(1, e));
    DpActionGrid(h1, h2, P, K, q1.data(), q2.data());
    double p1 = 0.0;
    DpBestSplit(C, h1, h2, P, K, q1.data(), q2.data(), &p1);
    p(0, e) = p1;
    p(1, e) = P - p1;
  }
}

}  // namespace wcs::policy
