"""Wall-clock timing shared by the benchmarks (run as scripts: this folder is on sys.path)."""

import time


def best_time(fn, repeat=3):
    """Best wall time of ``repeat`` calls of ``fn()``, and the last call's result.

    Returns
    -------
    seconds : float
    result : object
        What the last call of ``fn`` returned.
    """
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result
