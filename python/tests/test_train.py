"""wcs.train, Policy.save and load_policy: the library's learner from Python, byte-identical to
`wcs train`."""

import numpy as np
import pytest

import wcs
from conftest import SCENARIOS, run_wcs



def test_train_writes_what_wcs_train_writes(tmp_path):
    path = SCENARIOS / "paper-noisy.yaml"
    sc = wcs.load_scenario(path, overrides={"learner.pretrain_iterations": 5})
    seen = []
    r = wcs.train(sc, iterations=4, episodes=40, threads=2, out=tmp_path / "py", progress=seen.append)
    run_wcs("train", path, "--set", "learner.pretrain_iterations=5", "--iterations", 4, "--episodes", 40,
            "--threads", 1, "--out", tmp_path / "cli", "--quiet")
    for f in ("policy.json", "train.csv", "train-summary.json", "scenario.yaml"):
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    h = r["history"]
    assert h["iteration"].tolist() == [1, 2, 3, 4] or h["iteration"].tolist() == [0, 1, 2, 3]
    assert h["mean_cost"].shape == (4,) and np.all(np.isfinite(h["mean_cost"]))
    assert len(seen) == 4 and seen[-1]["mean_cost"][0] == h["mean_cost"][-1]
    assert r["episodes"] == 40 and r["policy"].trained
    with pytest.raises(wcs.InputError):
        wcs.train(sc, iterations=1, out=tmp_path / "py")  # holds a run


def test_a_saved_policy_loads_and_evaluates_like_the_trained_one(tmp_path):
    sc = wcs.load_scenario(SCENARIOS / "paper-noisy.yaml", overrides={"learner.pretrain_iterations": 5})
    r = wcs.train(sc, iterations=2, episodes=30)
    r["policy"].save(tmp_path / "policy.json", iterations=2)
    again = wcs.load_policy(tmp_path / "policy.json", sc)
    a = wcs.evaluate(sc, policies={"trained": r["policy"], "loaded": again}, baselines=(), episodes=200)
    np.testing.assert_array_equal(a["costs"]["trained"], a["costs"]["loaded"])
    cli = run_wcs("evaluate", SCENARIOS / "paper-noisy.yaml", "--set", "learner.pretrain_iterations=5",
                  "--policy-file", tmp_path / "policy.json", "--episodes", 200, "--json").stdout
    import json
    learned = json.loads(cli)["policies"][0]
    assert learned["mean"] == pytest.approx(a["policies"][0]["mean"], rel=1e-12)
    # a policy is called like the environment's observations
    env = wcs.VectorEnv(sc, num_envs=6, seed=1)
    obs, infos = env.reset()
    p = again(obs, infos)
    assert p.shape == (6, 10) and np.all(p >= 0) and np.all(p.sum(axis=1) <= 3 + 1e-9)
    with pytest.raises(wcs.InputError):
        wcs.load_policy(tmp_path / "policy.json", SCENARIOS / "paper-clean.yaml")
    with pytest.raises(ValueError):
        wcs.make_policy(sc, "equal").save(tmp_path / "x.json")
