"""Optional compilation of the numeric kernels with numba.

numba is an optional extra ('fast'). A kernel is an ordinary Python function written in the
subset of numpy that numba compiles; `kernel(function)` returns its compiled version when
numba is enabled and the function itself otherwise, so the same source runs either way.
numba is disabled when it is not installed, when ROV_NO_NUMBA=1, or when NUMBA_DISABLE_JIT=1
(numba's own switch: then numba.njit would return the Python function anyway).

Kernels are compiled with cache=True (the nodes, the simulator and a sweep's workers load the
machine code instead of compiling it) and error_model="numpy" (a division by zero gives inf
or NaN as numpy does, instead of raising inside the kernel).
"""
import os

try:
    if os.environ.get("ROV_NO_NUMBA") == "1":
        raise ImportError("ROV_NO_NUMBA=1")
    import numba
except ImportError:
    numba = None

ENABLED = numba is not None and os.environ.get("NUMBA_DISABLE_JIT", "0") in ("", "0")


def kernel(function):
    """function compiled by numba.njit (cache, numpy error model) when ENABLED, else itself."""
    if not ENABLED:
        return function
    return numba.njit(cache=True, error_model="numpy")(function)
