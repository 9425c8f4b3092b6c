#include "app/learner_flags.h"

#include "wcs/common/check.h"

namespace wcs::app {

void LearnerFlags::Add(po::options_description& options, bool training_shape) {
  options.add_options()
      ("preset", po::value(&preset_)->default_value(preset_),
       "learner defaults: tuned (then the scenario's learner: section) or paper (the paper's literal settings; the section is ignored)")
      ("iterations", po::value(&iterations_), "REINFORCE iterations [default: learner.iterations]")
      ("architecture", po::value(&architecture_), "policy network: central, per-plant or deep-set [default: learner.policy.architecture]")
      ("hidden", po::value(&hidden_), "hidden layer sizes, e.g. 64,64 [default: learner.policy.hidden]")
      ("precision", po::value(&precision_),
       "network arithmetic: float64 or float32 (parameters stay double) [default: learner.policy.precision]");
  if (training_shape)
    options.add_options()
        ("episodes", po::value(&episodes_), "episodes per iteration [default: learner.episodes, else train.episodes]")
        ("horizon", po::value(&horizon_), "training horizon [default: learner.horizon]");
}

void LearnerFlags::Validate(const po::variables_map& vm) const {
  WCS_REQUIRE(preset_ == "tuned" || preset_ == "paper", "--preset: expected tuned or paper, got '" << preset_ << "'");
  WCS_REQUIRE(!vm.count("iterations") || (iterations_ >= 0 && iterations_ <= 10000000),
              "--iterations must be in [0, 1e7], got " << iterations_);
  WCS_REQUIRE(!vm.count("episodes") || (episodes_ > 0 && episodes_ <= 10000000),
              "--episodes must be in [1, 1e7], got " << episodes_);
  WCS_REQUIRE(!vm.count("horizon") || (horizon_ > 0 && horizon_ <= 1000000), "--horizon must be in [1, 1e6], got " << horizon_);
  policy::Architecture a;
  WCS_REQUIRE(!vm.count("architecture") || policy::ParseArchitecture(architecture_, &a),
              "--architecture: expected central, per-plant or deep-set, got '" << architecture_ << "'");
  if (vm.count("hidden")) ParseSizes("--hidden", hidden_);
  WCS_REQUIRE(!vm.count("precision") || precision_ == "float64" || precision_ == "float32",
              "--precision: expected float64 or float32, got '" << precision_ << "'");
}

rl::LearnerSpec LearnerFlags::Resolve(const formats::LoadedScenario& scenario, const po::variables_map& vm, bool paper_pretrain) const {
  const bool paper = preset_ == "paper";
  return ApplyFlags(formats::ParseLearner(scenario, paper ? rl::PaperLearner(paper_pretrain) : rl::TunedLearner(), !paper), vm);
}

rl::LearnerSpec LearnerFlags::ApplyFlags(rl::LearnerSpec s, const po::variables_map& vm) const {
  if (vm.count("iterations")) s.train.iterations = static_cast<int>(iterations_);
  if (vm.count("episodes")) s.train.episodes = static_cast<int>(episodes_);
  if (vm.count("horizon")) {
    s.train.horizon = static_cast<int>(horizon_);
    s.horizon_is_test = false;
  }
  if (vm.count("architecture"))
    policy::ParseArchitecture(architecture_, &s.policy.architecture);
  if (vm.count("hidden")) s.policy.hidden = ParseSizes("--hidden", hidden_);
  if (vm.count("precision"))
    s.policy.precision = precision_ == "float32" ? policy::MlpPrecision::kFloat32 : policy::MlpPrecision::kFloat64;
  return s;
}

}  // namespace wcs::app
