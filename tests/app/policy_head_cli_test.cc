// learner.policy.head and `wcs evaluate --action` as a user runs them: a Dirichlet policy trains
// byte-identically for one and two threads and is read back with its head; sampled-action
// evaluation is byte-identical for one and two threads, leaves the other policies' results (the
// common random numbers) unchanged and records its mode; bad values exit 2 with one line naming
// file, line, key, expected and found.

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"

namespace wcs::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

std::string Noisy() { return "'" + SourcePath("scenarios/paper-noisy.yaml") + "'"; }

// paper-noisy with its learner section replaced by `learner`.
std::string WithLearner(const TempDir& tmp, const std::string& name, const std::string& learner) {
  std::string text = ReadFile(SourcePath("scenarios/paper-noisy.yaml"));
  if (const auto at = text.find("\nlearner:"); at != std::string::npos) text.resize(at + 1);
  const std::string path = tmp / name;
  std::ofstream(path) << text << learner;
  return path;
}

const std::string kQuick = " --iterations 3 --episodes 100 --horizon 10 --seed 9 --quiet";
// paper-noisy's own learner pre-trains its per-plant network for 2000 minibatches; 100 are enough
// here (and keep these tests short under the sanitizers).
const std::string kShortPretraining = " --set learner.pretrain_iterations=100";

