"""Optional compilation of the numeric kernels with numba.

numba is an optional extra ('fast'). A kernel is an ordinary Python function written in the
subset of numpy that numba compiles; `kernel(function)` returns its compiled version when
numba is enabled and the function itself otherwise, so the same source runs either way.
numba is disabled when it is not installed, when ROV_NO_NUMBA=1, or when NUMBA_DISABLE_JIT=1
(numba's own switch: then numba.njit would return the Python function anyway).

Kernels are compiled with cache=True (the nodes, the simulator and a sweep's workers load the
machine code instead of compiling it; the cache directory is keyed on the kernels' sources,
see cache_dir) and error_model="numpy" (a division by zero gives inf
or NaN as numpy does, instead of raising inside the kernel).
"""
import hashlib
import os
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
# The layers whose modules hold kernels: a kernel compiled in one file may inline kernels of
# the others.
KERNEL_SOURCES = ("compilation.py", "products.py", "finite.py", "model", "control", "sim")


def kernel_sources_digest() -> str:
    """A short hash of every Python source under KERNEL_SOURCES.

    numba's cache checks only the modification time of the file that defines a kernel, not
    of the files whose kernels it calls: after an edit of fossen.py, a cached rk4_sample of
    integrators.py would still run the old right-hand side. Keying the cache directory on
    the sources of all kernels makes any edit start from a fresh cache.
    """
    digest = hashlib.sha256()
    for entry in KERNEL_SOURCES:
        path = PACKAGE_DIR / entry
        files = sorted(path.rglob("*.py")) if path.is_dir() else [path]
        for source in files:
            digest.update(str(source.relative_to(PACKAGE_DIR)).encode())
            digest.update(source.read_bytes())
    return digest.hexdigest()[:16]


def cache_dir() -> Path:
    """The cache directory the package gives numba:
    $XDG_CACHE_HOME (default ~/.cache)/rov_adaptive_control/numba-<kernel_sources_digest>.

    At import this module sets NUMBA_CACHE_DIR to it, unless the user has set NUMBA_CACHE_DIR
    (numba then caches there, with only its own timestamp check) or ROV_NO_NUMBA=1.
    """
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "rov_adaptive_control" / f"numba-{kernel_sources_digest()}"


try:
    if os.environ.get("ROV_NO_NUMBA") == "1":
        raise ImportError("ROV_NO_NUMBA=1")
    if not os.environ.get("NUMBA_CACHE_DIR"):
        os.environ["NUMBA_CACHE_DIR"] = str(cache_dir())
    import numba
except ImportError:
    numba = None

ENABLED = numba is not None and os.environ.get("NUMBA_DISABLE_JIT", "0") in ("", "0")


def kernel(function, inline: bool = False):
    """function compiled by numba.njit (cache, numpy error model) when ENABLED, else itself.
    inline: numba inlines the function into its compiled callers (inline="always")."""
    if not ENABLED:
        return function
    return numba.njit(cache=True, error_model="numpy",
                      inline="always" if inline else "never")(function)
