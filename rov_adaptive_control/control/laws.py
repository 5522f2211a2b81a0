"""The two adaptive control laws behind one interface.

DAC (Design I): the direct discrete-time speed-gradient law, paper eqs. (19)-(47).
DAAC (Design II): the digitalised analog speed-gradient law, paper eqs. (48)-(52).
Both read as ../shared/notes/paper-reading.md fixes them. Each step runs in one call of
compiled_laws' numba kernel when it is enabled, else on the numpy path below; both give the
same numbers to rounding.
"""
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.control import compiled_laws
from rov_adaptive_control.control.gains import DAAC_BLOCKS, DAC_BLOCKS, AdaptiveGains
from rov_adaptive_control.model.kinematics import MIN_COS_THETA, gimbal_lock_error
from rov_adaptive_control.control.robust import NO_ROBUST
from rov_adaptive_control.model.regressor import MASKS, N_BLOCKS, phi, phi_gradient, regressor_vectors
from rov_adaptive_control.control.tracking import tracking_errors

DESIGNS = ("DAC", "DAAC")
ONES = np.ones(6)
# Below this norm I - h M_lower^-1 K_v is taken as exactly zero (the note, 'Round-off').
ZERO_CONTRACTION_NORM = 1e-12


@dataclass(frozen=True, eq=False)
class StepDiagnostics:
    """What one control step computed, for diagnostics and logs.

    eta_err, nu_err, tau : (6,). Q : the design's cost at t_n. delta_Q_pred : the change of
    Q to t_(n+1) predicted with M_lower for M and exact cancellation. tau2_branch : "root"
    (eq. (32)), "real_part" (eq. (46) when (32) has no real root), "vertex" (eq. (46) by
    rule) or "none" (DAAC). U_norms : (n_blocks,) Frobenius norms of the masked U_i.
    adapted : whether the estimates were updated at this sample.
    """
    t_s: float
    eta_err: np.ndarray
    nu_err: np.ndarray
    tau: np.ndarray
    Q: float
    delta_Q_pred: float
    tau2_branch: str
    U_norms: np.ndarray
    adapted: bool


def _masks(n_blocks: int) -> np.ndarray:
    """The known structure (n_blocks, 6, 6): MASKS, then all ones; a writable copy, which is
    what the kernels take."""
    return np.concatenate([MASKS, np.ones((n_blocks - N_BLOCKS, 6, 6))])


