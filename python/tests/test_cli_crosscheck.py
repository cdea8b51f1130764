"""Python against the CLI on the same inputs: the same trajectory (to 1e-12), the same files
byte for byte, the same statuses for the same exit codes."""

import json

import numpy as np
import pytest

import clutterfly
from conftest import SOURCE_DIR

# The same arithmetic on the same inputs: any difference would be a different computation.
TOL = 1e-12

URDF_ARGS = dict(start=[0.1, 0.5, 0.5], goal=[1.5, 0.5, 0.5], via=[[0.85, 0.45, 0.6]],
                 bounds=[0, 0, 0, 1.6, 1.0, 1.0], radius=0.05)


def cli_flags(kwargs):
    out = []
    for key, value in kwargs.items():
        flag = "--" + key.replace("_", "-")
        if value is True:  # a flag without a value (--time-allocation)
            out += [flag]
        elif key == "via":
            for v in value:
                out += [flag, ",".join(map(str, v))]
        elif isinstance(value, (list, tuple)):
            out += [flag, ",".join(map(str, value))]
        else:
            out += [flag, str(value)]
    return out


def assert_same_trajectory(a, b):
    assert a.num_pieces == b.num_pieces and a.degree == b.degree and a.dim == b.dim
    np.testing.assert_allclose(a.durations, b.durations, rtol=0, atol=TOL)
    for p, q in zip(a.control_points, b.control_points):
        np.testing.assert_allclose(p, q, rtol=0, atol=TOL)
    t = np.linspace(0, a.duration, 101)
    np.testing.assert_allclose(a(t), b(t), rtol=0, atol=TOL)


@pytest.mark.parametrize("spec,kwargs", [
    ("forest", {}),
    ("strings", {"speed": 1.5}),
    ("walls", {"duration": 4.0, "pieces": 9}),
    ("forest", {"time_allocation": True}),
    ("forest", {"max_body_rate": 6.0, "time_allocation": True}),
    ("strings", {"max_jerk": 60.0}),
    ("strings", {"time_allocation": True, "time_allocation_split": True}),
    (str(SOURCE_DIR / "data/courses/forest.urdf"), URDF_ARGS),
    (str(SOURCE_DIR / "data/courses/forest.urdf"), dict(URDF_ARGS, tracking_margin=0.0, mode="paper")),
])
def test_plan_matches_cli(cli, tmp_path, spec, kwargs):
    cli_out = tmp_path / "cli.json"
    cli_csv = tmp_path / "cli.csv"
    cli_poly = tmp_path / "cli.poly4d"
    run = cli("plan", spec, "--quiet", "--json", "--out", cli_out, "--csv", cli_csv, "--poly4d", cli_poly,
              *cli_flags(kwargs))
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout)

    r = clutterfly.plan(spec, **kwargs)
    assert r.certified and r.status in ("optimal", "feasible")
    assert summary["status"] == "certified"
    assert summary["planner"]["status"] == r.status
    assert summary["regions"] == len(r.regions)

    # The exact shape of the issue: the CSV has the CLI's bytes.
    r.trajectory.to_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == cli_csv.read_bytes()
    assert r.trajectory.to_poly4d() == cli_poly.read_bytes()
    assert_same_trajectory(r.trajectory, clutterfly.Trajectory.read_json(cli_out))

    # The trajectory file: the same record but for the wall-clock times.
    ours, theirs = json.loads(r.to_json()), json.loads(cli_out.read_text())
    for record in (ours, theirs):
        for key in list(record["planner"]):
            if key.startswith("time_"):
                del record["planner"][key]
        record.pop("generator", None)
    assert ours == theirs
    assert summary["pieces"] == r.trajectory.num_pieces
    assert summary["duration_s"] == pytest.approx(r.trajectory.duration, abs=TOL)
    assert summary["certificate"]["pieces_checked"] == r.certificate.pieces_checked
    assert summary["certificate"]["faces_checked"] == r.certificate.faces_checked


