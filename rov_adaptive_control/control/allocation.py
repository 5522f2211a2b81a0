"""Thrust allocation: the thruster forces f (n,) that give a commanded wrench tau (6,), within
the thrusters' limits, ROS-free.

Method (docs/thrusters.md, 'Allocation'):
1. f0 = P tau, the weighted pseudo-inverse: the f of least W-norm (f^T W f, W = diag(weights))
   among those with the least wrench error |tau - T f| (T f = tau whenever T can give tau).
   Every other f with the same wrench is f0 + N z, N (n, k) a basis of T's null space
   (k = n - rank T: 2 for the BlueROV2 Heavy), W-orthogonal to f0, so the W-norm is
   |f0|_W^2 + |z|^2 (N is scaled to make it so).
2. Within the limits f_min <= f0 + N z <= f_max the least-norm z is found exactly: the
   optimum of this small convex QP lies on a face of the polytope cut out by at most k active
   limits, so every choice of <= k thrusters at one of their limits is solved in closed form
   (z = A^T (A A^T)^-1 b), the feasible candidates kept and the least-norm one taken. A
   wrench the thrusters can give is given exactly (to rounding), whatever the pseudo-inverse
   alone would have asked of a saturated thruster.
3. A wrench beyond the thrusters is scaled, keeping its direction: the largest s in [0, 1]
   for which s tau can be given (a linear program in (z, s), solved at its vertices, k + 1
   limits active), then step 2 for s tau. With k = 0 this is the uniform scaling of f0.
Failed thrusters (force held at zero) are left out: the rest share the wrench, and a wrench
the remaining ones cannot give is scaled or, outside their range, least-squares.
"""
import itertools
import math
from typing import NamedTuple

import numpy as np

from rov_adaptive_control.compilation import kernel
from rov_adaptive_control.model.thrusters import ThrusterSet, applied_over_sample

# Relative tolerance of a limit in the candidates' check (their forces are then clipped, so
# no limit is ever exceeded) and of the rank of T.
LIMIT_TOLERANCE = 1e-9
RANK_TOLERANCE = 1e-10


class Allocation(NamedTuple):
    """f (n,) thruster forces, N (0 for a failed thruster); wrench (6,) = T f, N and N m;
    scale s in [0, 1]: wrench = s tau where tau is in T's range (1: given as asked);
    residual (6,) = tau - wrench."""
    f: np.ndarray
    wrench: np.ndarray
    scale: float
    residual: np.ndarray


