"""Bad input raises ValueError (std::invalid_argument) with the library's message."""

import math

import numpy as np
import pytest

import clutterfly


def test_nan_start():
    with pytest.raises(ValueError, match="start"):
        clutterfly.plan("forest", start=[math.nan, 0.5, 0.5])


def test_negative_radius():
    with pytest.raises(ValueError, match="radius"):
        clutterfly.plan("forest", radius=-0.1)
    with pytest.raises(ValueError, match="radius"):
        clutterfly.load_environment("forest", radius=-1)


def test_missing_file(tmp_path):
    with pytest.raises(ValueError, match="does_not_exist.yaml"):
        clutterfly.plan(str(tmp_path / "does_not_exist.yaml"))
    with pytest.raises(ValueError, match="does_not_exist.json"):
        clutterfly.load_regions(tmp_path / "does_not_exist.json")
    with pytest.raises(ValueError, match="no_course"):
        clutterfly.load_environment("no_course")


def test_start_inside_obstacle():
    # pole_1 of forest stands at x = 0.4, y = 0.12.
    with pytest.raises(ValueError, match="pole_1"):
        clutterfly.plan("forest", start=[0.4, 0.12, 0.5])


def test_settings_out_of_range_name_the_argument():
    for kwargs, field in [({"time_limit": -1}, "time_limit"), ({"pieces": -2}, "pieces"),
                          ({"threads": -1}, "threads"), ({"tracking_margin": math.inf}, "tracking_margin"),
                          ({"branching": "best"}, "branching"), ({"mode": "fast"}, "mode")]:
        with pytest.raises(ValueError, match="^" + field + ": "):
            clutterfly.plan("forest", **kwargs)
    with pytest.raises(ValueError, match="not both"):
        clutterfly.plan("forest", speed=1.0, duration=2.0)


def test_shapes_are_checked():
    with pytest.raises(ValueError, match="start: expected 3 numbers"):
        clutterfly.plan("forest", start=[0.1, 0.5])
    with pytest.raises(ValueError, match="via: expected an N x 3"):
        clutterfly.plan("forest", via=[0.1, 0.5, 0.5, 0.2])
    with pytest.raises(ValueError, match="bounds: expected 6 numbers"):
        clutterfly.plan("forest", bounds=[0, 0, 0, 1])
    with pytest.raises(ValueError, match="bounds"):
        clutterfly.plan("forest", bounds=[1, 0, 0, 0, 1, 1])
    with pytest.raises(ValueError, match="expected numbers"):
        clutterfly.plan("forest", start=["a", "b", "c"])
    with pytest.raises(ValueError, match="environment: expected"):
        clutterfly.plan(42)


def test_degenerate_obstacles():
    with pytest.raises(ValueError):
        clutterfly.Obstacle(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="size"):
        clutterfly.box([0, 0, 0], [1, -1, 1])
    with pytest.raises(ValueError):
        clutterfly.environment_from_arrays(boxes=[[0, 0, 0, 1, 1]])


def test_bad_trajectory_input(tmp_path):
    with pytest.raises(ValueError, match="duration"):
        clutterfly.Trajectory([-1.0], [np.zeros((4, 3))])
    with pytest.raises(ValueError):
        clutterfly.Trajectory([1.0, 1.0], [np.zeros((4, 3))])
    (tmp_path / "bad.csv").write_text("header\n1,2,3\n")
    with pytest.raises(ValueError, match="bad.csv"):
        clutterfly.Trajectory.read_csv(tmp_path / "bad.csv")
    t = clutterfly.Trajectory([1.0], [np.eye(4, 3)])
    with pytest.raises(ValueError, match="derivative"):
        t([0.5], derivative=-1)
    with pytest.raises(ValueError, match="speed"):
        t.retime(speed=-1)


def test_unwritable_path_is_os_error(tmp_path):
    t = clutterfly.Trajectory([1.0], [np.eye(4, 3)])
    with pytest.raises(OSError):
        t.to_csv(tmp_path / "no_such_dir" / "t.csv")