TEST(PolicyHeadCli, DirichletTrainingIsByteIdenticalForOneAndTwoThreadsAndEvaluatesWithItsHead) {
  TempDir tmp;
  const std::string scen = WithLearner(tmp, "d.yaml", "learner:\n  pretrain_iterations: 10\n  policy:\n    head: dirichlet\n");
  for (int threads : {1, 2}) {
    const CommandResult r = RunWcs("train '" + scen + "'" + kQuick + " --threads " + std::to_string(threads) + " --out '" +
                                   tmp / ("t" + std::to_string(threads)) + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  for (const char* f : {"train.csv", "policy.json", "scenario.yaml"}) {
    const std::string a = ReadFile(tmp / ("t1/" + std::string(f)));
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_TRUE(a == ReadFile(tmp / ("t2/" + std::string(f)))) << f << " differs between 1 and 2 threads";
  }
  const json pol = json::parse(ReadFile(tmp / "t1/policy.json"));
  EXPECT_EQ(pol["head"], "dirichlet");
  EXPECT_FALSE(pol.contains("exploration_std"));  // the Dirichlet's spread is in alpha
  const std::string ev = "evaluate " + Noisy() + " --policy-file '" + tmp / "t1/policy.json" + "' --episodes 300 --seed 4 --json";
  for (const char* mode : {"mean", "sample"}) {
    const CommandResult r = RunWcs(ev + " --action " + mode);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["policy_head"], "dirichlet");
    EXPECT_EQ(j["action"]["mode"], mode);
  }
}

// Sampled actions of a Gaussian-softmax policy: the file's exploration std; one and two threads
// give the same bytes; the baselines' results are those of the mean-action run (their random
// numbers are not touched), the learned policy's are not.
TEST(PolicyHeadCli, SampledActionEvaluationIsThreadCountIndependentAndKeepsTheCommonRandomNumbers) {
  TempDir tmp;
  ASSERT_EQ(RunWcs("train " + Noisy() + kQuick + kShortPretraining + " --out '" + tmp / "g" + "'").exit_code, 0);
  const json pol = json::parse(ReadFile(tmp / "g/policy.json"));
  EXPECT_EQ(pol["head"], "gaussian-softmax");
  ASSERT_TRUE(pol.contains("exploration_std"));
  const std::string ev = "evaluate " + Noisy() + " --policy-file '" + tmp / "g/policy.json" + "' --episodes 300 --seed 4 --json";
  const CommandResult s1 = RunWcs(ev + " --action sample --threads 1");
  const CommandResult s2 = RunWcs(ev + " --action sample --threads 2");
  const CommandResult mean = RunWcs(ev);
  ASSERT_EQ(s1.exit_code, 0) << s1.err;
  ASSERT_EQ(s2.exit_code, 0) << s2.err;
  ASSERT_EQ(mean.exit_code, 0) << mean.err;
  EXPECT_EQ(s1.out, s2.out);
  const json a = json::parse(s1.out), b = json::parse(mean.out);
  EXPECT_EQ(a["action"]["mode"], "sample");
  EXPECT_EQ(a["action"]["std"], pol["exploration_std"]);
  EXPECT_EQ(b["action"]["mode"], "mean");
  ASSERT_EQ(a["policies"].size(), b["policies"].size());
  EXPECT_NE(a["policies"][0]["mean"], b["policies"][0]["mean"]);  // the learned policy
  for (std::size_t k = 1; k < a["policies"].size(); ++k) EXPECT_EQ(a["policies"][k]["mean"], b["policies"][k]["mean"]);
  // --out records it in summary.json.
  ASSERT_EQ(RunWcs(ev + " --action sample --no-figures --out '" + tmp / "ev" + "'").exit_code, 0);
  const json summary = json::parse(ReadFile(tmp / "ev/summary.json"));
  EXPECT_EQ(summary["action"]["mode"], "sample");
  EXPECT_EQ(summary["policy_head"], "gaussian-softmax");
  // A file without "head" (written before 0.2.0) is gaussian-softmax; without exploration_std it
  // evaluates with mean actions but refuses sampled ones.
  json old = pol;
  old.erase("head");
  old.erase("exploration_std");
  std::ofstream(tmp / "old.json") << old.dump(1);
  const std::string ev_old = "evaluate " + Noisy() + " --policy-file '" + tmp / "old.json" + "' --episodes 300 --seed 4 --json";
  const CommandResult o = RunWcs(ev_old);
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_EQ(json::parse(o.out)["policies"], b["policies"]);
  const CommandResult os = RunWcs(ev_old + " --action sample");
  EXPECT_EQ(os.exit_code, 2);
  EXPECT_EQ(Lines(os.err), 1) << os.err;
  EXPECT_NE(os.err.find(tmp / "old.json" + ": exploration_std: expected a number > 0 for --action sample"), std::string::npos)
      << os.err;
  // --action-std gives it (here the one the newer file records: the same results).
  const CommandResult with_std =
      RunWcs(ev_old + " --action sample --threads 1 --action-std " + pol["exploration_std"].dump());
  ASSERT_EQ(with_std.exit_code, 0) << with_std.err;
  EXPECT_EQ(json::parse(with_std.out)["policies"], a["policies"]);
}

TEST(PolicyHeadCli, BadHeadsAndActionsExitTwoWithOneLineNamingFileLineKeyExpectedAndFound) {
  TempDir tmp;
  struct Case {
    std::string learner, extra, expected;
  };
  const Case cases[] = {
      {"learner:\n  policy:\n    head: beta\n", "", ":36: learner.policy.head: expected one of gaussian-softmax, dirichlet, water-fill, got 'beta'"},
      {"learner:\n  algorithm: ppo\n  policy:\n    head: dirichlet\n", "",
       ":35: learner.algorithm: expected reinforce or actor-critic with learner.policy.head = dirichlet"},
      {"learner:\n  policy:\n    head: dirichlet\n", " --set channel.channels=3",
       ": learner.policy.head: expected gaussian-softmax with channel.channels = 3 < m = 10"}};
  int k = 0;
  for (const Case& c : cases) {
    const std::string path = WithLearner(tmp, "s" + std::to_string(k++) + ".yaml", c.learner);
    const CommandResult r = RunWcs("train '" + path + "' --iterations 1 --quiet --out '" + tmp / "out" + "'" + c.extra);
    EXPECT_EQ(r.exit_code, 2) << c.learner;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp / "out"));
  }
  // --action: a bad value, or no trained policy to sample.
  const CommandResult bad = RunWcs("evaluate " + Noisy() + " --policy equal,control-aware --episodes 5 --action median");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(Lines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("--action: expected mean or sample, got 'median'"), std::string::npos) << bad.err;
  const CommandResult none = RunWcs("evaluate " + Noisy() + " --policy equal,control-aware --episodes 5 --action sample");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("--action: expected a --policy-file"), std::string::npos) << none.err;
  const CommandResult std_alone = RunWcs("evaluate " + Noisy() + " --policy equal,control-aware --episodes 5 --action-std 0.3");
  EXPECT_EQ(std_alone.exit_code, 2);
  EXPECT_NE(std_alone.err.find("--action-std: expected a number > 0 with --action sample, got 0.3 without it"), std::string::npos)
      << std_alone.err;
  // A policy file with an unknown head names the file and the key.
  ASSERT_EQ(RunWcs("train " + Noisy() + kShortPretraining + " --iterations 1 --episodes 40 --horizon 5 --quiet --out '" + tmp / "t" + "'").exit_code, 0);
  json pol = json::parse(ReadFile(tmp / "t/policy.json"));
  pol["head"] = "beta";
  std::ofstream(tmp / "beta.json") << pol.dump(1);
  const CommandResult h = RunWcs("evaluate " + Noisy() + " --policy-file '" + tmp / "beta.json" + "' --episodes 5");
  EXPECT_EQ(h.exit_code, 2);
  EXPECT_EQ(Lines(h.err), 1) << h.err;
  EXPECT_NE(h.err.find(tmp / "beta.json" + ": head: expected gaussian-softmax, dirichlet or water-fill, got \"beta\""), std::string::npos)
      << h.err;
}

}  // namespace
}  // namespace wcs::testing
