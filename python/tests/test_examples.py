"""examples/python runs as documented (docs/python.md): the trajectory plot, and a short run of the
PyTorch training loop where PyTorch is installed (CI installs it; the full run's figures are in
docs/python.md)."""

import json
import os
import subprocess
import sys

import pytest

from conftest import SCENARIOS, SOURCE_DIR

EXAMPLES = SOURCE_DIR / "examples" / "python"


def run(script, *args, cwd):
    env = dict(os.environ)
    return subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)], capture_output=True, text=True,
                          check=True, cwd=cwd, env=env)


def test_plot_trajectory_writes_a_png(tmp_path):
    pytest.importorskip("matplotlib")
    out = run("plot_trajectory.py", SCENARIOS / "heterogeneous-mix.yaml", "--policy", "myopic-optimal", "--out",
              tmp_path / "t.png", cwd=tmp_path)
    data = (tmp_path / "t.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert "6 plants, 60 steps" in out.stdout


def test_the_pytorch_example_trains_and_evaluates(tmp_path):
    pytest.importorskip("torch")
    run("reinforce_torch.py", "--iterations", 3, "--envs", 64, "--test-episodes", 200, "--out", tmp_path, cwd=tmp_path)
    r = json.loads((tmp_path / "result.json").read_text())
    assert [p["policy"] for p in r["policies"]] == ["torch", "equal", "control-aware", "myopic-optimal"]
    lo, hi = r["ratio_interval"]
    assert lo < r["ratio_to_control_aware"] < hi
    assert r["iterations"] == 3 and "paper-noisy" in r["scenario"]