class AdaptiveLaw(ABC):
    """Common state of both designs: the gains, the estimates U (n_blocks, 6, 6), reset."""

    design = ""
    n_blocks = 0

    def __init__(self, gains: AdaptiveGains, U0=None, robust=None):
        self._masks = _masks(self.n_blocks)
        if compiled_laws.ENABLED:
            compiled_laws.warm_up()  # so that the first sample does not load or compile it
        # Robust modifications of the update (robust_adaptation.py); off = the paper's law.
        self.robust = NO_ROBUST if robust is None else robust
        self.robust.validate(gains.h_s)
        self.set_gains(gains)
        self._U0 = None if U0 is None else np.array(U0, dtype=float)
        if self._U0 is not None and self._U0.shape != (self.n_blocks, 6, 6):
            raise ValueError(f"U0 must have shape ({self.n_blocks}, 6, 6), got {self._U0.shape}")
        self.last = None
        self.reset()

    def initial_estimates(self) -> np.ndarray:
        """U_i(0) = 0 (the note, 'Initial estimates')."""
        return np.zeros((self.n_blocks, 6, 6))

    def set_gains(self, gains: AdaptiveGains) -> None:
        """Take new gains from the next step on; the estimates are kept."""
        gains.validate()
        if gains.n_blocks != self.n_blocks:
            raise ValueError(f"{self.design} needs Gamma for {self.n_blocks} blocks, "
                             f"got {gains.n_blocks}")
        self.gains = gains
        self._M_lower_inv = np.linalg.inv(gains.M_lower)
        # Gamma_i = alpha_i I (every grid and study here) makes Gamma_i G = alpha_i G: one
        # broadcast product instead of a batched 6x6 matmul per sample, same numbers.
        alphas = gains.Gamma[:, 0, 0]
        scalar = np.array_equal(gains.Gamma, alphas[:, None, None] * np.eye(6))
        self._gamma_scalars = alphas[:, None, None].copy() if scalar else None
        # The kernels' copies: writable (a read-only array is another numba type).
        self._Gamma = np.array(gains.Gamma)
        self._alphas = alphas.copy()

    def reset(self) -> None:
        """Restart from U0 (default: initial_estimates for the current gains), no history."""
        self.U = self.initial_estimates() if self._U0 is None else self._U0.copy()
        self._U_initial = self.U.copy()
        self._previous = None
        self.last = None

    def forget_history(self) -> None:
        """Drop nu_m,n-1 and tau_(n-1) (e.g. after a gap in the samples): DAC's next step
        then does not adapt, as at n = 0, instead of a p_bar taken across the gap."""
        self._previous = None

    def set_applied_tau(self, applied_tau) -> None:
        """The wrench actually applied over [t_n, t_(n+1)] (e.g. after saturation): DAC
        uses it as tau_(n-1) of p_bar at the next step. Without a call it is the law's tau_n."""
        if self._previous is not None:
            self._previous = (self._previous[0], np.array(applied_tau, dtype=float))

    @property
    def U_norms(self) -> np.ndarray:
        masked = (self.U * self._masks).reshape(self.n_blocks, -1)
        return np.sqrt(np.einsum("ki,ki->k", masked, masked))

    def _adapt(self, gradient: np.ndarray, scale: float, nu_err=None) -> None:
        """U_i <- U_i - scale Gamma_i gradient_i, kept on the known structure; then the
        robust modifications, if any (nu_err : nu~_n (6,) for the dead zone)."""
        U_before = self.U.copy() if self.robust.active else None
        if self._gamma_scalars is None:
            step = np.einsum("kij,kjl->kil", self.gains.Gamma, gradient)
        else:
            step = self._gamma_scalars * gradient
        self.U -= scale * step
        self.U *= self._masks
        if U_before is not None:
            self.U = self.robust.apply(U_before, self.U, self._U_initial, self._masks, nu_err,
                                       self.gains.h_s)

    def _kernel_inputs(self, eta_m, nu_m, ref_n, ref_n1):
        """The kernels' inputs (6, 6): rows eta_m, nu_m, eta_r,n, eta_r_dot,n, eta_r,n+1,
        eta_r_dot,n+1, as one new writable float64 array (the references' arrays are
        read-only, another numba type). None for the numpy path: compiled_laws disabled (read
        at each step), or an input or U of another shape, type or layout than the kernels
        take, which the numpy path refuses (or broadcasts) as it always has, where a kernel
        would read out of bounds, fail inside numba or compile another version mid-run."""
        U = self.U
        if not (compiled_laws.ENABLED and type(U) is np.ndarray and U.dtype == np.float64
                and U.shape == self._masks.shape and U.flags.c_contiguous
                and U.flags.writeable):
            return None
        try:
            inputs = np.array((eta_m, nu_m, ref_n.eta_r, ref_n.eta_r_dot, ref_n1.eta_r,
                               ref_n1.eta_r_dot), dtype=float)
        except (TypeError, ValueError):
            return None
        return inputs if inputs.shape == (6, 6) else None

    def _kernel_update_target(self, adapted: bool) -> np.ndarray:
        """Where a kernel writes U_(n+1): U itself, or a scratch array when the robust
        modifications follow the paper's update (they need U_n as well)."""
        return np.empty_like(self.U) if adapted and self.robust.active else self.U

    def _after_kernel_update(self, U_next, nu_err, U_norms) -> np.ndarray:
        """The robust modifications after a kernel's raw update into a scratch U_next, as
        _adapt applies them; returns the U_norms of the final U."""
        if U_next is self.U:
            return U_norms
        self.U = self.robust.apply(self.U, U_next, self._U_initial, self._masks, nu_err,
                                   self.gains.h_s)
        return self.U_norms

    def _errors_and_regressor(self, eta_m, nu_m, ref_n, ref_n1) -> tuple:
        """The sample's tracking errors (19)-(20) and regressor vectors, both designs' input."""
        eta_m = np.asarray(eta_m, dtype=float)
        nu_m = np.asarray(nu_m, dtype=float)
        err = tracking_errors(eta_m, nu_m, ref_n, ref_n1, self.gains.K_p, self.gains.h_s)
        return eta_m, nu_m, err, regressor_vectors(eta_m, nu_m)

    @abstractmethod
    def step(self, t_s: float, eta_m, nu_m, ref_n, ref_n1) -> np.ndarray:
        """tau_n (6,) N and N m, body frame FRD, then the estimates' update to n+1.

        eta_m : (6,) measured NED pose; nu_m : (6,) measured body velocity (FRD).
        ref_n, ref_n1 : references at t_n and t_(n+1) with eta_r, eta_r_dot (6,) each.
        """


