"""ROV_PROFILE_DIR: a node's spin under cProfile, for finding where a sample's time goes.

With ROV_PROFILE_DIR=DIR in its environment a node (run_node) profiles everything its
executor runs, from the first spin to the end, and writes DIR/<node class>-<pid>.prof at exit
(read with `python -m pstats FILE`, or snakeviz); the run is slower while profiled. Unset
(the default), nothing is imported or wrapped. Set in rov-mission's environment, every node it
starts inherits it; docs/benchmarks.md has what it showed.
"""
import contextlib
import os
from pathlib import Path

PROFILE_VARIABLE = "ROV_PROFILE_DIR"


@contextlib.contextmanager
def profiled(name: str, environ=None):
    """The block under cProfile when environ (os.environ) names a directory in
    PROFILE_VARIABLE, its statistics written there as NAME-PID.prof on the way out
    (exceptions included); else the block as it is."""
    directory = (os.environ if environ is None else environ).get(PROFILE_VARIABLE, "").strip()
    if not directory:
        yield None
        return
    import cProfile
    profiler = cProfile.Profile()
    profiler.enable()
    try:
        yield profiler
    finally:
        profiler.disable()
        Path(directory).mkdir(parents=True, exist_ok=True)
        profiler.dump_stats(str(Path(directory) / f"{name}-{os.getpid()}.prof"))
