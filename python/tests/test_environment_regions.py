"""Environments from files and numpy arrays; regions, their polytopes, ellipsoids and graph."""

import numpy as np
import pytest

import clutterfly
from conftest import SOURCE_DIR


def test_courses_and_loaders():
    names = [n for n, _ in clutterfly.courses()]
    assert names == ["forest", "walls", "poles11", "strings"]
    env = clutterfly.load_environment("forest")
    assert len(env.obstacles) == 7 and env.radius == pytest.approx(0.06)
    np.testing.assert_allclose(env.bounds, [0, 0, 0, 1.6, 1.0, 1.0])
    urdf = clutterfly.load_environment(str(SOURCE_DIR / "data/courses/forest.urdf"), radius=0.05,
                                       start=[0.1, 0.5, 0.5], goal=[1.5, 0.5, 0.5], bounds=[0, 0, 0, 1.6, 1, 1])
    assert len(urdf.obstacles) == 7 and urdf.radius == 0.05
    assert "Environment('forest'" in repr(env)
    o = env.obstacles[0]
    assert o.vertices.shape[1] == 3 and o.A.shape[1] == 3 and o.A.shape[0] == o.b.shape[0]
    # Every vertex satisfies A v <= b.
    assert (o.A @ o.vertices.T <= o.b[:, None] + 1e-9).all()


def test_environment_from_arrays_plans():
    hull = np.array([[0.45, 0.2, 0.0], [0.55, 0.2, 0.0], [0.5, 0.3, 0.0], [0.5, 0.25, 1.0]])
    env = clutterfly.environment_from_arrays(
        hulls=[hull],
        boxes=[[0.5, 0.75, 0.5, 0.1, 0.1, 1.0]],
        cylinders=[[0.8, 0.5, 0.0, 0.8, 0.5, 1.0, 0.03]],
        bounds=[0, 0, 0, 1.2, 1, 1], radius=0.05, start=[0.1, 0.5, 0.5], goal=[1.1, 0.5, 0.5])
    assert [o.name for o in env.obstacles] == ["hull_0", "box_0", "cylinder_0"]
    env.validate()
    inflated = env.inflated()
    assert len(inflated) == 3
    # Face shifting (the paper's) moves every face out by the radius...
    faces = env.inflated(inflation="faces")
    np.testing.assert_allclose(faces[1].b - env.obstacles[1].b, 0.05, atol=1e-12)
    # ...bevel (the default) keeps those planes first and adds 12 edge and 8 corner planes.
    assert len(inflated[1].b) == 26
    np.testing.assert_allclose(inflated[1].b[:6] - env.obstacles[1].b, 0.05, atol=1e-12)
    assert env.clearance([0.5, 0.5, 0.5]) > 0
    r = clutterfly.plan(env)
    assert r.certified
    # The path keeps out of every obstacle inflated by the radius (sampled check).
    p = r.trajectory(np.linspace(0, r.trajectory.duration, 400))
    for o in env.inflated():
        assert not any(o.contains(x) for x in p)


def test_environment_defaults_and_validation():
    env = clutterfly.Environment([clutterfly.box([0.5, 0.5, 0.5], [0.2, 0.2, 0.2])])
    # The loaders' defaults: bounds around the obstacles grown by 0.25 m.
    np.testing.assert_allclose(env.bounds, [0.15, 0.15, 0.15, 0.85, 0.85, 0.85])
    env.validate()
    bad = env.with_mission(start=[0.5, 0.5, 0.5])
    with pytest.raises(ValueError, match="box"):
        bad.validate()


def test_grow_regions_with_extra_seeds():
    env = clutterfly.load_environment("forest")
    base = clutterfly.grow_regions(env, max_regions=10)
    seeded = clutterfly.grow_regions(env, seeds=[[0.55, 0.5, 0.9]], max_regions=10)
    assert [r.seed_kind for r in seeded][:3] == ["start", "goal", "user"]
    np.testing.assert_allclose(seeded[2].seed, [0.55, 0.5, 0.9])
    assert base[0].seed_kind == "start"
    inflated = env.inflated(0.01)
    for region in seeded:
        A, b = region.A, region.b
        assert A.shape == (region.num_faces, 3) and b.shape == (region.num_faces,)
        np.testing.assert_allclose(np.linalg.norm(A, axis=1), 1.0, atol=1e-12)
        assert region.contains(region.seed, 1e-9)
        # The ellipsoid's centre lies in its region.
        assert (A @ region.ellipsoid.d <= b + 1e-9).all()
        assert region.ellipsoid.volume > 0
        # IRIS regions avoid the inflated obstacles: no obstacle vertex deep inside.
        for o in inflated:
            assert not all(region.contains(v, -1e-6) for v in o.vertices)
    with pytest.raises(ValueError):
        clutterfly.grow_regions(env, seeds=[[0.4, 0.12, 0.5]])  # inside pole_1


def test_region_graph_and_json(tmp_path):
    regions = clutterfly.grow_regions("forest")
    n = len(regions)
    for i in range(n):
        for j in regions.neighbors(i):
            assert i in regions.neighbors(j)
    for a, b, point, depth in regions.overlaps:
        assert a < b and depth > 0
        assert regions[a].contains(point, 1e-9) and regions[b].contains(point, 1e-9)
    assert regions.edges.shape == (len(regions.overlaps), 2)
    assert 0 in regions.regions_containing(regions[0].seed)
    regions.to_json(tmp_path / "r.json")
    back = clutterfly.load_regions(tmp_path / "r.json")
    assert len(back) == n and back.to_json() == regions.to_json()
    assert len(clutterfly.RegionSet.from_json(regions.to_json())) == n
    with pytest.raises(IndexError):
        regions[n]
