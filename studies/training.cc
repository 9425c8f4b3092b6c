#include "wcs/studies/training.h"

#include <chrono>
#include <sstream>

#include "formats/json.h"
#include "wcs/common/check.h"
#include "wcs/common/simd.h"
#include "wcs/formats/output.h"
#include "wcs/formats/policy_file.h"
#include "wcs/rl/simulate.h"
#include "wcs/version.h"

namespace wcs::studies {

namespace {

// With an average-power constraint two more columns: the batch's mean power per step and the
// dual variable of the iteration.
std::string TrainCsv(const std::vector<rl::IterationStats>& history, bool constrained) {
  std::ostringstream csv;
  csv << "iteration,mean_cost,std_cost,grad_norm,exploration_std,learning_rate,diverged,skipped"
      << (constrained ? ",mean_power,dual" : "") << "\n";
  for (const auto& s : history) {
    csv << s.iteration << "," << formats::FormatDouble(s.mean_cost) << "," << formats::FormatDouble(s.std_cost) << ","
        << formats::FormatDouble(s.grad_norm) << "," << formats::FormatDouble(s.exploration_std) << "," << formats::FormatDouble(s.learning_rate)
        << "," << s.diverged << "," << s.skipped;
    if (constrained) csv << "," << formats::FormatDouble(s.mean_power) << "," << formats::FormatDouble(s.dual);
    csv << "\n";
  }
  return csv.str();
}

// Consecutive skipped updates at the end of the history.
int TrailingSkipped(const std::vector<rl::IterationStats>& history) {
  int n = 0;
  for (auto it = history.rbegin(); it != history.rend() && it->skipped; ++it) ++n;
  return n;
}

}  // namespace

std::string TrainConfiguration(const TrainJob& job) {
  return formats::ResolvedScenarioYaml(job.scenario.spec) + formats::LearnerYaml(job.learner);
}

void CheckResumable(const TrainJob& job, const formats::TrainCheckpoint& c, const std::string& dir) {
  const std::string diff = formats::FirstDifference(c.configuration, TrainConfiguration(job));
  WCS_REQUIRE(diff.empty(), "--resume: " << formats::CheckpointPath(dir) << " was made with another scenario or other learner flags (first difference: "
                                         << diff << "); resume with the original scenario and flags, or start over with --force");
  WCS_REQUIRE(c.next_iteration >= 0 && c.next_iteration <= job.learner.train.iterations,
              formats::CheckpointPath(dir) << ": next_iteration: expected 0.." << job.learner.train.iterations << ", got " << c.next_iteration);
}

namespace {

// The learner's options with the horizon resolved (the test horizon where the learner section
// asks for it), and the policy configuration with the time input's horizon set to it.
rl::TrainOptions ResolvedOptions(const TrainJob& job, const rl::System& system) {
  rl::TrainOptions o = job.learner.train;
  if (o.horizon <= 0 && job.learner.horizon_is_test) o.horizon = system.spec().test_horizon;
  return o;
}

policy::LearnedPolicyConfig ResolvedPolicy(const TrainJob& job, const rl::System& system) {
  policy::LearnedPolicyConfig c = job.learner.policy;
  const rl::TrainOptions o = ResolvedOptions(job, system);
  c.time_horizon = c.time_input ? (o.horizon > 0 ? o.horizon : system.spec().train_horizon) : 0;
  return c;
}

}  // namespace

void CheckTrainJob(const TrainJob& job) {
  const rl::System system = formats::BuildSystem(job.scenario);
  policy::LearnedPolicy policy(system.layout(), ResolvedPolicy(job, system));
  const rl::Trainer trainer(system, policy, ResolvedOptions(job, system));  // checks the memory of an iteration's batch
}

TrainResult RunTrainJob(const TrainJob& job, const std::function<void(const rl::IterationStats&)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  TrainResult r;
  r.system = std::make_unique<rl::System>(formats::BuildSystem(job.scenario));
  r.policy = std::make_unique<policy::LearnedPolicy>(r.system->layout(), ResolvedPolicy(job, *r.system));
  r.policy->Initialize(job.learner.train.seed);
  const rl::TrainOptions o = ResolvedOptions(job, *r.system);
  rl::Trainer trainer(*r.system, *r.policy, o);
  int first = 0;
  if (job.resume) {
    const formats::TrainCheckpoint& c = *job.resume;
    const std::string path = formats::CheckpointPath(job.checkpoint_dir);
    WCS_REQUIRE(c.params.size() == r.policy->num_params(),
                path << ": policy.params: expected " << r.policy->num_params() << " parameters, got " << c.params.size());
    WCS_REQUIRE(c.norm_offset.size() == r.policy->normalisation_offset().size() &&
                    c.norm_scale.size() == r.policy->normalisation_scale().size(),
                path << ": policy.normalisation: expected " << r.policy->normalisation_offset().size()
                     << " offsets and scales, got " << c.norm_offset.size() << " and " << c.norm_scale.size());
    r.policy->set_normalisation(c.norm_offset, c.norm_scale);
    r.policy->set_params(c.params);
    rl::Adam adam(r.policy->num_params());
    adam.Restore(c.adam_m, c.adam_v, c.adam_steps);
    trainer.Restore(adam, c.pretrain);
    WCS_REQUIRE(c.critic.has_value() == (trainer.critic() != nullptr),
                path << ": critic: " << (c.critic ? "present, but the learner has no critic" : "missing, but the learner has a critic"));
    if (c.critic) {
      rl::Adam critic_adam(c.critic->params.size());
      critic_adam.Restore(c.critic->adam_m, c.critic->adam_v, c.critic->adam_steps);
      trainer.RestoreCritic(c.critic->params, c.critic->fitted, c.critic->norm_offset, c.critic->norm_scale,
                            c.critic->target_offset, c.critic->target_scale, critic_adam);
    }
    if (o.average_power > 0 && !c.history.empty()) {
      const rl::IterationStats& last = c.history.back();
      trainer.set_dual(rl::Trainer::DualUpdate(last.dual, o.dual_step, last.mean_power, o.average_power));
    }
    r.history = c.history;
    first = c.next_iteration;
  } else {
    trainer.Prepare();
  }
  const std::string csv_path = job.checkpoint_dir + "/train.csv";
  auto checkpoint = [&](int next) {
    if (job.checkpoint_dir.empty()) return;
    formats::TrainCheckpoint c;
    c.configuration = TrainConfiguration(job);
    c.scenario_name = r.system->spec().name;
    c.scenario_hash = formats::ScenarioHash(r.system->spec());
    c.seed = job.learner.train.seed;
    c.next_iteration = next;
    c.params = r.policy->params();
    c.norm_offset = r.policy->normalisation_offset();
    c.norm_scale = r.policy->normalisation_scale();
    c.adam_m = trainer.adam().first_moment();
    c.adam_v = trainer.adam().second_moment();
    c.adam_steps = trainer.adam().steps();
    c.pretrain = trainer.pretrain_stats();
    if (const rl::Critic* critic = trainer.critic()) {
      formats::TrainCheckpoint::CriticState k;
      k.fitted = critic->fitted();
      k.params = critic->params();
      k.norm_offset = critic->offset();
      k.norm_scale = critic->scale();
      k.target_offset = critic->target_offset();
      k.target_scale = critic->target_scale();
      k.adam_m = trainer.critic_adam()->first_moment();
      k.adam_v = trainer.critic_adam()->second_moment();
      k.adam_steps = trainer.critic_adam()->steps();
      c.critic = std::move(k);
    }
    c.history = r.history;
    c.constrained = o.average_power > 0;
    // The checkpoint first: train.csv-so-far is for the reader, the checkpoint is what resumes.
    formats::WriteCheckpoint(job.checkpoint_dir, c);
    formats::WriteFileAtomic(csv_path, TrainCsv(r.history, o.average_power > 0));
  };
  const int total = o.iterations;
  if (!job.resume && job.stop_requested && job.stop_requested()) {
    checkpoint(0);
    throw TrainingStopped{0};
  }
  for (int k = first; k < total; ++k) {
    r.history.push_back(trainer.Iterate(k));
    if (progress) progress(r.history.back());
    const bool stop = job.stop_requested && job.stop_requested();
    const bool hopeless = job.max_bad_steps > 0 && TrailingSkipped(r.history) >= job.max_bad_steps;
    const bool periodic = job.checkpoint_every > 0 && (k + 1) % job.checkpoint_every == 0 && k + 1 < total;
    if (stop || hopeless || periodic) checkpoint(k + 1);
    if (hopeless) {
      const rl::IterationStats& s = r.history.back();
      std::ostringstream os;
      os << "training stopped after iteration " << k + 1 << " of " << total << ": the last " << job.max_bad_steps
         << " updates were skipped (non-finite or zero gradient; " << s.diverged << " of " << trainer.episodes()
         << " episodes of the last batch diverged; --max-bad-steps " << job.max_bad_steps << ")";
      if (!job.checkpoint_dir.empty()) os << "; " << csv_path << " holds the iterations so far";
      throw NumericalError(os.str());
    }
    if (stop) throw TrainingStopped{k + 1};
  }
  r.pretrain = trainer.pretrain_stats();
  r.episodes = trainer.episodes();
  r.horizon = trainer.horizon();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

void WriteTrainOutputs(const std::string& dir, const TrainJob& job, const TrainResult& r) {
  formats::EnsureDirectory(dir);
  const rl::ScenarioSpec& spec = r.system->spec();
  std::ostringstream timing;
  timing << "iteration,seconds\n";
  for (const auto& s : r.history) timing << s.iteration << "," << formats::FormatDouble(s.seconds) << "\n";
  formats::PolicyFileInfo info;
  info.scenario_name = spec.name;
  info.scenario_hash = formats::ScenarioHash(spec);
  info.seed = job.learner.train.seed;
  info.iterations = job.learner.train.iterations;
  info.average_power = job.learner.train.average_power;
  info.exploration_std = job.learner.train.std_final;
  long long diverged = 0, skipped = 0;
  for (const auto& s : r.history) {
    diverged += s.diverged;
    skipped += s.skipped;
  }
  formats::Json summary;
  summary["wcs_version"] = WCS_VERSION;
  summary["simd_target"] = simd::ActiveName();  // the kernels' instruction set (wcs/common/simd.h)
  summary["command"] = "train";
  summary["scenario"] = spec.name;
  summary["scenario_hash"] = info.scenario_hash;
  summary["seed"] = info.seed;
  summary["iterations"] = info.iterations;
  summary["episodes"] = r.episodes;
  summary["horizon"] = r.horizon;
  summary["head"] = policy::ToString(job.learner.policy.head);
  summary["pretrain"]["iterations"] = r.pretrain.iterations;
  summary["pretrain"]["initial_loss"] = formats::JsonValue(r.pretrain.initial_loss);
  summary["pretrain"]["final_loss"] = formats::JsonValue(r.pretrain.final_loss);
  summary["diverged_episodes"] = diverged;
  summary["skipped_updates"] = skipped;
  summary["final_mean_cost"] = formats::JsonValue(r.history.empty() ? 0.0 : r.history.back().mean_cost);
  const rl::TrainOptions& t = job.learner.train;
  if (t.average_power > 0) {
    // The constraint's satisfaction: the trained policy (mean action) on the scenario's test
    // episodes (its seed), the mean power per step with its 95% interval; the dual variable.
    rl::SimulationOptions so;
    so.episodes = spec.test_episodes;
    so.horizon = spec.test_horizon;
    so.seed = spec.seed;
    so.threads = t.threads;
    so.per_plant = false;
    const rl::SimulationResult sim = rl::Simulate(*r.system, *r.policy, so);
    const rl::CostSummary s = rl::Summarise(sim.power, sim.diverged);
    const rl::IterationStats* last = r.history.empty() ? nullptr : &r.history.back();
    formats::Json& c = summary["constraint"];
    c["average_power"] = t.average_power;
    c["dual_step"] = t.dual_step;
    c["final_dual"] = formats::JsonValue(
        last ? rl::Trainer::DualUpdate(last->dual, t.dual_step, last->mean_power, t.average_power) : 0.0);
    c["test_episodes"] = so.episodes;
    c["test_horizon"] = so.horizon;
    c["test_mean_power"] = formats::JsonValue(s.mean);
    c["test_std_error"] = formats::JsonValue(s.std_error);
    c["test_ci95"] = {formats::JsonValue(s.mean - 1.96 * s.std_error), formats::JsonValue(s.mean + 1.96 * s.std_error)};
    c["satisfied"] = s.mean - 1.96 * s.std_error <= t.average_power;
  }
  formats::WriteFileAtomic(dir + "/scenario.yaml", formats::ResolvedScenarioYaml(spec) + formats::LearnerYaml(job.learner));
  formats::WriteFileAtomic(dir + "/train.csv", TrainCsv(r.history, job.learner.train.average_power > 0));
  formats::WriteFileAtomic(dir + "/timing.csv", timing.str());
  formats::WriteFileAtomic(dir + "/policy.json", formats::PolicyJson(*r.policy, info));
  formats::WriteFileAtomic(dir + "/train-summary.json", summary.dump(1) + "\n");
}

}  // namespace wcs::studies