class DAC(AdaptiveLaw):
    """Design I, paper eqs. (19)-(47) as corrected by the note."""

    design = "DAC"
    n_blocks = DAC_BLOCKS

    def __init__(self, gains: AdaptiveGains, U0=None, enforce_sampling_conditions: bool = True,
                 robust=None):
        self.enforce_sampling_conditions = enforce_sampling_conditions
        super().__init__(gains, U0, robust)

    def set_gains(self, gains: AdaptiveGains) -> None:
        if self.enforce_sampling_conditions:
            gains.validate_sampling_conditions()
        super().set_gains(gains)
        contraction = np.eye(6) - gains.h_s * self._M_lower_inv @ gains.K_v
        if np.linalg.norm(contraction) < ZERO_CONTRACTION_NORM:
            contraction = np.zeros((6, 6))
        self._velocity_contraction = contraction  # I - h M_lower^-1 K_v
        self._pose_contraction = np.eye(6) - gains.h_s * gains.K_p  # I - h K_p
        # Per-gains constants of step(), computed once rather than per sample.
        h = gains.h_s
        self._M_lower_over_h = gains.M_lower / h
        self._h_M_lower_inv = h * self._M_lower_inv
        self._gradient_of_e = 2.0 * h * self._M_lower_inv  # d|e|^2/dphi = 2h M_lower^-1 e
        self._b_bar_map = 2.0 * h * contraction  # b_bar = 2h (I - h M_lower^-1 K_v) nu~
        A_p = self._pose_contraction
        self._eta_decay = A_p.T @ A_p - np.eye(6)
        self._nu_decay = contraction.T @ contraction - np.eye(6)
        # The kernel's stack, rows in compiled_laws' order.
        self._constants = np.stack([
            gains.K_p, gains.K_v, gains.M_lower, contraction, A_p, self._M_lower_over_h,
            self._h_M_lower_inv, self._gradient_of_e, self._b_bar_map, self._eta_decay,
            self._nu_decay])

    def tau2_bar(self, b_bar: np.ndarray, c_bar: float) -> tuple:
        """(tau2_bar (6,), branch): eq. (32) with the minimum-norm root, else eq. (46).

        The note: sign = +1 when o^T b_bar >= 0, else -1; rule "vertex" always takes (46).
        """
        h2 = self.gains.h_s ** 2
        vertex = -b_bar / (2.0 * h2)
        if self.gains.tau2_rule == "vertex":
            return vertex, "vertex"
        discriminant = float(b_bar @ b_bar) - 4.0 * h2 * c_bar
        if discriminant < 0.0:
            return vertex, "real_part"
        sign = 1.0 if float(ONES @ b_bar) >= 0.0 else -1.0
        return vertex + sign * np.sqrt(discriminant / 6.0) / (2.0 * h2) * ONES, "root"

    def prediction_error(self, U, x, nu_err, tau2, p_bar, r_hat=None) -> np.ndarray:
        """e (6,): the predicted nu~_(n+1) with M_lower for M (the note, (33)-(34)).

        r_hat : -phi(U, x) (6,) when the caller has it already.
        """
        if r_hat is None:
            r_hat = -phi(U, x)
        return (self._velocity_contraction @ nu_err
                + self._h_M_lower_inv @ (tau2 + p_bar - r_hat))

    def step(self, t_s, eta_m, nu_m, ref_n, ref_n1):
        inputs = self._kernel_inputs(eta_m, nu_m, ref_n, ref_n1)
        history = self._previous
        if inputs is None or (history is not None and history[1].shape != (6,)):
            return self._step_numpy(t_s, eta_m, nu_m, ref_n, ref_n1)
        adapted = history is not None  # no nu_m,-1 and tau_-1 at n = 0
        nu_prev, tau_prev = history if adapted else (inputs[1], inputs[1])  # unread then
        tau, eta_err, nu_err, nu_kept = np.empty(6), np.empty(6), np.empty(6), np.empty(6)
        U_norms, scalars = np.empty(self.n_blocks), np.empty(3)
        U_next = self._kernel_update_target(adapted)
        code = compiled_laws.dac_step(
            inputs, self.gains.h_s, self.gains.tau2_rule == "vertex", self._constants,
            self._Gamma, self._alphas, self._gamma_scalars is not None, self._masks,
            MIN_COS_THETA, self.U, U_next, adapted, nu_prev, tau_prev, tau, eta_err, nu_err,
            U_norms, nu_kept, scalars)
        if code < 0:
            raise gimbal_lock_error(float(scalars[compiled_laws.THETA]))
        U_norms = self._after_kernel_update(U_next, nu_err, U_norms)
        self._previous = (nu_kept, tau.copy())
        Q, delta_Q, _ = scalars.tolist()
        self.last = StepDiagnostics(t_s, eta_err, nu_err, tau, Q, delta_Q,
                                    compiled_laws.BRANCHES[code], U_norms, adapted)
        return tau

    def _step_numpy(self, t_s, eta_m, nu_m, ref_n, ref_n1):
        """step on numpy alone: without numba, and for inputs the kernel does not take."""
        g = self.gains
        h = g.h_s
        eta_m, nu_m, err, x = self._errors_and_regressor(eta_m, nu_m, ref_n, ref_n1)
        r_hat = -phi(self.U, x)  # eq. (24)
        tau1 = -g.K_v @ err.nu_err - self._M_lower_over_h @ (err.v_ref - err.v_ref_next) - r_hat
        b_bar = self._b_bar_map @ err.nu_err  # eq. (30)
        c_bar = float(2.0 * err.a @ self._pose_contraction @ err.eta_err + err.a @ err.a)
        tau2_bar, branch = self.tau2_bar(b_bar, c_bar)
        tau2 = g.M_lower @ tau2_bar  # eq. (31)
        tau = tau1 + tau2  # eq. (22)

        adapted = self._previous is not None  # no nu_m,-1 and tau_-1 at n = 0
        if adapted:
            nu_prev, tau_prev = self._previous
            p_bar = g.M_lower @ (nu_m - nu_prev) / h - tau_prev  # Sec. III-C, with tau_(n-1)
            e = self.prediction_error(self.U, x, err.nu_err, tau2, p_bar, r_hat)
            self._adapt(phi_gradient(self._gradient_of_e @ e, x), 1.0, err.nu_err)  # (33)-(34)
        self._previous = (nu_m.copy(), tau.copy())

        delta_Q = (h * h * tau2_bar @ tau2_bar + b_bar @ tau2_bar + c_bar
                   + err.eta_err @ self._eta_decay @ err.eta_err
                   + err.nu_err @ self._nu_decay @ err.nu_err)  # eq. (25)
        Q = float(err.eta_err @ err.eta_err + err.nu_err @ err.nu_err)  # eq. (17)
        self.last = StepDiagnostics(t_s, err.eta_err, err.nu_err, tau, Q, float(delta_Q),
                                    branch, self.U_norms, adapted)
        return tau


