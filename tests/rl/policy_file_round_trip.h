#pragma once
// The policy-file round trip shared by the learner-option tests: a trained 4-plant policy
// written by formats::PolicyJson, loaded back by formats::LoadPolicy, and both allocating on the
// same fixed observations (4 plants, 3 samples).

#include <cstdio>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "wcs/formats/policy_file.h"
#include "wcs/formats/scenario_file.h"
#include "wcs/policy/learned_policy.h"
#include "wcs/rl/environment.h"

namespace wcs::rl {

/// The file info of a test policy trained on `spec` for `iterations` iterations from seed 3.
inline formats::PolicyFileInfo TestPolicyInfo(const ScenarioSpec& spec, int iterations) {
  formats::PolicyFileInfo info;
  info.scenario_name = spec.name;
  info.scenario_hash = formats::ScenarioHash(spec);
  info.seed = 3;
  info.iterations = iterations;
  return info;
}

/// Writes PolicyJson(pol, info) to TempDir()/name, expects it to contain `key` (e.g.
/// "\"log_state\": true"), loads it back for `sys` and expects the loaded policy to allocate as
/// `pol` does on fixed observations of 4 plants. Returns the loaded policy.
inline std::unique_ptr<policy::LearnedPolicy> ExpectPolicyFileRoundTrip(const policy::LearnedPolicy& pol,
                                                                        const System& sys,
                                                                        const formats::PolicyFileInfo& info,
                                                                        const std::string& name, const std::string& key,
                                                                        formats::PolicyFileInfo* loaded_info = nullptr) {
  const std::string text = formats::PolicyJson(pol, info);
  EXPECT_NE(text.find(key), std::string::npos) << text.substr(0, 400);
  const std::string path = ::testing::TempDir() + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "w");
  EXPECT_NE(f, nullptr) << path;
  if (f == nullptr) return nullptr;
  std::fputs(text.c_str(), f);
  std::fclose(f);
  auto loaded = formats::LoadPolicy(path, sys, /*allow_other_scenario=*/false, loaded_info);
  Matrix X(4, 3), H(4, 3);
  X << 1, -2, 3, 0.5, 4, -1, 2, 2, 0.1, -3, 1, 5;
  H << 0.2, 1.5, 0.7, 2.0, 0.3, 1.1, 0.9, 0.4, 2.2, 1.3, 0.6, 0.8;
  Matrix P(4, 3), Q(4, 3);
  pol.Allocate(policy::Observation(X, H, 0), P);
  loaded->Allocate(policy::Observation(X, H, 0), Q);
  EXPECT_EQ(P, Q);
  return loaded;
}

}  // namespace wcs::rl
