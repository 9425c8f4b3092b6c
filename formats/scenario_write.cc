// Scenario files: the fully resolved scenario as YAML (every plant explicit, every default
// filled in), which ParseScenario reads back to an equal spec.

#include <string>

#include <yaml-cpp/yaml.h>

#include "formats/yaml_reader.h"
#include "wcs/common/check.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/plants/expression_plant.h"
#include "wcs/plants/plant.h"

namespace wcs::formats {

namespace {


void EmitMatrix(YAML::Emitter& out, const Matrix& M) {
  out << YAML::Flow << YAML::BeginSeq;
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    out << YAML::Flow << YAML::BeginSeq;
    for (Eigen::Index c = 0; c < M.cols(); ++c) out << FormatNumber(M(r, c));
    out << YAML::EndSeq;
  }
  out << YAML::EndSeq;
}

void EmitNumber(YAML::Emitter& out, const char* key, double v) {
  out << YAML::Key << key << YAML::Value << FormatNumber(v);
}
}  // namespace

// Long (about 120 lines) because it writes every key of the format in the order of
// docs/scenario-format.md, one emitter statement each, mirroring the reader.
std::string ResolvedScenarioYaml(const rl::ScenarioSpec& spec) {
  YAML::Emitter out;
  out.SetIndent(2);
  out << YAML::Comment("Fully resolved scenario: every plant explicit, every default filled in.");
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << spec.name;
  EmitNumber(out, "sample_period", spec.sample_period);
  out << YAML::Key << "dynamics" << YAML::Value << rl::ToString(spec.dynamics);
  EmitNumber(out, "power_budget", spec.p_max);
  out << YAML::Key << "seed" << YAML::Value << std::to_string(spec.seed);
  out << YAML::Key << "plant_defaults" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::EndMap;
  out << YAML::Key << "plants" << YAML::Value << YAML::BeginSeq;
  for (const rl::PlantSpec& ps : spec.plants) {
    out << YAML::BeginMap;
    out << YAML::Key << "name" << YAML::Value << ps.name;
    const plants::Plant* p = ps.plant.get();
    WCS_REQUIRE(p != nullptr, "plant '" << ps.name << "' has no model");
    if (const auto* s = dynamic_cast<const plants::ScalarPlant*>(p)) {
      out << YAML::Key << "model" << YAML::Value << "scalar";
      EmitNumber(out, "alpha", s->alpha());
      EmitNumber(out, "beta", s->beta());
    } else if (const auto* l = dynamic_cast<const plants::LinearPlant*>(p)) {
      out << YAML::Key << "model" << YAML::Value << "linear";
      out << YAML::Key << "Ac" << YAML::Value;
      EmitMatrix(out, l->Ac());
      out << YAML::Key << "Bc" << YAML::Value;
      EmitMatrix(out, l->Bc());
    } else if (const auto* pe = dynamic_cast<const plants::PendulumPlant*>(p)) {
      out << YAML::Key << "model" << YAML::Value << "pendulum";
      EmitNumber(out, "g", pe->params().g);
      EmitNumber(out, "length", pe->params().length);
      EmitNumber(out, "mass", pe->params().mass);
      EmitNumber(out, "damping", pe->params().damping);
    } else if (const auto* cp = dynamic_cast<const plants::CartPolePlant*>(p)) {
      out << YAML::Key << "model" << YAML::Value << "cartpole";
      EmitNumber(out, "g", cp->params().g);
      EmitNumber(out, "cart_mass", cp->params().cart_mass);
      EmitNumber(out, "pole_mass", cp->params().pole_mass);
      EmitNumber(out, "half_length", cp->params().half_length);
    } else if (const auto* ex = dynamic_cast<const plants::ExpressionPlant*>(p)) {
      const plants::ExpressionModel& em = ex->expressions();
      out << YAML::Key << "model" << YAML::Value << "expression";
      // Names and expressions double-quoted, so that every YAML reader takes them as strings
      // (a state named null or on would otherwise read as nothing or as a boolean).
      for (const auto* names : {&em.states, &em.inputs}) {
        out << YAML::Key << (names == &em.states ? "states" : "inputs") << YAML::Value << YAML::Flow << YAML::BeginSeq;
        for (const std::string& v : *names) out << YAML::DoubleQuoted << v;
        out << YAML::EndSeq;
      }
      out << YAML::Key << "params" << YAML::Value << YAML::Flow << YAML::BeginMap;
      for (const auto& [pname, value] : em.params)
        out << YAML::Key << YAML::DoubleQuoted << pname << YAML::Value << FormatNumber(value);
      out << YAML::EndMap;
      out << YAML::Key << "f" << YAML::Value << YAML::BeginSeq;
      for (const std::string& e : em.f) out << YAML::DoubleQuoted << e;
      out << YAML::EndSeq;
      if (em.has_jacobian()) {
        out << YAML::Key << "jacobian" << YAML::Value << YAML::BeginMap;
        for (const auto* J : {&em.dfdx, &em.dfdu}) {
          out << YAML::Key << (J == &em.dfdx ? "dfdx" : "dfdu") << YAML::Value << YAML::BeginSeq;
          for (const auto& row : *J) {
            out << YAML::Flow << YAML::BeginSeq;
            for (const std::string& e : row) out << YAML::DoubleQuoted << e;
            out << YAML::EndSeq;
          }
          out << YAML::EndSeq;
        }
        out << YAML::EndMap;
      }
      out << YAML::Key << "operating_point" << YAML::Value << YAML::Flow << YAML::BeginMap;
      out << YAML::Key << "x" << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (Eigen::Index j = 0; j < em.x_op.size(); ++j) out << FormatNumber(em.x_op[j]);
      out << YAML::EndSeq << YAML::Key << "u" << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (Eigen::Index j = 0; j < em.u_op.size(); ++j) out << FormatNumber(em.u_op[j]);
      out << YAML::EndSeq << YAML::EndMap;
    } else {
      throw InputError("plant '" + ps.name + "': model '" + p->model() + "' cannot be written to a scenario file");
    }
    out << YAML::Key << "controller" << YAML::Value << YAML::BeginMap;
    if (ps.K) {
      out << YAML::Key << "K" << YAML::Value;
      EmitMatrix(out, *ps.K);
    } else {
      out << YAML::Key << "Q" << YAML::Value;
      EmitMatrix(out, ps.controller_Q);
      out << YAML::Key << "R" << YAML::Value;
      EmitMatrix(out, ps.controller_R);
    }
    out << YAML::EndMap;
    out << YAML::Key << "process_noise" << YAML::Value;
    EmitMatrix(out, ps.process_noise);
    out << YAML::Key << "initial_state" << YAML::Value;
    EmitMatrix(out, ps.initial_covariance);
    out << YAML::Key << "cost" << YAML::Value;
    EmitMatrix(out, ps.cost_Q);
    EmitNumber(out, "fading_rate", ps.fading_rate);
    if (ps.input_limits.size() != 0) {  // written only when set: scenarios without keep their hash
      out << YAML::Key << "input_limits" << YAML::Value;
      EmitMatrix(out, ps.input_limits);
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "observation" << YAML::Value << YAML::BeginMap;
  EmitNumber(out, "state_variance", spec.observation_state_variance);
  EmitNumber(out, "fading_variance", spec.observation_fading_variance);
  out << YAML::Key << "controller_uses_observation" << YAML::Value
      << (spec.controller_uses_observation ? "true" : "false");
  if (spec.fading_memory != 0) out << YAML::Key << "fading_memory" << YAML::Value << std::to_string(spec.fading_memory);
  if (spec.fading_delay != 0) out << YAML::Key << "fading_delay" << YAML::Value << std::to_string(spec.fading_delay);
  if (spec.estimator != rl::Estimator::kNone)
    out << YAML::Key << "estimator" << YAML::Value << rl::ToString(spec.estimator);
  out << YAML::EndMap;
  out << YAML::Key << "loss_action" << YAML::Value << rl::ToString(spec.loss_action);
  EmitNumber(out, "discount", spec.discount);
  out << YAML::Key << "train" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "episodes"
      << YAML::Value << std::to_string(spec.train_episodes) << YAML::Key << "horizon" << YAML::Value
      << std::to_string(spec.train_horizon) << YAML::EndMap;
  out << YAML::Key << "test" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "episodes"
      << YAML::Value << std::to_string(spec.test_episodes) << YAML::Key << "horizon" << YAML::Value
      << std::to_string(spec.test_horizon) << YAML::EndMap;
  out << YAML::Key << "integrator" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "method" << YAML::Value
      << (spec.integrator.method == plants::IntegratorOptions::Method::kAdams ? "adams" : "bdf");
  EmitNumber(out, "rtol", spec.integrator.rtol);
  EmitNumber(out, "atol", spec.integrator.atol);
  out << YAML::Key << "max_steps" << YAML::Value << std::to_string(spec.integrator.max_steps);
  out << YAML::EndMap;
  // The channel section only when the model is not the paper's or a delay or channel count is
  // set (older outputs keep their text and scenario hash).
  const channel::ChannelModel& c = spec.channel;
  if (!c.IsPaperChannel() || spec.channel_delay != 0 || spec.channels > 0) {
    out << YAML::Key << "channel" << YAML::Value << YAML::BeginMap;
    if (spec.channel_delay != 0) out << YAML::Key << "delay" << YAML::Value << std::to_string(spec.channel_delay);
    if (spec.channels > 0) out << YAML::Key << "channels" << YAML::Value << std::to_string(spec.channels);
  }
  if (!c.IsPaperChannel()) {
    auto list = [&](const char* key, const std::vector<double>& v) {
      out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (double x : v) out << FormatNumber(x);
      out << YAML::EndSeq;
    };
    out << YAML::Key << "fading" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "model" << YAML::Value << channel::ToString(c.fading);
    if (!c.correlation.empty()) list("correlation", c.correlation);
    EmitNumber(out, "shadowing_db", c.shadowing_db);
    if (!c.distance.empty()) list("distance", c.distance);
    EmitNumber(out, "path_loss_exponent", c.path_loss_exponent);
    out << YAML::EndMap;
    out << YAML::Key << "success" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "model" << YAML::Value << channel::ToString(c.success);
    if (c.success == channel::SuccessModel::kSinrThreshold) {
      EmitNumber(out, "threshold", c.threshold);
      EmitNumber(out, "noise", c.noise);
    }
    if (c.success == channel::SuccessModel::kExpression)
      out << YAML::Key << "expression" << YAML::Value << YAML::DoubleQuoted << c.expression;
    out << YAML::EndMap;
    if (c.interference.size() != 0) {
      out << YAML::Key << "interference" << YAML::Value << YAML::BeginMap << YAML::Key << "gains" << YAML::Value;
      EmitMatrix(out, c.interference);
      out << YAML::EndMap;
    }
  }
  if (!c.IsPaperChannel() || spec.channel_delay != 0 || spec.channels > 0) out << YAML::EndMap;
  out << YAML::EndMap;
  WCS_CHECK(out.good(), "YAML emitter failed: " << out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

}  // namespace wcs::formats