class ThrusterAllocator:
    """Allocates wrenches to `thrusters` (model/thrusters.ThrusterSet).

    weights : (n,) > 0, the cost of each thruster's force in f^T W f (default 1 each).
    failed : names of thrusters whose force is held at zero (set_failed changes them).
    """

    def __init__(self, thrusters: ThrusterSet, weights=None, failed=()):
        self.thrusters = thrusters
        self.T = thrusters.configuration_matrix()
        self.f_min, self.f_max = thrusters.f_min_N, thrusters.f_max_N
        n = thrusters.count
        self.weights = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
        if self.weights.shape != (n,) or not np.all(np.isfinite(self.weights)) \
                or np.any(self.weights <= 0.0):
            raise ValueError(f"allocation weights must be {n} finite numbers > 0, got "
                             f"{weights!r}")
        self.failed = ()
        self.set_failed(failed)

    def set_failed(self, names) -> None:
        """Hold the force of the thrusters `names` at zero from the next allocation on."""
        names = tuple(names)
        unknown = [name for name in names if name not in self.thrusters.names]
        if unknown:
            raise ValueError(f"unknown thrusters {unknown}: the thrusters are "
                             f"{list(self.thrusters.names)}")
        self.failed = tuple(sorted(set(names), key=self.thrusters.names.index))
        self._active = np.array([name not in self.failed for name in self.thrusters.names])
        self._prepare()

    def _prepare(self) -> None:
        """P, N and the closed forms of every face, for the working thrusters."""
        T = self.T[:, self._active]
        scale = 1.0 / np.sqrt(self.weights[self._active])
        lb, ub = self.f_min[self._active], self.f_max[self._active]
        self._lb, self._ub = lb, ub
        self._tol = LIMIT_TOLERANCE * max(1.0, float(np.max(np.abs(np.concatenate([lb, ub])),
                                                            initial=0.0)))
        self._all_active = bool(np.all(self._active))
        n = T.shape[1]
        if n == 0:
            self._P, self._N = np.zeros((0, 6)), np.zeros((0, 0))
            return
        U, sigma, Vt = np.linalg.svd(T * scale, full_matrices=True)
        rank = int(np.sum(sigma > RANK_TOLERANCE * sigma[0])) if sigma.size else 0
        # P = W^-1/2 pinv(T W^-1/2); N = W^-1/2 V_0 (T N = 0, N^T W N = I, N^T W P = 0)
        self._P = (scale[:, None] * Vt[:rank].T) @ (U[:, :rank].T / sigma[:rank, None])
        self._N = scale[:, None] * Vt[rank:].T
        k = n - rank
        # The faces of <= k limits, by size j: thrusters I (j,) with M (k, j), z = M b the
        # least-norm z of N_I z = b; held padded to k columns (face_size says how many are
        # used) in the order of size, then of itertools.combinations. The vertices' thruster
        # sets: (c, k + 1).
        faces_I, faces_M, sizes = [], [], []
        for j in range(1, k + 1):
            I = np.array(list(itertools.combinations(range(n), j)), dtype=np.int64)
            A = self._N[I.reshape(-1, j)]                           # (c, j, k)
            gram = A @ np.swapaxes(A, 1, 2)
            keep = np.abs(np.linalg.det(gram)) > RANK_TOLERANCE * np.maximum(
                1.0, np.max(np.abs(gram), axis=(1, 2)))             # independent limits only
            if np.any(keep):
                M = np.swapaxes(A[keep], 1, 2) @ np.linalg.inv(gram[keep])   # (c, k, j)
                faces_I.append(np.pad(I.reshape(-1, j)[keep], ((0, 0), (0, k - j))))
                faces_M.append(np.pad(M, ((0, 0), (0, 0), (0, k - j))))
                sizes.append(np.full(int(np.sum(keep)), j, dtype=np.int64))
        self._face_I = np.concatenate(faces_I) if faces_I else np.zeros((0, k), np.int64)
        self._face_M = np.concatenate(faces_M) if faces_M else np.zeros((0, k, k))
        self._face_size = np.concatenate(sizes) if sizes else np.zeros(0, np.int64)
        self._vertex_sets = np.array(list(itertools.combinations(range(n), k + 1)),
                                     dtype=np.int64).reshape(-1, k + 1)

    def allocate(self, tau) -> Allocation:
        """The forces for tau (6,), N and N m (module docstring); ValueError unless tau is
        6 finite numbers."""
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (6,) or not np.isfinite(tau).all():
            raise ValueError(f"tau must be 6 finite numbers, got {tau!r}")
        if self._P.shape[0] == 0:
            return Allocation(np.zeros(self.thrusters.count), np.zeros(6), 0.0, tau.copy())
        f, scale = allocate_within(self._P @ tau, self._N, self._lb, self._ub, self._tol,
                                   self._face_I, self._face_M, self._face_size,
                                   self._vertex_sets)
        if not self._all_active:
            f_active, f = f, np.zeros(self.thrusters.count)
            f[self._active] = f_active
        wrench = self.T @ f
        return Allocation(f, wrench, float(scale), tau - wrench)


def allocate_within(f0, N, lb, ub, tol, face_I, face_M, face_size, vertex_sets):
    """(f (n,), s): steps 2-4 of the module docstring for f0 = P tau (n,), the null space
    basis N (n, k), the limits lb, ub (n,) and their tolerance tol (N); the faces face_I
    (F, k), face_M (F, k, k), face_size (F,) and the vertex sets (V, k + 1) of
    ThrusterAllocator._prepare. f is clipped to the limits."""
    f = least_norm(f0, N, lb, ub, tol, face_I, face_M, face_size)
    scale = 1.0
    if f.shape[0] == 0:
        scale, vertex = largest_scale(f0, N, lb, ub, tol, vertex_sets)
        f = least_norm(scale * f0, N, lb, ub, tol, face_I, face_M, face_size)
        if f.shape[0] == 0:         # rounding put the scaled wrench on the boundary
            f = vertex
    return np.minimum(np.maximum(f, lb), ub), scale


def _within(f, lb, ub, tol) -> bool:
    for i in range(f.shape[0]):
        if f[i] < lb[i] - tol or f[i] > ub[i] + tol:
            return False
    return True


