"""Flatness, simulation, maximum speed and the report, through Python."""

import numpy as np
import pytest

import clutterfly


@pytest.fixture(scope="module")
def traj():
    return clutterfly.plan("forest").trajectory


def test_flat_states_hover_ends(traj):
    t = np.linspace(0, traj.duration, 25)
    s = clutterfly.flat_states(traj, t)
    assert s["position"].shape == (25, 3) and s["squared_speeds"].shape == (25, 4) and s["thrust"].shape == (25,)
    np.testing.assert_allclose(s["position"], traj(t), atol=1e-12)
    # At rest at both ends: thrust is the weight, level attitude.
    assert s["thrust"][0] == pytest.approx(s["thrust"][-1], rel=1e-9)
    np.testing.assert_allclose(s["rpy"][0, :2], 0, atol=1e-9)
    assert (s["squared_speeds"] > 0).all()


def test_simulate_ideal(traj):
    out = clutterfly.simulate(traj, environment="forest", ideal=True, log_rate_hz=50)
    assert out["diverged"] == 0 and out["collisions"] == 0
    run = out["runs"][0]
    n = len(run["time"])
    assert run["position"].shape == (n, 3) and run["squared_speed"].shape == (n, 4)
    assert out["worst_max_error"] < 0.05
    assert run["metrics"]["samples"] > 0


def test_max_speed_small(traj):
    out = clutterfly.max_speed(traj, runs=1, ideal=True, tolerance=0.25, threads=1)
    assert out["status"] in ("found", "lower_bound_reached", "evaluation_limit")
    assert out["peak_speed"] > 0 and out["candidates"]


def test_report(tmp_path):
    try:
        clutterfly.report_assets()
    except RuntimeError as e:
        pytest.skip(str(e))
    r = clutterfly.plan("forest")
    clutterfly.write_report(tmp_path / "r.html", r)
    assert (tmp_path / "r.html").stat().st_size > 100000
