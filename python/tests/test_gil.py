"""Long calls release the GIL: another Python thread makes progress while a plan runs."""

import threading

import clutterfly


def test_second_thread_runs_while_planning():
    counter = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            counter[0] += 1

    seen = []

    def progress(event):
        # Called with the GIL held, between stretches of planning without it.
        seen.append((event["stage"], counter[0]))

    worker = threading.Thread(target=count)
    worker.start()
    try:
        r = clutterfly.plan("strings", progress=progress, threads=1)
    finally:
        stop.set()
        worker.join()
    assert r.certified
    stages = [s for s, _ in seen]
    assert "regions" in stages and "assignment" in stages
    # Between the first progress call (growing regions) and the last (the branch-and-bound) the
    # planner ran for a while in C++; the counting thread ran meanwhile only if the GIL was free.
    assert seen[-1][1] > seen[0][1]


def test_progress_exception_is_raised_after_the_plan():
    def progress(event):
        raise KeyError("stop")

    try:
        clutterfly.plan("forest", progress=progress)
    except KeyError as e:
        assert "stop" in str(e)
    else:
        raise AssertionError("the callback's exception was swallowed")


def test_grow_regions_progress():
    calls = []
    regions = clutterfly.grow_regions("forest", progress=lambda n, coverage, connected: calls.append(n))
    assert calls and calls[-1] == len(regions)