class DAAC(AdaptiveLaw):
    """Design II, paper eqs. (48)-(52) as corrected by the note. U[15] is U_16 (estimates M)."""

    design = "DAAC"
    n_blocks = DAAC_BLOCKS

    def initial_estimates(self) -> np.ndarray:
        """U_i(0) = 0 and U_16(0) = M_lower (the note)."""
        U = np.zeros((self.n_blocks, 6, 6))
        U[N_BLOCKS] = self.gains.M_lower
        return U

    def set_gains(self, gains: AdaptiveGains) -> None:
        super().set_gains(gains)
        # The kernel's stack, rows in compiled_laws' order.
        self._constants = np.stack([gains.K_p, gains.K_v, gains.M_lower])

    def speed_gradient(self, x, d, nu_err) -> np.ndarray:
        """dQ'/dU_i (16, 6, 6): nu~ x_i^T (masked) and nu~ d^T for U_16 (the note, (50)/(52))."""
        out = np.empty((self.n_blocks, 6, 6))
        out[:N_BLOCKS] = phi_gradient(nu_err, x)
        out[N_BLOCKS] = np.outer(nu_err, d)
        return out

    def step(self, t_s, eta_m, nu_m, ref_n, ref_n1):
        inputs = self._kernel_inputs(eta_m, nu_m, ref_n, ref_n1)
        if inputs is None:
            return self._step_numpy(t_s, eta_m, nu_m, ref_n, ref_n1)
        tau, eta_err, nu_err = np.empty(6), np.empty(6), np.empty(6)
        U_norms, scalars = np.empty(self.n_blocks), np.empty(3)
        U_next = self._kernel_update_target(True)
        code = compiled_laws.daac_step(
            inputs, self.gains.h_s, self._constants, self._Gamma, self._alphas,
            self._gamma_scalars is not None, self._masks, MIN_COS_THETA, self.U, U_next, tau,
            eta_err, nu_err, U_norms, scalars)
        if code < 0:
            raise gimbal_lock_error(float(scalars[compiled_laws.THETA]))
        U_norms = self._after_kernel_update(U_next, nu_err, U_norms)
        Q, delta_Q, _ = scalars.tolist()
        self.last = StepDiagnostics(t_s, eta_err, nu_err, tau, Q, delta_Q, "none", U_norms,
                                    True)
        return tau

    def _step_numpy(self, t_s, eta_m, nu_m, ref_n, ref_n1):
        """step on numpy alone: without numba, and for inputs the kernel does not take."""
        g = self.gains
        h = g.h_s
        _, _, err, x = self._errors_and_regressor(eta_m, nu_m, ref_n, ref_n1)
        d = (err.v_ref_next - err.v_ref) / h  # eq. (51), sign as the note fixes it
        tau = (phi(self.U[:N_BLOCKS], x) + self.U[N_BLOCKS] @ d - g.K_v @ err.nu_err
               - err.J_n.T @ err.eta_err)  # eq. (48)
        self._adapt(self.speed_gradient(x, d, err.nu_err), h, err.nu_err)  # eq. (52)

        Q = 0.5 * float(err.eta_err @ err.eta_err + err.nu_err @ g.M_lower @ err.nu_err)
        delta_Q = -h * float(err.eta_err @ g.K_p @ err.eta_err + err.nu_err @ g.K_v @ err.nu_err)
        self.last = StepDiagnostics(t_s, err.eta_err, err.nu_err, tau, Q, delta_Q, "none",
                                    self.U_norms, True)
        return tau


def make_law(design: str, gains: AdaptiveGains, **kwargs) -> AdaptiveLaw:
    """DAC or DAAC by name."""
    if design == "DAC":
        return DAC(gains, **kwargs)
    if design == "DAAC":
        return DAAC(gains, **kwargs)
    raise ValueError(f"design must be one of {DESIGNS}, got {design!r}")