def test_issue_shape(cli, tmp_path):
    """r = clutterfly.plan("field.urdf", start=..., goal=..., via=..., bounds=..., radius=0.05)."""
    urdf = str(SOURCE_DIR / "data/courses/forest.urdf")
    r = clutterfly.plan(urdf, start=[0.1, 0.5, 0.5], goal=[1.5, 0.5, 0.5], via=[[0.85, 0.45, 0.6]],
                        bounds=[0, 0, 0, 1.6, 1.0, 1.0], radius=0.05)
    assert r.status in ("optimal", "feasible")
    assert r.certificate.certified and r.certificate
    r.trajectory.to_csv(tmp_path / "t.csv")
    run = cli("plan", urdf, "--start", "0.1,0.5,0.5", "--goal", "1.5,0.5,0.5", "--via", "0.85,0.45,0.6",
              "--bounds", "0,0,0,1.6,1.0,1.0", "--radius", "0.05", "--csv", tmp_path / "cli.csv", "--quiet")
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "t.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    times = np.linspace(0.0, r.trajectory.duration, 50)
    p = r.trajectory(times)
    assert p.shape == (50, 3)
    np.testing.assert_allclose(p[0], [0.1, 0.5, 0.5], atol=1e-9)
    np.testing.assert_allclose(p[-1], [1.5, 0.5, 0.5], atol=1e-9)


def test_regions_match_cli(cli, tmp_path):
    run = cli("regions", "forest", "--quiet", "-o", tmp_path / "cli.json")
    assert run.returncode == 0, run.stderr
    regions = clutterfly.grow_regions("forest")
    assert regions.to_json() == (tmp_path / "cli.json").read_text()
    # Planning with those regions, given as a file or as the object, is the CLI's --regions.
    a = clutterfly.plan("forest", regions=str(tmp_path / "cli.json"))
    b = clutterfly.plan("forest", regions=regions)
    run = cli("plan", "forest", "--quiet", "--regions", tmp_path / "cli.json", "--csv", tmp_path / "cli.csv")
    assert run.returncode == 0, run.stderr
    assert a.trajectory.to_csv() == b.trajectory.to_csv() == (tmp_path / "cli.csv").read_text()
    assert a.planner["regions_file"] == str(tmp_path / "cli.json")


# Exit codes of docs/cli.md and the statuses and exceptions they correspond to.
FAILURES = [
    (3, "infeasible", clutterfly.InfeasibleError, "wall", {}),
    (4, "time_limit", clutterfly.TimeLimitError, "strings", {"time_limit": 1e-9}),
    (5, "certificate_failed", clutterfly.CertificateError, "strings", {"require_margin": 0.05}),
]


@pytest.mark.parametrize("code,status,error,spec,kwargs", FAILURES)
def test_failure_statuses_match_exit_codes(cli, wall_yaml, tmp_path, code, status, error, spec, kwargs):
    spec = str(wall_yaml) if spec == "wall" else spec
    run = cli("plan", spec, "--quiet", "--csv", tmp_path / "t.csv", *cli_flags(kwargs))
    assert run.returncode == code, run.stderr
    assert not (tmp_path / "t.csv").exists()
    r = clutterfly.plan(spec, **kwargs)
    assert r.status == status and not r.certified and not r
    assert r.trajectory is None
    with pytest.raises(error) as caught:
        r.raise_for_status()
    assert isinstance(caught.value, clutterfly.PlanningError)
    assert caught.value.result is r
    assert str(caught.value).startswith(status + ": ")
    with pytest.raises(error):
        clutterfly.plan(spec, raise_on_failure=True, **kwargs)
    with pytest.raises(ValueError, match="not certified"):
        r.to_json()


@pytest.mark.parametrize("args,kwargs,message", [
    (["--time-limit", "0"], {"time_limit": 0}, "time_limit: expected a positive number of seconds"),
    (["--gap", "-1"], {"gap": -1}, "gap: expected a relative gap >= 0"),
    (["--require-margin", "-0.1"], {"require_margin": -0.1}, "require_margin: expected a distance >= 0 in metres"),
    (["--mode", "fast"], {"mode": "fast"}, None),
    (["--start", "nan,0.5,0.5"], {"start": [float("nan"), 0.5, 0.5]}, None),
    (["--start", "0.4,0.12,0.5"], {"start": [0.4, 0.12, 0.5]}, "inside"),
])
def test_bad_input_is_exit_2_and_value_error(cli, args, kwargs, message):
    run = cli("plan", "forest", "--quiet", *args)
    assert run.returncode == 2
    with pytest.raises(ValueError) as caught:
        clutterfly.plan("forest", **kwargs)
    if message is not None:
        assert message in str(caught.value)
        # The same library message, with the flag's spelling on the command line.
        field, detail = message.split(": ", 1) if ": " in message else ("", message)
        assert (("--" + field.replace("_", "-") + ": ") if field else "") + detail in run.stderr
