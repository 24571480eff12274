"""Timing helpers of the benchmarks (ftcbook.book.benchmarking), on a clock we control."""

import gc

import pytest

from ftcbook.book import benchmarking


class Clock:
    """``perf_counter`` replaced by a clock that each call of a timed function advances."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


class Progress:
    def __init__(self):
        self.n = 0

    def update(self):
        self.n += 1


@pytest.mark.parametrize("gc_on", [True, False])
def test_best_times_take_the_shortest_round_and_restore_the_collector(monkeypatch, gc_on):
    """Each function's best time is the minimum over the rounds of its own duration (end minus
    start on the clock), one progress step per round, and the collector's state comes back."""
    clock = Clock()
    monkeypatch.setattr(benchmarking.time, "perf_counter", clock)
    durations = {"a": iter([9.0, 3.0, 2.0, 5.0]), "b": iter([9.0, 0.25, 0.75, 0.5])}
    seen_gc = []

    def timed(key):
        def fn():
            seen_gc.append(gc.isenabled())
            clock.now += next(durations[key])
        return fn

    progress = Progress()
    was = gc.isenabled()
    (gc.enable if gc_on else gc.disable)()
    try:
        best = benchmarking.best_times({"a": timed("a"), "b": timed("b")}, 3, progress)
        after = gc.isenabled()
    finally:
        (gc.enable if was else gc.disable)()
    # the first call of each is the warm-up (9.0), not timed
    assert best == {"a": 2.0, "b": 0.25}
    assert progress.n == 3
    assert seen_gc == [gc_on, gc_on] + [False] * 6      # off while timing
    assert after is gc_on


def test_machine_info_names_the_machine():
    import os
    import platform

    info = benchmarking.machine_info()
    assert info["cpu_count"] == os.cpu_count() and info["machine"] == platform.machine()
