"""No memory growth over 1000 plans (resident set size from /proc/self/statm)."""

import os

import clutterfly
from conftest import TINY_YAML

PAGE = os.sysconf("SC_PAGE_SIZE")


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * PAGE


def test_rss_stable_over_1000_plans(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY_YAML)
    env = clutterfly.load_environment(str(path))

    def one():
        r = clutterfly.plan(env, max_regions=4, threads=1)
        assert r.certified
        r.trajectory([0.0, 0.5, 1.0])
        r.trajectory.to_csv()

    for _ in range(100):  # warm-up: allocator pools, caches, lazily loaded modules
        one()
    before = rss_bytes()
    for _ in range(900):
        one()
    growth = rss_bytes() - before
    # A leak of one plan's trajectory, regions and record per call (tens of kB) would pass
    # 20 MB over 900 calls; allocator noise stays far below it.
    assert growth < 20 * 1024 * 1024, f"RSS grew by {growth / 1e6:.1f} MB over 900 plans"