def least_norm(f0, N, lb, ub, tol, face_I, face_M, face_size):
    """The least-norm f0 + N z within the limits (n,), or an empty array when there is none:
    every face (thrusters I at one of their limits each, z = M b, b the limits' distance
    from f0), the first of least |z| among the feasible ones (in face order, choices in
    itertools.product order, lower limit first)."""
    n, k = N.shape
    if _within(f0, lb, ub, tol):
        return f0.copy()             # z = 0, the least norm of all
    best = np.empty(0)
    best_cost = np.inf
    b = np.empty(k)
    z = np.empty(k)
    f = np.empty(n)
    for c in range(face_I.shape[0]):
        j = face_size[c]
        for m in range(1 << j):
            for a in range(j):
                i = face_I[c, a]
                upper = (m >> (j - 1 - a)) & 1
                b[a] = (ub[i] if upper else lb[i]) - f0[i]
            cost = 0.0
            for r in range(k):
                total = 0.0
                for a in range(j):
                    total += face_M[c, r, a] * b[a]
                z[r] = total
                cost += total * total
            if cost >= best_cost:
                continue
            for i in range(n):
                total = f0[i]
                for r in range(k):
                    total += N[i, r] * z[r]
                f[i] = total
            if _within(f, lb, ub, tol):
                best, best_cost = f.copy(), cost
    return best


def _solve_in_place(A, x) -> float:
    """Gaussian elimination with partial pivoting of the square A (m, m), overwritten, on the
    right-hand sides x (m, r), overwritten with the solutions; returns det A (0 when a pivot
    is exactly zero: x is then not solved)."""
    m = A.shape[0]
    det = 1.0
    for col in range(m):
        pivot = col
        for row in range(col + 1, m):
            if abs(A[row, col]) > abs(A[pivot, col]):
                pivot = row
        if A[pivot, col] == 0.0:
            return 0.0
        if pivot != col:
            det = -det
            for q in range(m):
                A[col, q], A[pivot, q] = A[pivot, q], A[col, q]
            for q in range(x.shape[1]):
                x[col, q], x[pivot, q] = x[pivot, q], x[col, q]
        det *= A[col, col]
        for row in range(col + 1, m):
            factor = A[row, col] / A[col, col]
            if factor != 0.0:
                for q in range(col, m):
                    A[row, q] -= factor * A[col, q]
                for q in range(x.shape[1]):
                    x[row, q] -= factor * x[col, q]
    for col in range(m - 1, -1, -1):
        for q in range(x.shape[1]):
            total = x[col, q]
            for p in range(col + 1, m):
                total -= A[col, p] * x[p, q]
            x[col, q] = total / A[col, col]
    return det


def largest_scale(f0, N, lb, ub, tol, vertex_sets):
    """(s, f): the largest s in [0, 1] with some f = s f0 + N z within the limits (the LP's
    best vertex, k + 1 limits active: the first of largest s in vertex-set order), and that
    f (n,); (0, 0) at worst."""
    n, k = N.shape
    m = k + 1
    A = np.empty((m, m))
    x = np.empty((m, 1 << m))
    f = np.empty(n)
    best_s, best = -np.inf, np.zeros(n)
    for c in range(vertex_sets.shape[0]):
        largest = 1.0
        for a in range(m):
            i = vertex_sets[c, a]
            for r in range(k):
                A[a, r] = N[i, r]
                largest = max(largest, abs(N[i, r]))
            A[a, k] = f0[i]
            largest = max(largest, abs(f0[i]))
            for choice in range(1 << m):
                x[a, choice] = ub[i] if (choice >> (m - 1 - a)) & 1 else lb[i]
        det = _solve_in_place(A, x)
        if not abs(det) > RANK_TOLERANCE * largest ** m:
            continue
        for choice in range(1 << m):
            s = x[k, choice]
            if s < -tol or s > 1.0 + tol or not s > best_s:
                continue
            for i in range(n):
                total = s * f0[i]
                for r in range(k):
                    total += N[i, r] * x[r, choice]
                f[i] = total
            if _within(f, lb, ub, tol):
                best_s, best = s, f.copy()
    if best_s == -np.inf:
        return 0.0, np.zeros(n)
    return min(best_s, 1.0), best


_within = kernel(_within, inline=True)
least_norm = kernel(least_norm)
_solve_in_place = kernel(_solve_in_place)
largest_scale = kernel(largest_scale)
allocate_within = kernel(allocate_within)


