"""clutterfly.max_speed() against `clutterfly maxspeed` on the same trajectory file: the same
limits search (candidates, limits found, durations) and the same uniform retime; bad arguments."""

import json

import numpy as np
import pytest

import clutterfly

# The same library call on the same file: durations agree to rounding, nothing more.
TOL = 1e-9

SEARCH = dict(runs=1, ideal=True, tolerance=0.1, threads=1)
FLAGS = ["--runs", "1", "--ideal", "--tolerance", "0.1", "--threads", "1"]

# Candidate limits as the CLI's JSON names them, in the order of the Python array's columns.
LIMIT_KEYS = ["max_speed_m_s", "max_acceleration_m_s2", "min_thrust_m_s2", "max_thrust_m_s2",
              "max_tilt_rad", "max_jerk_m_s3", "max_body_rate_rad_s"]


@pytest.fixture(scope="module")
def forest_json(tmp_path_factory):
    path = tmp_path_factory.mktemp("maxspeed") / "forest.json"
    clutterfly.plan("forest").to_json(path)
    return path


def limits_row(d):
    return [np.inf if d[k] is None else d[k] for k in LIMIT_KEYS]


@pytest.mark.parametrize("extra", [{}, {"max_body_rate": 6.0}])
def test_max_speed_matches_cli(cli, forest_json, extra):
    flags = FLAGS + [x for k, v in extra.items() for x in ("--" + k.replace("_", "-"), str(v))]
    run = cli("maxspeed", forest_json, "--json", "--quiet", *flags)
    assert run.returncode == 0, run.stderr
    theirs = json.loads(run.stdout)
    ours = clutterfly.max_speed(str(forest_json), **SEARCH, **extra)

    # The uniform retime.
    assert ours["status"] == theirs["status"]
    assert ours["duration"] == pytest.approx(theirs["duration_s"], abs=TOL)
    assert [c["duration"] for c in ours["candidates"]] == pytest.approx(
        [c["duration_s"] for c in theirs["candidates"]], abs=TOL)
    # The limits search: every candidate, the limits found and their duration.
    ls, tls = ours["limits_search"], theirs["limits_search"]
    assert ls["run"] and tls["run"]
    assert ls["found"] == tls["found"] is True
    c, tc = ls["candidates"], tls["candidates"]
    assert len(c["scale"]) == len(tc)
    np.testing.assert_allclose(c["scale"], [x["scale"] for x in tc], rtol=0, atol=TOL)
    np.testing.assert_allclose(c["duration"], [x["duration_s"] for x in tc], rtol=0, atol=TOL)
    np.testing.assert_array_equal(c["passed"], [x["passed"] for x in tc])
    np.testing.assert_array_equal(c["certified"], [x["certified"] for x in tc])
    assert c["reason"] == [x["reason"] for x in tc]
    assert c["limits"].shape == (len(tc), 7)
    for i, x in enumerate(tc):  # each candidate's flights, as the CLI lists them
        if x["passed"]:
            assert c["min_clearance"][i] > 0
        np.testing.assert_allclose(c["worst_max_error"][i], x["worst_max_error_m"], rtol=0, atol=TOL)
        np.testing.assert_allclose(c["mean_rms_error"][i], x["mean_rms_error_m"], rtol=0, atol=TOL)
    np.testing.assert_allclose(c["top_body_rate"],
                               [np.inf if x["top_body_rate_rad_s"] is None else x["top_body_rate_rad_s"] for x in tc],
                               rtol=0, atol=TOL)
    assert ls["scale"] == pytest.approx(tls["scale"], abs=TOL)
    assert ls["duration"] == pytest.approx(tls["duration_s"], abs=TOL)
    found = ls["limits"]
    np.testing.assert_allclose(
        [np.inf if found[k] is None else found[k] for k in
         ["max_speed", "max_acceleration", "min_thrust", "max_thrust", "max_tilt", "max_jerk", "max_body_rate"]],
        limits_row(tls["limits"]), rtol=0, atol=TOL)
    assert ls["time_saved"] == pytest.approx(tls["time_saved_s"], abs=TOL)
    assert ours["best"] == theirs["best"]
    # The chosen plan: the limits search's, of that duration.
    assert ours["trajectory"].duration == pytest.approx(
        ls["duration"] if ours["best"] == "limits" else ours["duration"], abs=TOL)


def test_plan_result_is_the_same_input(forest_json):
    r = clutterfly.plan("forest")
    a = clutterfly.max_speed(r, **SEARCH)
    b = clutterfly.max_speed(str(forest_json), **SEARCH)
    assert a["limits_search"]["duration"] == pytest.approx(b["limits_search"]["duration"], abs=TOL)
    np.testing.assert_allclose(a["limits_search"]["candidates"]["duration"],
                               b["limits_search"]["candidates"]["duration"], rtol=0, atol=TOL)


def test_trajectory_alone_runs_the_uniform_search(forest_json):
    traj = clutterfly.Trajectory.read_json(str(forest_json))
    out = clutterfly.max_speed(traj, **SEARCH)
    assert not out["limits_search"]["run"]
    assert "no regions" in out["limits_search"]["why_not"]
    assert out["best"] == "uniform" and out["trajectory"].duration == pytest.approx(out["duration"])
    uniform = clutterfly.max_speed(str(forest_json), search="uniform", **SEARCH)
    assert uniform["duration"] == out["duration"]
    assert len(uniform["limits_search"]["candidates"]["scale"]) == 0


@pytest.mark.parametrize("kwargs,name", [
    (dict(max_jerk=float("nan")), "max_jerk"),
    (dict(max_body_rate=0.0), "max_body_rate"),
    (dict(max_speed=-1.0), "max_speed"),
    (dict(max_tilt="steep"), "max_tilt"),
    (dict(search="fastest"), "search"),
    (dict(controller="lqr"), "controller"),
    (dict(runs=0), "runs"),
    (dict(thrust_margin=0.49), "hover"),
])
def test_bad_arguments_name_themselves(forest_json, kwargs, name):
    with pytest.raises(ValueError, match=name):
        clutterfly.max_speed(str(forest_json), **kwargs)


def test_bad_plan_argument(tmp_path):
    with pytest.raises(ValueError, match="plan"):
        clutterfly.max_speed(42)
    with pytest.raises(ValueError, match="plan"):
        clutterfly.max_speed(str(tmp_path / "t.csv"))
