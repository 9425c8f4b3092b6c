"""wcs.load_scenario, Scenario.discretise and resolved_yaml, and wcs.InputError."""

import math

import numpy as np
import pytest

import wcs
from conftest import SCENARIOS, run_wcs


def test_version_is_the_libraries():
    assert wcs.__version__ == run_wcs("--version").stdout.split()[-1]


def test_paper_noisy_has_the_papers_shape(noisy):
    assert (noisy.m, noisy.state_dim, noisy.input_dim) == (10, 10, 10)
    assert noisy.power_budget == 3.0
    assert noisy.plant_names == [f"p{i}" for i in range(1, 11)]
    assert noisy.state_offsets == list(range(10))
    assert (noisy.test_episodes, noisy.test_horizon, noisy.seed) == (2000, 40, 1)
    assert noisy.dynamics == "linear"


def test_overrides_compose_as_on_the_command_line():
    s = wcs.load_scenario(SCENARIOS / "paper-noisy.yaml",
                          overrides={"power_budget": 8, "observation": {"state_variance": 0.1},
                                     "plants[0].generate.count": 3, "dynamics": "linearised"})
    assert s.power_budget == 8.0 and s.m == 3 and s.state_observation_variance == 0.1
    assert s.dynamics == "linearised"
    assert s.overrides == ["power_budget=8", 'observation={"state_variance": 0.1}', "plants[0].generate.count=3",
                           "dynamics=linearised"]
    same = wcs.load_scenario(SCENARIOS / "paper-noisy.yaml", overrides=["power_budget=8"])
    assert same.power_budget == 8.0
    with pytest.raises(TypeError):
        wcs.load_scenario(SCENARIOS / "paper-noisy.yaml", overrides={"power_budget": object()})


def scalar_reference(alpha, ts=0.1, q=1.0, r=0.1):
    """Exact ZOH of dx/dt = alpha x + u and the scalar discrete LQR gain in closed form (the
    non-negative root of b^2 P^2 + (r - a^2 r - q b^2) P - q r = 0)."""
    a = math.exp(alpha * ts)
    b = math.expm1(alpha * ts) / alpha
    c2, c1, c0 = b * b, r - a * a * r - q * b * b, -q * r
    p = (-c1 + math.sqrt(c1 * c1 - 4 * c2 * c0)) / (2 * c2)
    return a, b, a * b * p / (r + b * b * p)


def test_discretise_matches_the_closed_forms(noisy):
    plants = noisy.discretise()
    assert len(plants) == 10
    for i, p in enumerate(plants):
        alpha = 0.5 + 1.5 * i / 9
        a, b, k = scalar_reference(alpha)
        for key in ("Ac", "Bc", "A", "B", "K", "W", "S0", "Q"):
            assert isinstance(p[key], np.ndarray) and p[key].shape == (1, 1) and p[key].dtype == np.float64
        assert p["Ac"][0, 0] == pytest.approx(alpha, rel=1e-12)
        assert p["Bc"][0, 0] == pytest.approx(1.0, rel=1e-12)
        assert p["A"][0, 0] == pytest.approx(a, rel=1e-9)
        assert p["B"][0, 0] == pytest.approx(b, rel=1e-9)
        assert p["K"][0, 0] == pytest.approx(k, rel=1e-7)
        assert p["x_star"].tolist() == [0.0] and p["u_star"].tolist() == [0.0]


def test_discretise_of_a_nonlinear_plant_matches_the_command_line():
    import json
    path = SCENARIOS / "pendulum-nonlinear.yaml"
    mine = wcs.load_scenario(path).discretise()
    cli = json.loads(run_wcs("discretise", path, "--json").stdout)
    cli_plants = cli["plants"] if isinstance(cli, dict) else cli
    assert len(mine) == len(cli_plants)
    for p, c in zip(mine, cli_plants):
        np.testing.assert_array_equal(p["A"], np.array(c["A"], dtype=float).reshape(p["A"].shape))
        np.testing.assert_array_equal(p["K"], np.array(c["K"], dtype=float).reshape(p["K"].shape))
    assert mine[0]["x_star"].shape == (2,)


def test_resolved_yaml_loads_back_to_the_same_scenario(noisy, tmp_path):
    f = tmp_path / "resolved.yaml"
    f.write_text(noisy.resolved_yaml())
    again = wcs.load_scenario(f)
    assert again.hash == noisy.hash
    assert again.resolved_yaml() == noisy.resolved_yaml()


def cli_error(*args):
    r = run_wcs("scenario", "check", *args, check=False)
    assert r.returncode == 2
    return r.stderr.strip().split("error: ", 1)[1]


def test_a_bad_override_raises_input_error_with_the_command_lines_message():
    with pytest.raises(wcs.InputError) as e:
        wcs.load_scenario(SCENARIOS / "paper-noisy.yaml", overrides={"power_budget": -1})
    assert isinstance(e.value, ValueError)
    assert str(e.value) == cli_error(SCENARIOS / "paper-noisy.yaml", "--set", "power_budget=-1")
    assert e.value.override == "power_budget=-1"
    assert e.value.key == "power_budget"
    assert e.value.file is None and e.value.line is None


def test_a_bad_file_raises_input_error_naming_file_line_and_key(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text((SCENARIOS / "paper-noisy.yaml").read_text().replace("power_budget: 3.0", "power_budget: lots"))
    with pytest.raises(wcs.InputError) as e:
        wcs.load_scenario(f)
    assert str(e.value) == cli_error(f)
    assert e.value.file == str(f)
    assert e.value.line == 7
    assert e.value.key == "power_budget"
    with pytest.raises(wcs.InputError) as e:
        wcs.load_scenario(tmp_path / "missing.yaml")
    assert "missing.yaml" in str(e.value)