class FailureDetector:
    """Finds a thruster that gives no force although commanded, from the residual between
    the wrench the plant applied over a sample and the one the commands predict.

    Each sample, observe(f_command, applied_wrench) runs the thrusters' first-order lag on
    the commands (model/thrusters.applied_over_sample, as the plant does), predicts the applied
    wrench T mean(f) and takes the residual r = applied - T mean(f). A thruster j whose force
    is zero explains it as r = -T_j mean(f_j); when |r| exceeds the threshold and one
    working thruster explains it (|r + T_j mean(f_j)| <= explained |r|) for confirm_samples
    samples in a row, that thruster is declared failed: observe returns its name, and from
    then on its predicted force is zero (the allocation should leave it out: set_failed).

    threshold : |r| above threshold_abs + threshold_rel |T mean(f)| (N and N m together).
    """

    def __init__(self, thrusters: ThrusterSet, h_s: float, threshold_abs: float = 1e-6,
                 threshold_rel: float = 1e-6, explained: float = 0.1, confirm_samples: int = 3):
        self.thrusters, self.h_s = thrusters, float(h_s)
        self.T = thrusters.configuration_matrix()
        self._time_constants_s = thrusters.time_constants_s
        self._f_min, self._f_max = thrusters.f_min_N, thrusters.f_max_N
        self.threshold_abs, self.threshold_rel = threshold_abs, threshold_rel
        self.explained, self.confirm_samples = explained, confirm_samples
        self.f = np.zeros(thrusters.count)          # predicted forces at t_n, N
        self.failed = np.zeros(thrusters.count, dtype=bool)
        self._suspect, self._count = None, 0
        self.last_residual = np.zeros(6)

    def observe(self, f_command, applied_wrench):
        """The name of a thruster found failed at this sample, else None (docstring)."""
        predicted, mean, self.f = applied_over_sample(
            np.asarray(f_command, dtype=float), self.f, self._f_min, self._f_max, self.failed,
            self._time_constants_s, self.h_s, self.T)
        r = np.asarray(applied_wrench, dtype=float) - predicted
        self.last_residual = r
        size = math.sqrt(float(r @ r))
        suspect = None
        if size > self.threshold_abs + self.threshold_rel * math.sqrt(float(predicted @ predicted)):
            misses = np.linalg.norm(r[:, None] + self.T * mean, axis=0)
            misses[self.failed] = np.inf
            j = int(np.argmin(misses))
            if misses[j] <= self.explained * size:
                suspect = j
        self._count = self._count + 1 if suspect is not None and suspect == self._suspect else \
            (1 if suspect is not None else 0)
        self._suspect = suspect
        if suspect is not None and self._count >= self.confirm_samples:
            self.failed[suspect] = True
            self.f[suspect] = 0.0
            self._suspect, self._count = None, 0
            return self.thrusters.names[suspect]
        return None


class AllocationLoop:
    """The controller's side of a vehicle with thrusters, sample by sample: allocate the
    wrench of sample n (command), then take the wrench the plant applied over it (applied):
    the failure detector compares the two, and a thruster found failed is left out of the
    allocation from the next sample on. Used by the offline loop (sim/closed_loop.py), the
    adaptive_controller node (allocation in its process) and the thruster_allocator node.

    failed : names of thrusters known to have failed (set_known_failed changes them).
    """

    def __init__(self, thrusters: ThrusterSet, h_s: float, failed=()):
        self.allocator = ThrusterAllocator(thrusters)
        self.detector = FailureDetector(thrusters, h_s)
        self.h_s = float(h_s)
        self.known_failed = ()
        self.found = []                 # (name, t_s) of the failures found, when found
        self.saturated = 0              # samples whose wrench was beyond the thrusters
        self._commands = {}             # n -> f commanded for sample n (the last few)
        self.set_known_failed(failed)

    def set_known_failed(self, names) -> None:
        """Thrusters told failed (ValueError naming an unknown one); those found stay out."""
        self.allocator.set_failed(tuple(names) + tuple(name for name, _ in self.found))
        self.known_failed = tuple(names)

    def command(self, n: int, tau) -> Allocation:
        """The allocation of sample n's wrench tau (6,)."""
        allocation = self.allocator.allocate(tau)
        self.saturated += allocation.scale < 1.0
        self._commands[n] = allocation.f
        for old in [k for k in self._commands if k < n - 10]:
            del self._commands[old]
        return allocation

    def applied(self, n: int, wrench):
        """The plant's applied wrench over sample n: the name of a thruster found failed
        from the residual (now left out), else None; None too for a sample not commanded."""
        f = self._commands.get(n)
        if f is None:
            return None
        failed = self.detector.observe(f, wrench)
        if failed is not None:
            self.found.append((failed, n * self.h_s))
            self.allocator.set_failed(self.allocator.failed + (failed,))
        return failed
