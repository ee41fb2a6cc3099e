"""Timing for the Python benchmarks of this folder (imported by them; run them as scripts)."""

import statistics
import time


def median_time(fn, repeat):
    """Median wall time in seconds of `repeat` calls of fn()."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)
