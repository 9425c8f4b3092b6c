"""Scheduling over channel.channels < m (docs/scheduling.md) from Python: a scheduling scenario
steps in wcs.VectorEnv, the channel rule is a ValueError, and the scheduling baselines agree with
the command line."""

import json

import numpy as np
import pytest

import wcs
from conftest import SCENARIOS, run_wcs


@pytest.fixture(scope="module")
def sched():
    return wcs.load_scenario(SCENARIOS / "scheduling-20x4.yaml")


def test_a_scheduling_scenario_steps_with_at_most_n_plants_powered(sched):
    env = wcs.VectorEnv(sched, num_envs=3, seed=2, horizon=5)
    env.reset()
    for t in range(5):
        a = np.zeros((3, 20))
        for e in range(3):
            a[e, [(4 * t + k) % 20 for k in range(4)]] = 2.0  # round-robin by hand, 4 x 2 = p_max
        obs, reward, terminated, truncated, info = env.step(a)
        assert reward.shape == (3,) and np.all(np.isfinite(reward))
    with pytest.raises(ValueError, match=r"at most channel.channels = 4 powers > 0, got 5"):
        env.reset()
        a = np.zeros((3, 20))
        a[:, :5] = 1.0
        env.step(a)


def test_the_scheduling_baselines_match_the_command_line(sched):
    names = ["round-robin", "largest-x-first", "max-weight"]
    mine = wcs.evaluate(sched, policies=names, episodes=200, seed=4, baselines=())
    cli = json.loads(run_wcs("evaluate", SCENARIOS / "scheduling-20x4.yaml", "--policy", ",".join(names),
                             "--episodes", 200, "--seed", 4, "--json").stdout)
    stats = {k: v for k, v in mine.items() if k not in ("costs", "discounted_costs", "diverged_episodes")}
    assert stats == cli


def test_a_python_policy_that_powers_too_many_plants_is_a_value_error(sched):
    with pytest.raises(ValueError, match=r"'greedy': episode 0, step 0: expected at most channel.channels = 4"):
        wcs.evaluate(sched, policies={"greedy": lambda obs: np.full((len(obs["x"]), 20), 0.4)}, episodes=10,
                     baselines=())
