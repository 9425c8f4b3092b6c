"""The channel model options (docs/channel-models.md) from Python: scenarios with the channel keys
load, expose their channel, and step in VectorEnv; the SINR law's success frequency at equal
powers matches exp(-lambda gamma sigma2 / p) and Gauss-Markov fading's lag-1 autocorrelation
rho^2, within four standard errors."""

import numpy as np
import pytest

import wcs
from conftest import SCENARIOS


@pytest.mark.parametrize("name", ["gauss-markov", "shadowing", "sinr", "interference", "success-expression"])
def test_channel_scenarios_load_and_step(name):
    sc = wcs.load_scenario(SCENARIOS / f"{name}.yaml")
    ch = sc.channel
    assert not ch["paper"]
    assert ch["rate"].shape == (sc.m,) and ch["gains"].shape == (sc.m, sc.m)
    env = wcs.VectorEnv(sc, num_envs=4, seed=1, horizon=5)
    obs, _ = env.reset()
    for _ in range(5):
        obs, rewards, terminated, truncated, infos = env.step(np.full((4, sc.m), sc.power_budget / sc.m))
        assert np.all(np.isfinite(rewards)) and set(np.unique(infos["success"])) <= {0.0, 1.0}


def test_the_papers_channel_is_reported_as_such(noisy):
    ch = noisy.channel
    assert ch["paper"] and ch["fading"] == "iid-exponential" and ch["success"] == "exponential"
    assert np.all(ch["correlation"] == 0) and np.all(ch["path_gain"] == 1)


def test_sinr_success_frequency_matches_the_closed_form():
    sc = wcs.load_scenario(SCENARIOS / "sinr.yaml")
    ch = sc.channel
    assert ch["success"] == "sinr-threshold" and ch["threshold"] == 1.0 and ch["noise"] == 0.1
    n, steps, p = 500, 20, sc.power_budget / sc.m
    env = wcs.VectorEnv(sc, num_envs=n, seed=4, horizon=steps)
    env.reset()
    total = np.zeros(sc.m)
    for _ in range(steps):
        _, _, _, _, infos = env.step(np.full((n, sc.m), p))
        total += infos["success"].sum(axis=0)
    freq, want = total / (n * steps), np.exp(-ch["rate"] * ch["threshold"] * ch["noise"] / p)
    se = np.sqrt(want * (1 - want) / (n * steps))
    assert np.all(np.abs(freq - want) <= 4 * se), (freq, want, se)


def test_gauss_markov_fading_has_lag_one_autocorrelation_rho_squared():
    sc = wcs.load_scenario(SCENARIOS / "gauss-markov.yaml", overrides=["channel.fading.correlation=0.5"])
    rho = sc.channel["correlation"][0]
    assert rho == 0.5
    n, steps = 400, 40
    env = wcs.VectorEnv(sc, num_envs=n, seed=2, horizon=steps)
    _, infos = env.reset()
    h = [infos["h"].copy()]
    for _ in range(steps - 1):
        _, _, _, _, infos = env.step(np.full((n, sc.m), sc.power_budget / sc.m))
        h.append(infos["h"].copy())
    h = np.array(h)  # steps x envs x plants, Exp(1): mean 1, variance 1
    prod = ((h[1:] - 1) * (h[:-1] - 1)).mean(axis=0)  # per env and plant: independent chains
    r, se = prod.mean(), prod.std(ddof=1) / np.sqrt(prod.size)
    assert abs(r - rho**2) <= 4 * se, (r, se)


def test_fading_delay_shows_the_vector_env_the_fading_of_the_step_before():
    # observation.fading_delay = 1 with exact observations: VectorEnv's observed "h" at step t is
    # the true fading infos["h"] of step t - 1 (step 0's at step 0); the true fading is the same
    # sequence as without the delay (the delay draws nothing).
    over = {"observation.fading_variance": 0.0}
    late = wcs.load_scenario(SCENARIOS / "outdated-fading.yaml", overrides=over)
    now = wcs.load_scenario(SCENARIOS / "outdated-fading.yaml", overrides={**over, "observation.fading_delay": 0})
    assert late.fading_delay == 1 and now.fading_delay == 0
    n = 16
    envs = [wcs.VectorEnv(sc, num_envs=n, seed=5) for sc in (late, now)]
    (obs_l, inf_l), (obs_n, inf_n) = envs[0].reset(), envs[1].reset()
    truth = [inf_l["h"].copy()]
    np.testing.assert_array_equal(obs_l["h"], truth[0])
    p = np.full((n, late.m), late.power_budget / late.m)
    for t in range(1, 10):
        obs_l, _, _, _, inf_l = envs[0].step(p)
        obs_n, _, _, _, inf_n = envs[1].step(p)
        np.testing.assert_array_equal(inf_l["h"], inf_n["h"])
        np.testing.assert_array_equal(obs_n["h"], inf_n["h"])
        np.testing.assert_array_equal(obs_l["h"], truth[-1])
        truth.append(inf_l["h"].copy())
    assert not np.array_equal(truth[-1], truth[-2])


def test_fading_memory_reaches_the_vector_env_and_every_kind_of_policy():
    # observation.fading_memory: VectorEnv's "h_past" is the history of its own "h" (step 0's
    # repeated before it), and a trained policy stepped through VectorEnv with it gives exactly
    # the costs of the library's own loop (wcs.simulate) on the same seed.
    K = 2
    sc = wcs.load_scenario(SCENARIOS / "gauss-markov.yaml",
                           overrides={"observation.fading_memory": K, "learner.pretrain_iterations": 5})
    assert sc.fading_memory == K
    m = sc.m
    pol = wcs.train(sc, iterations=3, episodes=40)["policy"]
    n, seed = 60, 3
    ref = wcs.simulate(sc, policies=[pol], episodes=n, seed=seed)
    env = wcs.VectorEnv(sc, num_envs=n, seed=seed)
    assert env.single_observation_space["h_past"].shape == (K * m,)
    obs, infos = env.reset()
    seen = [obs["h"]]
    cost = np.zeros(n)
    for t in range(env.horizon):
        want = np.concatenate([seen[max(t - 1 - j, 0)] for j in range(K)], axis=1)
        np.testing.assert_array_equal(obs["h_past"], want)
        obs, rewards, _, truncated, infos = env.step(pol(obs, infos))
        cost -= rewards
        seen.append(obs["h"] if not truncated.any() else infos["final_observation"]["h"])
    assert truncated.all()
    np.testing.assert_array_equal(cost, ref["costs"]["learned"])
    # A Python policy sees the same history.
    shapes = []

    def mine(o):
        shapes.append(o["h_past"].shape)
        return np.full((o["x"].shape[0], m), sc.power_budget / m)

    wcs.evaluate(sc, policies={"mine": mine}, baselines=(), episodes=10)
    assert shapes and all(s == (10, K * m) for s in shapes)
    with pytest.raises(ValueError, match="h_past"):
        pol({"x": obs["x"], "h": obs["h"]})
