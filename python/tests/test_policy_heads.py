"""Policy heads and action modes from Python: a Dirichlet policy trains and reports its head;
Policy.with_action("sample") evaluates like `wcs evaluate --action sample`."""

import json

import numpy as np
import pytest

import wcs
from conftest import SCENARIOS, run_wcs


def test_sampled_actions_evaluate_like_the_cli(tmp_path):
    path = SCENARIOS / "paper-noisy.yaml"
    sc = wcs.load_scenario(path, overrides={"learner.pretrain_iterations": 5})
    r = wcs.train(sc, iterations=2, episodes=30)
    pol = r["policy"]
    assert pol.head == "gaussian-softmax" and pol.action == "mean" and pol.action_std is None
    pol.save(tmp_path / "policy.json", iterations=2)
    assert json.loads((tmp_path / "policy.json").read_text())["exploration_std"] == pytest.approx(0.1)
    sampled = pol.with_action("sample")
    assert sampled.action == "sample" and sampled.action_std == pytest.approx(0.1)
    assert pol.action == "mean"  # a copy: the original keeps its mode
    a = wcs.evaluate(sc, policies={"sampled": sampled, "mean": pol}, baselines=(), episodes=200)
    assert not np.array_equal(a["costs"]["sampled"], a["costs"]["mean"])
    cli = run_wcs("evaluate", path, "--set", "learner.pretrain_iterations=5", "--policy-file", tmp_path / "policy.json",
                  "--episodes", 200, "--json", "--action", "sample").stdout
    learned = json.loads(cli)["policies"][0]
    assert learned["mean"] == pytest.approx(a["policies"][0]["mean"], rel=1e-12)
    with pytest.raises(ValueError):
        pol.with_action("median")
    with pytest.raises(ValueError):
        wcs.make_policy(sc, "equal").with_action("sample")
    assert wcs.make_policy(sc, "equal").head is None


def test_a_dirichlet_policy_trains_and_samples_from_python():
    sc = wcs.load_scenario(SCENARIOS / "paper-noisy.yaml",
                           overrides={"learner.pretrain_iterations": 5, "learner.policy.head": "dirichlet"})
    r = wcs.train(sc, iterations=2, episodes=30)
    pol = r["policy"]
    assert pol.head == "dirichlet"
    sampled = pol.with_action("sample")
    assert sampled.action_std is None
    env = wcs.VectorEnv(sc, num_envs=6, seed=1)
    obs, infos = env.reset()
    p = sampled(obs, infos)
    assert p.shape == (6, 10) and np.all(p >= 0) and np.all(p.sum(axis=1) <= 3 + 1e-9)
    assert not np.allclose(p, pol(obs, infos))
