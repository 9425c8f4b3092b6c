"""wcs.VectorEnv: spaces, shapes, reset/step semantics and autoreset, seeding, errors, the
equivalence with `wcs simulate`, and no leaks."""

import csv
import resource

import numpy as np
import pytest

import wcs
from conftest import SCENARIOS, run_wcs
from numpy_env import control_aware


def test_spaces_follow_the_gymnasium_conventions(noisy):
    env = wcs.VectorEnv(noisy, num_envs=7, seed=3)
    assert env.num_envs == 7 and env.horizon == 40
    assert env.single_observation_space["x"].shape == (10,)
    assert env.single_observation_space["h"].shape == (10,)
    assert env.observation_space["x"].shape == (7, 10)
    assert env.single_action_space.shape == (10,) and env.action_space.shape == (7, 10)
    assert env.action_space.dtype == np.float64
    assert np.all(env.action_space.low == 0) and np.all(env.action_space.high == 3.0)
    # noisy fading observations can be negative; exact ones cannot
    assert env.single_observation_space["h"].low[0] == -np.inf
    clean = wcs.VectorEnv(SCENARIOS / "paper-clean.yaml", num_envs=2)
    assert clean.single_observation_space["h"].low[0] == 0.0
    env.action_space.seed(1)
    for _ in range(20):
        a = env.action_space.sample()
        assert a.shape == (7, 10) and env.action_space.contains(a)
        assert np.all(a.sum(axis=1) <= 3.0 + 1e-12)
    obs = env.observation_space.sample()
    assert env.observation_space.contains(obs)
    assert not env.action_space.contains(np.full((7, 10), 1.0))  # sums to 10 > 3


def test_reset_and_step_return_arrays_of_the_documented_shapes(noisy):
    env = wcs.VectorEnv(noisy, num_envs=5, seed=1, horizon=4)
    obs, infos = env.reset()
    assert set(obs) == {"x", "h"}
    for key, shape in (("x", (5, 10)), ("h", (5, 10))):
        assert obs[key].shape == shape and obs[key].dtype == np.float64 and obs[key].flags.c_contiguous
        assert infos[key].shape == shape
    assert infos["episode"].tolist() == [0, 1, 2, 3, 4] and infos["step"] == 0
    obs, rewards, terminated, truncated, infos = env.step(np.full((5, 10), 0.3))
    assert rewards.shape == (5,) and rewards.dtype == np.float64
    assert terminated.dtype == np.bool_ and truncated.dtype == np.bool_
    assert not terminated.any() and not truncated.any()
    assert infos["success"].shape == (5, 10) and set(np.unique(infos["success"])) <= {0.0, 1.0}
    assert infos["u"].shape == (5, 10) and infos["step"] == 1
    # The reward is minus the stage cost of the state after the transition (Q = 1, x* = 0).
    np.testing.assert_allclose(rewards, -(infos["x"] ** 2).sum(axis=1), rtol=1e-13)
    # The observation is the true state and fading plus noise of variance 0.4.
    assert not np.array_equal(obs["x"], infos["x"])


def test_the_controller_acts_exactly_when_its_packet_arrives(noisy):
    k = np.array([p["K"][0, 0] for p in noisy.discretise()])
    env = wcs.VectorEnv(noisy, num_envs=64, seed=2)
    _, infos = env.reset()
    arrived = 0
    for _ in range(10):
        x_before = infos["x"]
        _, _, _, _, infos = env.step(np.full((64, 10), 0.3))
        s = infos["success"]
        np.testing.assert_allclose(infos["u"], np.where(s == 1, -k * x_before, 0.0), rtol=1e-14, atol=0)
        arrived += s.sum()
    # 640 x 10 packets at p = 0.3 over Exp(1) fading: P(arrival) = 1 - 1/(1 + 0.3) = 0.2308
    n = 640 * 10
    assert abs(arrived / n - 0.3 / 1.3) < 4 * np.sqrt(0.23 * 0.77 / n)


