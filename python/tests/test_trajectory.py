"""Trajectory: vectorized evaluation against scalar calls and finite differences, retiming and
the file formats round trip."""

import numpy as np
import pytest

import clutterfly

# Evaluation at the same time by the same code: identical up to rounding.
TOL = 1e-12


@pytest.fixture(scope="module")
def plan():
    return clutterfly.plan("forest")


@pytest.fixture(scope="module")
def traj(plan):
    return plan.trajectory


def test_vectorized_matches_scalar(traj):
    rng = np.random.default_rng(1)
    times = rng.uniform(-0.5, traj.duration + 0.5, 200)  # unsorted, some outside (clamped)
    for order in range(4):
        values = traj(times, derivative=order)
        assert values.shape == (200, traj.dim)
        for t, v in zip(times[:20], values[:20]):
            np.testing.assert_allclose(traj(t, derivative=order), v, rtol=0, atol=TOL)
    assert traj(0.3).shape == (traj.dim,)
    np.testing.assert_array_equal(traj.position(times), traj(times)[:, :3])
    assert np.isnan(traj([np.nan])).all()


def test_derivatives_match_finite_differences(traj):
    # Central differences of a degree-5 polynomial with step h: error O(h^2 * third derivative).
    h = 1e-5
    t = np.linspace(0.1, traj.duration - 0.1, 37)
    for order in range(3):
        fd = (traj(t + h, derivative=order) - traj(t - h, derivative=order)) / (2 * h)
        np.testing.assert_allclose(traj(t, derivative=order + 1), fd, atol=1e-5)


def test_structure(traj):
    assert traj.num_pieces == len(traj) == len(traj.durations) == len(traj.control_points)
    assert traj.durations.sum() == pytest.approx(traj.duration, abs=TOL)
    np.testing.assert_allclose(traj.breaks[-1], traj.duration, atol=TOL)
    assert traj.control_points[0].shape == (traj.degree + 1, traj.dim)
    # The default retime: the fastest uniform timing within 1 m/s, found by bisection on the scale
    # to 1e-6 of it (FastestUniformRetime), so the peak is within 1e-6 below the limit, never above.
    assert 1.0 - 1e-6 <= traj.peak_speed <= 1.0 + 1e-9
    assert traj.continuity_error(2) < 1e-9
    assert "pieces of degree" in repr(traj)
    # The monomial form evaluates to the same values.
    j = 2
    c = traj.monomial_coefficients(j)
    tau = 0.3 * traj.durations[j]
    value = sum(c[k] * tau**k for k in range(c.shape[0]))
    np.testing.assert_allclose(value, traj(traj.breaks[j] + tau), atol=1e-12)
    same = clutterfly.Trajectory.from_monomial(list(traj.durations),
                                               [traj.monomial_coefficients(i) for i in range(traj.num_pieces)])
    t = np.linspace(0, traj.duration, 51)
    np.testing.assert_allclose(same(t), traj(t), atol=1e-10)


def test_retime(traj):
    slow = traj.retime(duration=2 * traj.duration)
    assert slow.duration == pytest.approx(2 * traj.duration)
    np.testing.assert_allclose(slow(2 * np.linspace(0, traj.duration, 11)), traj(np.linspace(0, traj.duration, 11)),
                               atol=1e-12)
    assert traj.retime(speed=2.0).peak_speed == pytest.approx(2.0, rel=1e-9)
    with pytest.raises(ValueError):
        traj.retime()
    with pytest.raises(ValueError, match="not both"):
        traj.retime(speed=1, duration=1)


def test_speed_and_duration_arguments_of_plan():
    assert clutterfly.plan("forest", speed=1.5).trajectory.peak_speed == pytest.approx(1.5, rel=1e-9)
    assert clutterfly.plan("forest", duration=3.0).trajectory.duration == pytest.approx(3.0, rel=1e-12)


def test_files_round_trip(traj, plan, tmp_path):
    traj.to_json(tmp_path / "t.json")
    back = clutterfly.Trajectory.read_json(tmp_path / "t.json")
    for a, b in zip(back.control_points, traj.control_points):
        np.testing.assert_array_equal(a, b)
    assert clutterfly.Trajectory.from_json(traj.to_json()).num_pieces == traj.num_pieces
    plan.to_json(tmp_path / "plan.json")
    assert clutterfly.Trajectory.read_json(tmp_path / "plan.json").num_pieces == traj.num_pieces

    traj.to_csv(tmp_path / "t.csv")
    assert (tmp_path / "t.csv").read_text() == traj.to_csv()
    csv = clutterfly.Trajectory.read_csv(tmp_path / "t.csv")
    assert csv.dim == 4 and csv.degree == 7
    t = np.linspace(0, traj.duration, 41)
    # Monomial coefficients in seconds written in shortest round-trip form: close, not exact.
    np.testing.assert_allclose(csv(t)[:, :3], traj(t), atol=1e-9)

    traj.to_poly4d(tmp_path / "t.poly4d")
    p4 = clutterfly.Trajectory.read_poly4d(tmp_path / "t.poly4d")
    assert p4.num_pieces == traj.num_pieces
    # float32 coefficients (the firmware's): about 1e-6 relative.
    np.testing.assert_allclose(p4(t)[:, :3], traj(t), atol=1e-4)
    assert clutterfly.Trajectory.from_poly4d(traj.to_poly4d()).num_pieces == traj.num_pieces


def test_construct_from_control_points():
    # One straight cubic piece from (0,0,0) to (3,0,0) in 1 s: control points equally spaced.
    cps = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], dtype=float)
    t = clutterfly.Trajectory([1.0], [cps])
    np.testing.assert_allclose(t([0.0, 0.5, 1.0]), [[0, 0, 0], [1.5, 0, 0], [3, 0, 0]], atol=TOL)
    np.testing.assert_allclose(t(0.5, derivative=1), [3, 0, 0], atol=TOL)
    assert t.elevated(5).degree == 5 and t.with_yaw().dim == 4


def test_csv_beyond_the_firmware_memory_is_refused(tmp_path):
    # 40 straight pieces: more than the 31 the Crazyflie's trajectory memory holds.
    pieces = [np.array([[k, 0, 0], [k + 1 / 3, 0, 0], [k + 2 / 3, 0, 0], [k + 1, 0, 0]], dtype=float)
              for k in range(40)]
    t = clutterfly.Trajectory([1.0] * 40, pieces)
    with pytest.raises(ValueError, match="at most 31"):
        t.to_csv(tmp_path / "t.csv")
    assert not (tmp_path / "t.csv").exists()
    text = t.to_csv(tmp_path / "t.csv", beyond_memory=True)
    assert text is None and len((tmp_path / "t.csv").read_text().splitlines()) == 41  # header + rows
    short = clutterfly.Trajectory([1.0] * 31, pieces[:31])
    assert len(short.to_csv().splitlines()) == 32
