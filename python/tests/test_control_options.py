"""The control side's options from Python (docs/model.md, "Control-side options"): input limits,
the Kalman estimator and the packet delay are visible on wcs.Scenario, the vector environment
applies clipped inputs, and simulate/evaluate report the clipped share as `wcs simulate` does."""

import json

import numpy as np

import wcs
from conftest import SCENARIOS, run_wcs


def test_the_example_scenarios_expose_their_options():
    sat = wcs.load_scenario(SCENARIOS / "input-saturation.yaml")
    assert len(sat.input_limits) == sat.m
    for lim in sat.input_limits:
        np.testing.assert_array_equal(lim, [[-10.0, 10.0]])
    assert sat.estimator == "none" and sat.channel_delay == 0
    kal = wcs.load_scenario(SCENARIOS / "kalman-estimator.yaml")
    assert kal.estimator == "kalman" and kal.input_limits == [None] * kal.m
    # Scalar filter DARE P = a^2 P - a^2 P^2 / (P + r) + w in closed form, L = P / (P + r).
    r, w = 0.4, 1.0
    for gain, plant in zip(kal.kalman_gains, kal.discretise()):
        a = plant["A"][0, 0]
        c = r - a * a * r - w
        p = 0.5 * (-c + np.sqrt(c * c + 4 * w * r))
        np.testing.assert_allclose(gain, [[p / (p + r)]], rtol=1e-10)
    assert wcs.load_scenario(SCENARIOS / "packet-delay.yaml").channel_delay == 1
    assert wcs.load_scenario(SCENARIOS / "paper-noisy.yaml").kalman_gains == [None] * 10


def test_the_vector_environment_applies_clipped_inputs():
    sc = wcs.load_scenario(SCENARIOS / "paper-noisy.yaml", overrides={"plant_defaults.input_limits": [-0.5, 0.5]})
    k = np.array([p["K"][0, 0] for p in sc.discretise()])
    env = wcs.VectorEnv(sc, num_envs=32, seed=3)
    _, infos = env.reset()
    clipped = 0
    for _ in range(10):
        x_before = infos["x"]
        _, _, _, _, infos = env.step(np.full((32, 10), 0.3))
        u = np.where(infos["success"] == 1, -k * x_before, 0.0)
        np.testing.assert_allclose(infos["u"], np.clip(u, -0.5, 0.5), rtol=1e-14, atol=0)
        clipped += (np.abs(u) > 0.5).sum()
    assert clipped > 0


def test_simulate_reports_the_clipped_share_of_the_command_line():
    path = SCENARIOS / "input-saturation.yaml"
    mine = wcs.simulate(wcs.load_scenario(path), policies=["equal"], episodes=40, horizon=10, seed=2)
    cli = json.loads(run_wcs("simulate", path, "--policy", "equal", "--episodes", 40, "--horizon", 10, "--seed", 2,
                             "--json").stdout)
    sat = mine["policies"][0]["saturation"]
    assert sat == cli["policies"][0]["saturation"]
    assert sat["applied"] == 40 * 10 * 4 and 0 < sat["clipped"] < sat["applied"]
    assert sat["fraction"] == sat["clipped"] / sat["applied"]
    noisy = wcs.simulate(wcs.load_scenario(SCENARIOS / "paper-noisy.yaml"), policies=["equal"], episodes=10)
    assert "saturation" not in noisy["policies"][0]
