"""Matrix-vector products, dot products and quadratic forms of the law kernels.

Each sum runs in index order, starting from zero: numba's sum and numpy's sum over an axis of
six entries both add that way (numpy switches to pairwise summation only from eight entries
on). The compiled and the Python run of a kernel therefore give the same bits, where BLAS
(numpy's and numba's `@`) may add in another order or fuse multiply and add. Vectors are
(6,), matrices (6, 6); the functions are kernels (rov_adaptive_control.compilation).
"""
from rov_adaptive_control.compilation import kernel


def matvec(A, x):
    """A x (6,): row i is sum_j A[i, j] x[j]."""
    return (A * x).sum(axis=1)


def matvec_transposed(A, x):
    """A^T x (6,): entry j is sum_i A[i, j] x[i]."""
    return (A.T * x).sum(axis=1)


def dot(x, y):
    """x^T y, a float."""
    return (x * y).sum()


def quadratic_form(x, A, y):
    """x^T A y, a float, summed as (A^T x)^T y."""
    return dot(matvec_transposed(A, x), y)


matvec = kernel(matvec)
matvec_transposed = kernel(matvec_transposed)
dot = kernel(dot)
quadratic_form = kernel(quadratic_form)
