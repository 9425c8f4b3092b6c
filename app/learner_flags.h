#pragma once
// The command-line flags that shape the learner, shared by `wcs train` and `wcs reproduce`.

#include <string>

#include "app/cli_util.h"
#include "wcs/formats/learner_section.h"
#include "wcs/rl/presets.h"

namespace wcs::app {

class LearnerFlags {
 public:
  /// Adds --preset, --iterations, --architecture and --hidden, and with `training_shape` also
  /// --episodes and --horizon. The object must outlive the parse (it holds the values).
  void Add(po::options_description& options, bool training_shape);
  /// Checks the given values before any work; throws wcs::InputError naming the flag.
  void Validate(const po::variables_map& vm) const;
  /// The learner for a loaded scenario: the preset's defaults (rl::TunedLearner or
  /// rl::PaperLearner), then the scenario's composed `learner:` section (base files and --set
  /// applied; ignored with --preset paper), then the flags.
  rl::LearnerSpec Resolve(const formats::LoadedScenario& scenario, const po::variables_map& vm, bool paper_pretrain) const;

 private:
  rl::LearnerSpec ApplyFlags(rl::LearnerSpec s, const po::variables_map& vm) const;

  std::string preset_ = "tuned";
  std::string architecture_;
  std::string precision_;
  std::string hidden_;
  long long iterations_ = -1;
  long long episodes_ = -1;
  long long horizon_ = -1;
};

}  // namespace wcs::app
