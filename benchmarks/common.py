"""Helpers for benchmarks: timing loops and writing results to results/benchmarks/<name>.json."""

import os
import platform
import time
from pathlib import Path

from contactkit.common.files import write_json_atomic


def time_per_call(fn, repeat: int, warmup: int = 3, clock=time.perf_counter) -> float:
    """Mean seconds per call of `fn()` over `repeat` calls after `warmup` calls, by `clock`
    (wall time; `time.process_time` gives this process's CPU time, less sensitive to a loaded
    machine)."""
    for _ in range(warmup):
        fn()
    started = clock()
    for _ in range(repeat):
        fn()
    return (clock() - started) / repeat


def report(name: str, figures: dict) -> None:
    """Prints the figures and writes them with the machine's description."""
    figures = dict(
        figures, machine={"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version()}
    )
    for key, value in figures.items():
        if key != "machine":
            print(f"  {key}: {value:.4g}" if isinstance(value, float) else f"  {key}: {value}")
    out = Path(os.environ.get("CONTACTKIT_BENCH_OUT", "results/benchmarks")) / f"{name}.json"
    write_json_atomic(out, figures)
    print(f"  -> {out}")
