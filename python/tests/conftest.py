"""Shared fixtures: the CLI built beside the module, the source tree, tiny environments."""

import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("CLUTTERFLY_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))

TINY_YAML = """\
vehicle_radius: 0.05
bounds: {min: [0, 0, 0], max: [1, 1, 1]}
start: [0.1, 0.5, 0.5]
goal: [0.9, 0.5, 0.5]
obstacles:
  - {name: block, type: box, center: [0.5, 0.5, 0.5], size: [0.2, 0.2, 1.2]}
"""

# A wall across the whole bounds: no route (the CLI's exit code 3).
WALL_YAML = TINY_YAML.replace("block, type: box, center: [0.5, 0.5, 0.5], size: [0.2, 0.2, 1.2]",
                              "wall, type: box, center: [0.5, 0.5, 0.5], size: [0.1, 1.4, 1.4]")


@pytest.fixture(scope="session")
def cli():
    """Runs the `clutterfly` binary (CLUTTERFLY_CLI, set by ctest); returns the CompletedProcess."""
    path = os.environ.get("CLUTTERFLY_CLI")
    if not path or not os.path.exists(path):
        pytest.skip("CLUTTERFLY_CLI is not set to the built clutterfly binary")

    def run(*args, cwd=None):
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        return subprocess.run([path, *map(str, args)], cwd=cwd, capture_output=True, text=True, env=env)

    return run


@pytest.fixture
def tiny_yaml(tmp_path):
    p = tmp_path / "tiny.yaml"
    p.write_text(TINY_YAML)
    return p


@pytest.fixture
def wall_yaml(tmp_path):
    p = tmp_path / "wall.yaml"
    p.write_text(WALL_YAML)
    return p
