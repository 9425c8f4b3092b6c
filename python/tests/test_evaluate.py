"""wcs.evaluate and wcs.simulate: Python policies next to the built-in ones on common random
numbers, the statistics of `wcs evaluate`, and an independent NumPy Monte Carlo."""

import json

import numpy as np
import pytest

import wcs
from conftest import SCENARIOS, run_wcs
from numpy_env import NumpyScalarEnv, control_aware


def test_evaluate_gives_the_statistics_of_the_command_line(noisy):
    mine = wcs.evaluate(noisy, policies=["equal", "control-aware", "myopic-optimal"], episodes=500, seed=3,
                        baselines=())
    cli = json.loads(run_wcs("evaluate", SCENARIOS / "paper-noisy.yaml", "--episodes", 500, "--seed", 3,
                             "--json").stdout)
    stats = {k: v for k, v in mine.items() if k not in ("costs", "discounted_costs", "diverged_episodes")}
    assert stats == cli
    assert [p["policy"] for p in mine["policies"]] == ["equal", "control-aware", "myopic-optimal"]
    for p in mine["policies"]:
        c = mine["costs"][p["policy"]]
        assert c.shape == (500,) and c.dtype == np.float64
        assert c.mean() == pytest.approx(p["mean"], rel=1e-12)
        assert not mine["diverged_episodes"][p["policy"]].any()


def test_a_python_policy_runs_on_the_same_draws_as_the_built_in_one(noisy):
    calls = []

    def numpy_control_aware(obs):
        calls.append((obs["x"].shape, obs["step"], int(obs["episode"][0])))
        return control_aware(obs, noisy.power_budget)

    r = wcs.evaluate(noisy, policies={"mine": numpy_control_aware}, baselines=("control-aware", "equal"),
                     episodes=400, seed=2, threads=2)
    names = [p["policy"] for p in r["policies"]]
    assert names == ["mine", "control-aware", "equal"]
    np.testing.assert_allclose(r["costs"]["mine"], r["costs"]["control-aware"], rtol=1e-9)
    assert r["compared"] == "mine"
    # batched: one call per step and chunk of episodes (128 per chunk), never per episode
    assert len(calls) == 40 * 4
    assert {c[0] for c in calls} == {(128, 10), (16, 10)}
    win = r["policies"][2]["win_rate_of_mine"]
    assert 0.5 < win <= 1.0


def test_an_exception_in_a_python_policy_reaches_the_caller(noisy):
    def broken(obs):
        raise RuntimeError("boom at step %d" % obs["step"])

    with pytest.raises(RuntimeError, match="boom at step 0"):
        wcs.evaluate(noisy, policies={"broken": broken}, episodes=300, threads=2)


def test_a_python_policy_that_breaks_the_budget_is_a_value_error(noisy):
    with pytest.raises(ValueError, match=r"'greedy': episode 0, step 0: .*sum of 10"):
        wcs.evaluate(noisy, policies={"greedy": lambda obs: np.ones((len(obs["x"]), 10))}, episodes=10)
    with pytest.raises(ValueError, match=r"shape \(10, 10\)"):
        wcs.evaluate(noisy, policies={"bad": lambda obs: np.ones(3)}, episodes=10)
    with pytest.raises(wcs.InputError, match="nonexistent"):
        wcs.evaluate(noisy, policies=["nonexistent"], episodes=10)
    with pytest.raises(ValueError, match="'equal' is given twice"):
        wcs.simulate(noisy, policies=[wcs.make_policy(noisy, "equal"), "equal"], episodes=10)


def test_simulate_returns_costs_and_trajectories(noisy):
    r = wcs.simulate(noisy, policies=["equal"], episodes=50, seed=4, horizon=12, trajectories=True)
    tr = r["trajectories"]["equal"]
    assert tr["x"].shape == (13, 10) and tr["p"].shape == (12, 10) and tr["stage_cost"].shape == (12,)
    np.testing.assert_allclose(tr["p"], 0.3)
    assert tr["stage_cost"].sum() == pytest.approx(r["costs"]["equal"][0], rel=1e-12)
    np.testing.assert_allclose(tr["stage_cost"], (tr["x"][1:] ** 2).sum(axis=1), rtol=1e-12)


@pytest.mark.parametrize("policy", ["equal", "control-aware"])
def test_the_baselines_agree_with_an_independent_numpy_monte_carlo(noisy, policy):
    """The mean test cost of the library and of numpy_env (its own random numbers, written from
    docs/model.md) agree within 4 standard errors of their difference."""
    n, horizon = 20000, 40
    r = wcs.simulate(noisy, policies=[policy], episodes=n, seed=11, threads=2)
    lib = r["policies"][0]
    env = NumpyScalarEnv(noisy, n, seed=12345)
    obs = env.reset()
    cost = np.zeros(n)
    for _ in range(horizon):
        p = np.full((n, 10), 0.3) if policy == "equal" else control_aware(obs, 3.0)
        obs, c = env.step(p)
        cost += c
    se = np.hypot(lib["std_error"], cost.std(ddof=1) / np.sqrt(n))
    assert abs(lib["mean"] - cost.mean()) < 4 * se, (lib["mean"], cost.mean(), se)


def test_the_statistics_options_reach_the_paired_comparison(noisy):
    r = wcs.evaluate(noisy, episodes=300, reference="equal", interval="bca", resamples=200)
    assert r["interval"]["method"] == "BCa bootstrap" and r["interval"]["resamples"] == 200
    ca = r["policies"][1]
    assert ca["policy"] == "control-aware" and ca["paired"]["reference"] == "equal"
    lo, hi = ca["mean_ci"]
    assert lo < ca["mean"] < hi
    # the paired difference is the mean of the per-episode differences on common random numbers
    d = r["costs"]["control-aware"] - r["costs"]["equal"]
    assert ca["paired"]["difference"] == pytest.approx(d.mean(), rel=1e-9)
    with pytest.raises(ValueError, match=r"reference: expected one of the evaluated policies .*got 'nope'"):
        wcs.evaluate(noisy, episodes=10, reference="nope")
    with pytest.raises(ValueError, match="interval"):
        wcs.evaluate(noisy, episodes=10, interval="normal")
