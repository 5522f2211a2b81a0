"""The finiteness check of the per-sample paths, as a kernel.

`np.isfinite(v).all()` costs about 2 us on a (6,) vector, most of it in ndarray.all's
Python-level wrapper; the plant checks its wrench and its integrated state at every sample,
where that was a tenth of an offline sample. Compiled (rov_adaptive_control.compilation) the
loop below costs about the call alone; without numba it runs as Python.
"""
import math

from rov_adaptive_control.compilation import kernel


def all_finite(v) -> bool:
    """True when every entry of the 1-D float array v is finite (no NaN, no +-inf)."""
    for i in range(v.shape[0]):
        if not math.isfinite(v[i]):
            return False
    return True


all_finite = kernel(all_finite)