def test_episodes_truncate_at_the_horizon_and_restart_with_the_final_observation(noisy):
    env = wcs.VectorEnv(noisy, num_envs=3, seed=4, horizon=3)
    obs, infos = env.reset()
    for t in range(3):
        last_x = infos["x"]
        obs, rewards, terminated, truncated, infos = env.step(np.full((3, 10), 0.1))
        assert truncated.all() == (t == 2) and truncated.any() == (t == 2)
        assert ("final_observation" in infos) == (t == 2)
    assert infos["episode"].tolist() == [3, 4, 5] and infos["step"] == 0
    assert infos["final_info"]["episode"].tolist() == [0, 1, 2]
    assert infos["_final_observation"].all()
    fx = infos["final_info"]["x"]
    np.testing.assert_allclose(rewards, -(fx ** 2).sum(axis=1), rtol=1e-13)
    assert infos["final_observation"]["x"].shape == (3, 10)
    # the returned observation belongs to the new episodes: x_0 ~ N(0, 1) afresh
    assert not np.allclose(infos["x"], fx)
    # episodes 3..5 of the seed are what a fresh environment's second reset gives
    other = wcs.VectorEnv(noisy, num_envs=3, seed=4, horizon=3)
    other.reset()
    _, again = other.reset()
    np.testing.assert_array_equal(again["x"], infos["x"])


def rollout(env, steps, policy=None, seed=None):
    obs, infos = env.reset(seed=seed)
    xs = [obs["x"]]
    for _ in range(steps):
        a = np.full((env.num_envs, env.scenario.m), env.scenario.power_budget / env.scenario.m) if policy is None \
            else policy(obs)
        obs, _, _, _, infos = env.step(a)
        xs.append(obs["x"])
    return np.stack(xs)


def test_a_seed_gives_the_same_trajectories_for_any_thread_count(noisy):
    ca = lambda obs: control_aware(obs, 3.0)
    one = rollout(wcs.VectorEnv(noisy, 300, seed=9, threads=1), 50, ca)
    two = rollout(wcs.VectorEnv(noisy, 300, seed=9, threads=2), 50, ca)
    np.testing.assert_array_equal(one, two)
    env = wcs.VectorEnv(noisy, 300, seed=9, threads=2)
    np.testing.assert_array_equal(rollout(env, 5, ca, seed=9), one[:6])
    assert not np.array_equal(rollout(env, 5, ca, seed=10), one[:6])


def test_bad_actions_raise_value_error_naming_the_environment_and_the_sum(noisy):
    env = wcs.VectorEnv(noisy, num_envs=4, seed=1)
    with pytest.raises(ValueError, match="reset"):
        env.step(np.zeros((4, 10)))
    env.reset()
    a = np.full((4, 10), 0.3)
    a[2, 5] = 0.5
    with pytest.raises(ValueError, match=r"actions\[2\].*sum of 3\.2"):
        env.step(a)
    a[2, 5] = 0.3
    a[1, 0] = -0.1
    with pytest.raises(ValueError, match=r"actions\[1\].*>= 0"):
        env.step(a)
    a[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"actions\[1\].*finite"):
        env.step(a)
    with pytest.raises(ValueError, match=r"shape \(4, 10\)"):
        env.step(np.zeros((4, 9)))
    with pytest.raises(wcs.InputError, match="num_envs"):
        wcs.VectorEnv(noisy, num_envs=0)
    with pytest.raises(TypeError):
        wcs.VectorEnv(noisy, num_envs=2.5)
    # a rejected step changed nothing: the next valid one is step 1 of episode 0
    _, _, _, _, infos = env.step(np.full((4, 10), 0.3))
    assert infos["step"] == 1 and infos["episode"].tolist() == [0, 1, 2, 3]
    # float32 and Fortran-ordered actions are converted
    env.step(np.asfortranarray(np.full((4, 10), 0.3, dtype=np.float32)))


def read_costs(path, policy):
    with open(path) as f:
        return np.array([float(row[f"{policy}.cost"]) for row in csv.DictReader(f)])


@pytest.mark.parametrize("threads", [1, 2])
def test_the_same_seed_and_allocations_give_exactly_the_costs_of_wcs_simulate(noisy, tmp_path, threads):
    n, seed = 300, 5
    run_wcs("simulate", SCENARIOS / "paper-noisy.yaml", "--policy", "control-aware", "--episodes", n, "--seed", seed,
            "--out", tmp_path / "cli")
    cli = read_costs(tmp_path / "cli" / "costs.csv", "control-aware")
    builtin = wcs.make_policy(noisy, "control-aware")
    mine = wcs.make_policy(noisy, "control-aware")
    for policy, exact in ((lambda obs, infos: builtin(obs, infos), True),
                          (lambda obs, infos: control_aware(obs, 3.0), False)):
        env = wcs.VectorEnv(noisy, num_envs=n, seed=seed, threads=threads)
        obs, infos = env.reset()
        cost = np.zeros(n)
        for _ in range(env.horizon):
            obs, rewards, _, truncated, infos = env.step(policy(obs, infos))
            cost -= rewards
        assert truncated.all()
        if exact:
            np.testing.assert_array_equal(cost, cli)
        else:  # NumPy's control-aware rounds differently in the last bit
            np.testing.assert_allclose(cost, cli, rtol=1e-9)
    assert mine.name == "control-aware"


