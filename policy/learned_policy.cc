#include "wcs/policy/learned_policy.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "wcs/common/check.h"
#include "wcs/common/random.h"
#include "wcs/policy/water_fill_head.h"

namespace wcs::policy {

const char* ToString(PolicyHead h) {
  switch (h) {
    case PolicyHead::kGaussianSoftmax: return "gaussian-softmax";
    case PolicyHead::kDirichlet: return "dirichlet";
    case PolicyHead::kWaterFill: return "water-fill";
  }
  return "?";
}

bool ParsePolicyHead(const std::string& name, PolicyHead* h) {
  for (PolicyHead c : {PolicyHead::kGaussianSoftmax, PolicyHead::kDirichlet, PolicyHead::kWaterFill})
    if (name == ToString(c)) {
      *h = c;
      return true;
    }
  return false;
}

const char* ToString(ActionMode a) { return a == ActionMode::kSample ? "sample" : "mean"; }

bool ParseActionMode(const std::string& name, ActionMode* a) {
  for (ActionMode c : {ActionMode::kMean, ActionMode::kSample})
    if (name == ToString(c)) {
      *a = c;
      return true;
    }
  return false;
}

const char* ToString(InputFeatures f) {
  return f == InputFeatures::kRaw ? "raw" : "scale-invariant";
}

const char* ToString(Architecture a) {
  switch (a) {
    case Architecture::kCentral: return "central";
    case Architecture::kPerPlant: return "per-plant";
    case Architecture::kDeepSet: return "deep-set";
  }
  return "?";
}

bool ParseArchitecture(const std::string& name, Architecture* a) {
  for (Architecture c : {Architecture::kCentral, Architecture::kPerPlant, Architecture::kDeepSet})
    if (name == ToString(c)) {
      *a = c;
      return true;
    }
  return false;
}

const char* ToString(MlpPrecision p) { return p == MlpPrecision::kFloat32 ? "float32" : "float64"; }

void LearnedPolicyConfig::Validate() const {
  WCS_REQUIRE(!hidden.empty(), "policy.hidden: at least one hidden layer is needed");
  WCS_REQUIRE(hidden.size() <= static_cast<std::size_t>(kMaxHiddenLayers),
              "policy.hidden: expected at most " << kMaxHiddenLayers << " hidden layers, got " << hidden.size());
  for (int h : hidden)
    WCS_REQUIRE(h > 0 && h <= kMaxLayerWidth, "policy.hidden: layer sizes must be in [1, " << kMaxLayerWidth << "], got " << h);
  WCS_REQUIRE(embedding_dim >= 0 && embedding_dim <= 64, "policy.embedding_dim must be in [0, 64], got " << embedding_dim);
  WCS_REQUIRE(!(architecture == Architecture::kPerPlant && unused_power_logit),
              "policy.unused_power_logit is only available with the central and deep-set architectures");
  WCS_REQUIRE(!(head == PolicyHead::kWaterFill && unused_power_logit),
              "policy.unused_power_logit: expected false with policy.head = water-fill (the water-filling spends all of "
              "p_max), got true");
  // The horizon is set by the trainer after the learner section is read (0 until then).
  WCS_REQUIRE(time_horizon >= 0 && (time_input || time_horizon == 0),
              "policy.time_input: expected a time horizon >= 0, and 0 without the time input, got " << time_horizon);
}

namespace {

GaussianSoftmaxOptions HeadOptions(const SystemLayout& layout, const LearnedPolicyConfig& c) {
  GaussianSoftmaxOptions o;
  o.m = layout.m();
  o.p_max = layout.p_max;
  o.unused_power_logit = c.unused_power_logit;
  o.log_std_mode = LogStdMode::kFixed;
  return o;
}

int PlantDim(const SystemLayout& layout) {
  int d = layout.plants.empty() ? 0 : layout.plants.front().dim;
  for (const auto& p : layout.plants)
    if (p.dim != d) return -1;
  return d;
}

// Features per plant of the per-plant and deep-set architectures: the state entries, the global
// log-scale (scale-invariant features) and h.
// With fading memory K, plant i's K earlier fading observations follow its h_i.
// With policy.plant_growth, the plant's open-loop growth follows the log-scale.
// With policy.time_input, the time to go is the last feature.
int PerPlantFeatures(const SystemLayout& layout, const LearnedPolicyConfig& c) {
  return PlantDim(layout) + 1 + layout.fading_memory + (c.features == InputFeatures::kScaleInvariant ? 1 : 0) +
         (c.plant_growth ? 1 : 0) + (c.time_input ? 1 : 0);
}

std::vector<int> NetworkSizes(const SystemLayout& layout, const LearnedPolicyConfig& c, int k) {
  const int m = layout.m();
  if (c.architecture == Architecture::kCentral) {
    const int f = layout.state_dim + m * (1 + layout.fading_memory) + (c.features == InputFeatures::kScaleInvariant ? 1 : 0) +
                  (c.time_input ? 1 : 0);
    return Mlp::LayerSizes(f, k, c.hidden);
  }
  const int f = PerPlantFeatures(layout, c);
  if (c.architecture == Architecture::kDeepSet) return {1, 1};  // placeholder; DeepSetNetwork holds the networks
  return Mlp::LayerSizes(f + c.embedding_dim, 1, c.hidden);
}

// NetworkSizes, checked against kMaxPolicyParams before the network is allocated.
std::vector<int> CheckedNetworkSizes(const SystemLayout& layout, const LearnedPolicyConfig& c, int k) {
  const std::vector<int> sizes = NetworkSizes(layout, c, k);
  long long n = c.architecture == Architecture::kPerPlant ? static_cast<long long>(layout.m()) * c.embedding_dim : 0;
  if (c.architecture == Architecture::kDeepSet)
    n = DeepSetNetwork::NumParams(PerPlantFeatures(layout, c), c.hidden, c.unused_power_logit, c.interference_graph);
  else
    for (std::size_t l = 1; l < sizes.size(); ++l) n += static_cast<long long>(sizes[l]) * (sizes[l - 1] + 1);
  if (n > kMaxPolicyParams) {
    std::string list;
    for (std::size_t l = 0; l < sizes.size() && l < 6; ++l) list += (l ? ", " : "") + std::to_string(sizes[l]);
    if (sizes.size() > 6) list += ", ...";
    throw InputError("policy: expected a network of at most " + std::to_string(kMaxPolicyParams) +
                     " parameters, got " + std::to_string(n) + " (layer sizes " + list + ", from " +
                     std::to_string(layout.m()) + " plants and policy.hidden)");
  }
  return sizes;
}

}  // namespace

LearnedPolicy::LearnedPolicy(const SystemLayout& layout, LearnedPolicyConfig config)
    : layout_(layout),
      config_((config.Validate(), std::move(config))),
      head_(HeadOptions(layout, config_)),
      m_(layout.m()),
      trained_plants_(layout.m()),
      state_dim_(layout.state_dim),
      plant_dim_(PlantDim(layout)),
      p_max_(layout.p_max),
      mlp_((config_.architecture != Architecture::kCentral && PlantDim(layout) <= 0)
               ? throw InputError(std::string("policy.architecture ") + ToString(config_.architecture) +
                                  " needs every plant to have the same state dimension")
               : CheckedNetworkSizes(layout, config_, head_.k())) {
  // Checked here rather than in Validate: --architecture may change the architecture after the
  // learner section was read.
  WCS_REQUIRE(!config_.interference_graph || config_.architecture == Architecture::kDeepSet,
              "policy.graph: expected none with the " << ToString(config_.architecture)
                                                      << " architecture (the interference graph is the deep-set's), got interference");
  WCS_REQUIRE(!config_.time_input || config_.time_horizon >= 1,
              "policy.time_input: expected the training horizon (>= 1) as the policy's time horizon, got " << config_.time_horizon);
  WCS_REQUIRE(!config_.plant_growth || config_.architecture != Architecture::kCentral,
              "policy.plant_growth: expected false with the central architecture (the growth is a per-plant feature of "
              "the per-plant and deep-set networks), got true");
  if (layout.scheduled()) {
    WCS_REQUIRE(!config_.unused_power_logit, "policy.unused_power_logit: expected false with channel.channels = "
                                                 << layout.channels << " < m (the scheduling head spends all of p_max), got true");
    WCS_REQUIRE(config_.head == PolicyHead::kGaussianSoftmax,
                "policy.head: expected gaussian-softmax with channel.channels = "
                    << layout.channels << " < m = " << m_
                    << " (the scheduling head's power split is Gaussian-softmax), got " << ToString(config_.head));
    sched_.emplace(m_, layout.channels, p_max_);
  }
  if (config_.head == PolicyHead::kDirichlet) {
    DirichletOptions d;
    d.m = m_;
    d.p_max = p_max_;
    d.unused_power_entry = config_.unused_power_logit;
    WCS_REQUIRE(d.m + (d.unused_power_entry ? 1 : 0) >= 2,
                "policy.head: expected gaussian-softmax for a single plant without policy.unused_power_logit (a "
                "Dirichlet needs at least 2 entries), got dirichlet");
    dirichlet_.emplace(d);
  }
  if (config_.architecture == Architecture::kDeepSet) {
    const int feat = PerPlantFeatures(layout, config_);
    deep_set_.emplace(feat, config_.hidden, config_.unused_power_logit, config_.interference_graph);
    if (config_.interference_graph) {
      const Matrix& G = layout.interference;
      const double mean_row = G.size() == 0 ? 0.0 : G.sum() / m_;
      WCS_REQUIRE(G.rows() == m_ && G.cols() == m_ && mean_row > 0,
                  "policy.graph: expected none because the scenario's plants do not interfere (no "
                  "channel.interference), got interference");
      graph_ = G / mean_row;
    }
    deep_set_->set_precision(config_.precision);
    offset_ = Vector::Zero(feat);
    scale_ = Vector::Ones(feat);
    theta_ = Vector::Zero(deep_set_->num_params());
    return;
  }
  const int feat = config_.architecture == Architecture::kCentral
                       ? mlp_.input_dim()
                       : mlp_.input_dim() - config_.embedding_dim;
  mlp_.set_precision(config_.precision);
  offset_ = Vector::Zero(feat);
  scale_ = Vector::Ones(feat);
  const Eigen::Index emb = config_.architecture == Architecture::kPerPlant ? Eigen::Index{m_} * config_.embedding_dim : 0;
  theta_ = Vector::Zero(mlp_.num_params() + emb);
}

void LearnedPolicy::set_trained_plants(int m) {
  WCS_REQUIRE(m >= 1, "trained plants: expected an integer >= 1, got " << m);
  trained_plants_ = m;
  state_feature_bound_ = (config_.architecture == Architecture::kDeepSet && m < m_) ? std::sqrt(static_cast<double>(m)) : 0.0;
}

void LearnedPolicy::set_params(const Eigen::Ref<const Vector>& theta) {
  WCS_CHECK(theta.size() == theta_.size(), "expected " << theta_.size() << " parameters, got " << theta.size());
  theta_ = theta;
  SyncNetwork();
}

void LearnedPolicy::SyncNetwork() {
  if (deep_set_) deep_set_->set_params(theta_);
  else mlp_.set_params(theta_.head(mlp_.num_params()));
}

void LearnedPolicy::Initialize(std::uint64_t seed) {
  if (deep_set_) {
    deep_set_->Initialize(seed);
    theta_ = deep_set_->params();
    return;
  }
  MlpInit init;
  init.seed = seed;
  init.last_layer_scale = 0.01;
  mlp_.Initialize(init);
  theta_.head(mlp_.num_params()) = mlp_.params();
  // Embeddings ~ N(0, 1): distinct plants start distinguishable.
  const Eigen::Index emb = theta_.size() - mlp_.num_params();
  random::RandomStream rs(seed, random::Purpose::kTraining, Mlp::kInitStreamEpisode + 1, 0);
  for (Eigen::Index j = 0; j < emb; ++j) theta_[mlp_.num_params() + j] = rs.Normal();
}

void LearnedPolicy::set_normalisation(Vector offset, Vector scale) {
  WCS_REQUIRE(offset.size() == offset_.size() && scale.size() == scale_.size(),
              "normalisation: expected " << offset_.size() << " features, got " << offset.size() << " and " << scale.size());
  WCS_REQUIRE(offset.allFinite() && scale.allFinite() && (scale.array() > 0).all(),
              "normalisation: offsets must be finite and scales finite and > 0");
  offset_ = std::move(offset);
  scale_ = std::move(scale);
}

namespace {
inline double LogFading(double h) { return std::log(std::max(h, kLogFadingFloor)); }
inline double LogState(double v) { return std::log(std::max(std::abs(v), kLogStateFloor)); }
}  // namespace

void LearnedPolicy::Features(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs,
                             Matrix* features) const {
  const Eigen::Index N = x_obs.cols();
  const int K = layout_.fading_memory;
  const int tt = config_.time_input ? 1 : 0;
  WCS_CHECK(x_obs.rows() == state_dim_ && h_obs.rows() == fading_rows() && h_obs.cols() == N, "observation shapes");
  const bool invariant = config_.features == InputFeatures::kScaleInvariant;
  const bool log_h = config_.log_fading, log_x = config_.log_state;
  const int f = feature_dim();
  if (config_.architecture == Architecture::kCentral) {
    features->resize(f, N);
    for (Eigen::Index e = 0; e < N; ++e) {
      auto col = features->col(e);
      if (invariant) {
        const double s = std::max(x_obs.col(e).norm(), 1e-12);
        for (const PlantSlot& p : layout_.plants)
          for (int j = 0; j < p.dim; ++j) {
            const double v = x_obs(p.offset + j, e) / s;
            col[p.offset + j] = p.dim == 1 ? (log_x ? LogState(v) : std::abs(v)) : v;
          }
        col[state_dim_] = std::log(s);
        col.tail(m_ * (1 + K) + tt) = h_obs.col(e);
      } else {
        col.head(state_dim_) = x_obs.col(e);
        col.tail(m_ * (1 + K) + tt) = h_obs.col(e);
        if (log_x)
          for (const PlantSlot& p : layout_.plants)
            if (p.dim == 1) col[p.offset] = LogState(x_obs(p.offset, e));
      }
      if (log_h)  // the fading rows, not the time row
        for (int j = 0; j < m_ * (1 + K); ++j) col[f - tt - m_ * (1 + K) + j] = LogFading(h_obs(j, e));
    }
  } else {
    // Column e * m + i holds plant i of sample e.
    const int d = plant_dim_;
    features->resize(f, N * m_);
    // Deep set: the RMS state ||x|| / sqrt(m), which does not grow with m.
    const double per = config_.architecture == Architecture::kDeepSet ? 1.0 / std::sqrt(static_cast<double>(m_)) : 1.0;
    const double bound = invariant ? state_feature_bound_ : 0.0;  // see trained_plants()
    for (Eigen::Index e = 0; e < N; ++e) {
      const double s = invariant ? std::max(x_obs.col(e).norm() * per, 1e-12) : 1.0;
      const double log_s = std::log(s);
      for (int i = 0; i < m_; ++i) {
        auto col = features->col(e * m_ + i);
        const PlantSlot& p = layout_.plants[i];
        for (int j = 0; j < d; ++j) {
          double v = x_obs(p.offset + j, e) / s;
          if (bound > 0) v = std::clamp(v, -bound, bound);
          col[j] = d == 1 && log_x ? LogState(v) : (invariant && d == 1) ? std::abs(v) : v;
        }
        if (invariant) col[d] = log_s;
        if (config_.plant_growth) col[d + (invariant ? 1 : 0)] = p.growth;
        for (int j = 0; j <= K; ++j) {
          const double h = h_obs(j * m_ + i, e);
          col[f - 1 - tt - K + j] = log_h ? LogFading(h) : h;
        }
        if (tt) col[f - 1] = h_obs(m_ * (1 + K), e);
      }
    }
  }
}

void LearnedPolicy::FitNormalisation(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs) {
  Matrix f;
  Features(x_obs, h_obs, &f);
  WCS_CHECK(f.cols() > 1, "normalisation needs at least two samples");
  const Vector mean = f.rowwise().mean();
  const Vector sd = ((f.colwise() - mean).array().square().rowwise().sum() / static_cast<double>(f.cols() - 1))
                        .sqrt()
                        .max(1e-6)
                        .matrix();
  offset_ = mean;
  scale_ = sd;
}

const Matrix& LearnedPolicy::Logits(const Eigen::Ref<const Matrix>& x_obs, const Eigen::Ref<const Matrix>& h_obs,
                                    LearnedPolicyWorkspace* ws, Mlp::ActivationSink* sink) const {
  Features(x_obs, h_obs, &ws->features);
  const Eigen::Index cols = ws->features.cols(), N = x_obs.cols();
  const int f = feature_dim();
  if (deep_set_) {
    WCS_CHECK(sink == nullptr, "Logits: the deep-set architecture takes no activation sink");
    ws->net_in = (ws->features.colwise() - offset_).array().colwise() / scale_.array();
    deep_set_->Forward(ws->net_in, m_, &ws->deep_set, &ws->logits, config_.interference_graph ? &graph_ : nullptr);
    return ws->logits;
  }
  // float64 with a sink: the input goes straight to the sink's layer 0, the network reads it there.
  const bool in_sink = sink != nullptr && mlp_.precision() == MlpPrecision::kFloat64;
  double* in_data = nullptr;
  if (in_sink) {
    WCS_CHECK(!sink->d.empty() && sink->d[0].rows() == mlp_.input_dim() && sink->d[0].cols() == cols,
              "Logits: the sink's input view has the wrong shape");
    in_data = sink->d[0].data();
  } else {
    ws->net_in.resize(mlp_.input_dim(), cols);
    in_data = ws->net_in.data();
  }
  Eigen::Map<Matrix> net_in(in_data, mlp_.input_dim(), cols);
  net_in.topRows(f) = (ws->features.colwise() - offset_).array().colwise() / scale_.array();
  if (config_.architecture == Architecture::kPerPlant && config_.embedding_dim > 0) {
    const int E = config_.embedding_dim;
    const Eigen::Map<const Matrix> emb(theta_.data() + mlp_.num_params(), E, m_);
    for (Eigen::Index e = 0; e < N; ++e) net_in.block(f, e * m_, E, m_) = emb;
  }
  const double* y = nullptr;
  if (sink != nullptr) {
    mlp_.ForwardInto(net_in, *sink);
    y = sink->d.back().data();
  } else {
    y = mlp_.Forward(net_in, &ws->mlp).data();
  }
  // Central: the network's k x N output; per plant: its 1 x (N m) output, plant-major per sample.
  const Eigen::Index rows = config_.architecture == Architecture::kCentral ? mlp_.output_dim() : m_;
  ws->logits = Eigen::Map<const Matrix>(y, rows, N);
  return ws->logits;
}

void LearnedPolicy::BackwardLogits(const Eigen::Ref<const Matrix>& dmu, LearnedPolicyWorkspace* ws,
                                   Eigen::Ref<Vector> grad, const Mlp::ActivationViews* activations,
                                   const Mlp::ActivationViewsF* activations_f) const {
  WCS_CHECK(grad.size() == theta_.size(), "gradient has the wrong size");
  const Eigen::Index N = dmu.cols();
  if (deep_set_) {
    WCS_CHECK(activations == nullptr && activations_f == nullptr, "BackwardLogits: the deep-set architecture keeps its own activations");
    deep_set_->Backward(dmu, m_, &ws->deep_set, grad, config_.interference_graph ? &graph_ : nullptr);
    return;
  }
  auto backward = [&](const Eigen::Ref<const Matrix>& dy, Matrix* dx) {
    if (activations) mlp_.BackwardFrom(*activations, dy, &ws->mlp, grad.head(mlp_.num_params()), dx, true);
    else if (activations_f) mlp_.BackwardFrom(*activations_f, dy, &ws->mlp, grad.head(mlp_.num_params()), dx, true);
    else mlp_.Backward(dy, &ws->mlp, grad.head(mlp_.num_params()), dx, /*accumulate=*/true);
  };
  if (config_.architecture == Architecture::kCentral) {
    backward(dmu, nullptr);
    return;
  }
  ws->dnet = Eigen::Map<const Matrix>(Matrix(dmu).data(), 1, N * m_);
  const bool need_input = config_.embedding_dim > 0;
  backward(ws->dnet, need_input ? &ws->dinput : nullptr);
  if (need_input) {
    const int E = config_.embedding_dim, f = feature_dim();
    Eigen::Map<Matrix> gemb(grad.data() + mlp_.num_params(), E, m_);
    for (Eigen::Index e = 0; e < N; ++e) gemb += ws->dinput.block(f, e * m_, E, m_);
  }
}

void LearnedPolicy::DirichletAlpha(const Eigen::Ref<const Matrix>& u, Eigen::Ref<Matrix> alpha) const {
  for (Eigen::Index e = 0; e < u.cols(); ++e)
    if (!u.col(e).allFinite())
      throw NumericalError("dirichlet: column " + std::to_string(e) + " of the network outputs is not finite");
  dirichlet_->Alpha(u, alpha);
}

void LearnedPolicy::set_action(ActionMode mode, double std) {
  WCS_REQUIRE(mode == ActionMode::kMean || dirichlet_ || (std > 0 && std::isfinite(std)),
              "action: expected an exploration std > 0 for sampled actions of a gaussian-softmax or water-fill policy, got " << std);
  action_mode_ = mode;
  action_std_ = mode == ActionMode::kSample && !dirichlet_ ? std : 0.0;
}

void LearnedPolicy::Allocate(const Observation& obs, Eigen::Ref<Matrix> p) const {
  const Eigen::Ref<const Matrix>& x_obs = obs.x;
  const Eigen::Ref<const Matrix>& h_obs = obs.h;
  // One workspace per thread, kept across calls: a fresh one per call cost a page-faulting
  // allocation of every layer's activations at every step of an evaluation.
  thread_local LearnedPolicyWorkspace ws;
  // With fading memory K the network's fading input is [h_obs; h_past] ((1 + K) m rows).
  // With the time input, a last row of TimeToGo(obs.step).
  const int K = layout_.fading_memory;
  thread_local Matrix stacked;
  const bool stack = K > 0 || config_.time_input;
  if (stack) {
    WCS_CHECK(obs.h_past.rows() == Eigen::Index{K} * m_ && (K == 0 || obs.h_past.cols() == h_obs.cols()),
              "learned policy: the observation carries " << obs.h_past.rows() << " rows of earlier fading, expected "
                                                         << K * m_ << " (observation.fading_memory " << K << ")");
    stacked.resize(fading_rows(), h_obs.cols());
    stacked.topRows(m_) = h_obs;
    if (K > 0) stacked.middleRows(m_, Eigen::Index{K} * m_) = obs.h_past;
    if (config_.time_input) stacked.row(stacked.rows() - 1).setConstant(TimeToGo(obs.step));
  }
  const Matrix& mu = stack ? Logits(x_obs, stacked, &ws) : Logits(x_obs, h_obs, &ws);
  if (action_mode_ == ActionMode::kMean) {
    if (sched_) sched_->MeanPower(mu, p);
    else if (dirichlet_) {
      thread_local Matrix alpha;
      alpha.resize(mu.rows(), mu.cols());
      DirichletAlpha(mu, alpha);
      dirichlet_->MeanPower(alpha, p);
    } else if (config_.head == PolicyHead::kWaterFill) {
      WaterFillPower(mu, h_obs, p_max_, p);
    } else {
      head_.MeanPower(mu, p);
    }
    return;
  }
  // Sampled actions: one policy stream per (seed, episode, step), column e is episode
  // first_episode + e.
  const Eigen::Index n = mu.cols(), k = mu.rows();
  thread_local std::vector<random::EpisodeKey> keys;
  thread_local Matrix draw;
  keys.resize(n);
  for (Eigen::Index e = 0; e < n; ++e) keys[e] = random::EpisodeKey(obs.seed, random::Purpose::kPolicy, obs.first_episode + e);
  draw.resize(k, n);
  const std::uint64_t step = static_cast<std::uint64_t>(obs.step);
  if (dirichlet_) {
    thread_local Matrix alpha;
    alpha.resize(k, n);
    DirichletAlpha(mu, alpha);
    for (Eigen::Index e = 0; e < n; ++e) {
      random::RandomStream rs(keys[e], step);
      SampleLogDirichlet(alpha.col(e), rs, draw.col(e));
    }
    dirichlet_->Power(draw, p);
    return;
  }
  random::Normals(keys.data(), step, static_cast<int>(n), static_cast<int>(k), draw.data(), draw.outerStride());
  draw = mu + action_std_ * draw;
  if (sched_) {
    thread_local Matrix E;
    thread_local IndexMatrix c;
    E.resize(m_, n);
    c.resize(sched_->channels(), n);
    random::Exponentials(keys.data(), step + (std::uint64_t{1} << 32), static_cast<int>(n), m_, E.data(), E.outerStride());
    sched_->Choose(mu, E, c);
    sched_->Power(draw, c, p);
  } else if (config_.head == PolicyHead::kWaterFill) {
    WaterFillPower(draw, h_obs, p_max_, p);
  } else {
    head_.Power(draw, p);
  }
}

}  // namespace wcs::policy