@pytest.mark.parametrize("dynamics", ["nonlinear", "linearised"])
def test_every_dynamics_mode_gives_exactly_the_costs_of_wcs_simulate(tmp_path, dynamics):
    path = SCENARIOS / "pendulum-nonlinear.yaml"
    sc = wcs.load_scenario(path, overrides={"dynamics": dynamics})
    assert sc.dynamics == dynamics
    n, seed, horizon = 20, 3, 15
    run_wcs("simulate", path, "--set", f"dynamics={dynamics}", "--policy", "equal", "--episodes", n, "--seed", seed,
            "--horizon", horizon, "--out", tmp_path / "cli")
    cli = read_costs(tmp_path / "cli" / "costs.csv", "equal")
    env = wcs.VectorEnv(sc, num_envs=n, seed=seed, horizon=horizon, threads=2)
    env.reset()
    a = np.full((n, sc.m), sc.power_budget / sc.m)
    cost = np.zeros(n)
    for _ in range(horizon):
        _, rewards, _, _, _ = env.step(a)
        cost -= rewards
    np.testing.assert_array_equal(cost, cli)


def test_trajectory_of_episode_0_matches_the_simulate_trajectory_file(noisy, tmp_path):
    run_wcs("simulate", SCENARIOS / "paper-noisy.yaml", "--policy", "equal", "--episodes", 4, "--seed", 2,
            "--out", tmp_path / "cli")
    with open(tmp_path / "cli" / "trajectory-equal.csv") as f:
        rows = list(csv.DictReader(f))
    env = wcs.VectorEnv(noisy, num_envs=4, seed=2)
    obs, infos = env.reset()
    for t in range(env.horizon):
        for i in (1, 10):
            assert float(rows[t][f"p{i}.x0"]) == infos["x"][0, i - 1]
            assert float(rows[t][f"p{i}.x_obs0"]) == obs["x"][0, i - 1]
            assert float(rows[t][f"p{i}.h"]) == infos["h"][0, i - 1]
        obs, _, _, truncated, infos = env.step(np.full((4, 10), 0.3))
        assert float(rows[t]["p3.success"]) == infos["success"][0, 2]


def rss_kib():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def test_a_long_loop_does_not_grow_memory(noisy):
    env = wcs.VectorEnv(noisy, num_envs=8, seed=1, horizon=40)
    a = np.full((8, 10), 0.3)
    env.reset()
    for _ in range(10_000):
        env.step(a)
    before = rss_kib()
    for _ in range(100_000):
        env.step(a)
    grown = rss_kib() - before
    # one leaked array of 8 x 10 doubles per step would be 60 MiB
    assert grown < 4 * 1024, f"resident memory grew by {grown} KiB over 10^5 steps"


def test_arrays_a_caller_keeps_are_never_overwritten(noisy):
    env = wcs.VectorEnv(noisy, num_envs=16, seed=1, horizon=5)
    obs, infos = env.reset()
    kept = [(obs, infos)]
    copies = [({k: v.copy() for k, v in obs.items()}, infos["x"].copy())]
    for t in range(12):
        obs, rewards, _, _, infos = env.step(np.full((16, 10), 0.3))
        if t % 3 == 0:
            kept.append((obs, infos))
            copies.append(({k: v.copy() for k, v in obs.items()}, infos["x"].copy()))
        else:
            del obs, infos  # dropped arrays may be reused
    for (o, i), (oc, xc) in zip(kept, copies):
        for k in o:
            np.testing.assert_array_equal(o[k], oc[k])
        np.testing.assert_array_equal(i["x"], xc)
    assert len({id(o["x"]) for o, _ in kept}) == len(kept)


def test_threads_sharing_an_environment_step_it_one_at_a_time(noisy):
    import threading
    env = wcs.VectorEnv(noisy, num_envs=64, seed=1, horizon=1000)
    env.reset()
    steps = []

    def work():
        for _ in range(50):
            _, _, _, _, infos = env.step(np.full((64, 10), 0.3))
            steps.append(infos["step"])

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(steps) == list(range(1, 201))
