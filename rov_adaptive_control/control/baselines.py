"""Non-adaptive baselines behind the adaptive laws' interface (adaptation.AdaptiveLaw).

PID : a per-DOF PID on the pose error expressed in the body frame, with anti-windup.
CT : computed torque with the plant's nominal model (M, C, D, g_F without mass events).

Both expose step(t_s, eta_m, nu_m, ref_n, ref_n1) -> tau, reset(), set_applied_tau(tau)
(taken and not used: neither law has a p_bar), last (StepDiagnostics), design, n_blocks
(0: no estimates) and gains (with K_p, so that simulation.simulate computes
the true nu~ = nu - J^-1(eta) (eta_r_dot - K_p eta~) for them as for DAC and DAAC).
"""
from dataclasses import dataclass, field

import numpy as np

from rov_adaptive_control.control.gains import gain_matrix
from rov_adaptive_control.model.kinematics import J_inv, pose_error
from rov_adaptive_control.control.laws import StepDiagnostics
from rov_adaptive_control.control.tracking import tracking_errors
from rov_adaptive_control.model.fossen import RigidBody
from rov_adaptive_control.model.vehicle import VehicleParams

BASELINE_DESIGNS = ("PID", "CT")
NO_ESTIMATES = np.zeros(0)
NO_ESTIMATES.setflags(write=False)


class _NoPrediction:
    """The applied wrench is taken as the adaptive laws take it (closed_loop, the node) and
    not used: a baseline's tau_n depends only on the sample's measurement and references."""

    def set_applied_tau(self, applied_tau) -> None:
        """applied_tau : (6,) N and N m, the wrench the plant applied over the last sample."""


def _positive(owner: str, name: str, value) -> None:
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ValueError(f"{owner}.{name} must be finite and > 0, got {value!r}")


@dataclass(frozen=True, eq=False)
class PIDGains:
    """Diagonal PID gains at sampling period h_s, on the body-frame pose error e = J^-1 eta~.

    K_P : (6, 6) N/m and N m/rad; K_I : (6, 6) N/(m s) and N m/(rad s); K_D : (6, 6) N s/m
    and N m s/rad; integral_limit : (6,) N and N m, the bound |K_I z| of the integral
    wrench (anti-windup by clamping). K_p = K_D^-1 K_P (1/s) is the kinematic gain for
    which the PD part reads -K_D nu~ with nu~ = nu - J^-1 (eta_r_dot - K_p eta~).
    """
    h_s: float
    K_P: np.ndarray
    K_I: np.ndarray
    K_D: np.ndarray
    integral_limit: np.ndarray

    @property
    def K_p(self) -> np.ndarray:
        return np.linalg.solve(self.K_D, self.K_P)

    def validate(self) -> None:
        _positive("PIDGains", "h_s", self.h_s)
        for name in ("K_P", "K_I", "K_D"):
            _positive("PIDGains", f"{name} diagonal", np.diag(gain_matrix(getattr(self, name),
                                                                          name)))
        _positive("PIDGains", "integral_limit", self.integral_limit)


@dataclass(frozen=True, eq=False)
class CTGains:
    """Computed-torque gains at h_s: K_p (6, 6) 1/s, K_v (6, 6) N s/m and N m s/rad."""
    h_s: float
    K_p: np.ndarray
    K_v: np.ndarray

    def validate(self) -> None:
        _positive("CTGains", "h_s", self.h_s)
        for name in ("K_p", "K_v"):
            if np.linalg.eigvalsh(gain_matrix(getattr(self, name), name)).min() < 0.0:
                raise ValueError(f"CTGains.{name} must be >= 0, got {getattr(self, name)!r}")


class PID(_NoPrediction):
    """tau = -K_P e - K_I z - K_D (nu - J^-1(eta) eta_r_dot), e = J^-1(eta) eta~ (body frame).

    z_(n+1) = z_n + h e_n (forward Euler), then clamped so that |K_I z| <= integral_limit
    per DOF: the integral can hold at most the wrench a payload needs, so it does not
    wind up during the transients of the mass events.
    """

    design = "PID"
    n_blocks = 0

    def __init__(self, gains: PIDGains):
        gains.validate()
        self.gains = gains
        self._z_limit = np.asarray(gains.integral_limit, dtype=float) / np.diag(gains.K_I)
        self.reset()

    def reset(self) -> None:
        self._z = np.zeros(6)
        self.last = None

    def step(self, t_s, eta_m, nu_m, ref_n, ref_n1):
        g = self.gains
        eta_m = np.asarray(eta_m, dtype=float)
        nu_m = np.asarray(nu_m, dtype=float)
        J_inv_n = J_inv(eta_m)
        eta_err = pose_error(eta_m, ref_n.eta_r)
        e_body = J_inv_n @ eta_err
        rate_err = nu_m - J_inv_n @ ref_n.eta_r_dot
        tau = -g.K_P @ e_body - g.K_I @ self._z - g.K_D @ rate_err
        self._z = np.clip(self._z + g.h_s * e_body, -self._z_limit, self._z_limit)
        nu_err = rate_err + J_inv_n @ (g.K_p @ eta_err)
        self.last = StepDiagnostics(t_s, eta_err, nu_err, tau,
                                    float(eta_err @ eta_err + nu_err @ nu_err), float("nan"),
                                    "none", NO_ESTIMATES, False)
        return tau


class ComputedTorque(_NoPrediction):
    """tau = M_n v_ref_dot - K_v nu~ - p_n(eta, nu), p_n = -(C_n nu + D_n nu + g_F,n).

    M_n, C_n, D_n, g_F,n : the nominal vehicle (no mass events), rov_adaptive_control.model.fossen.
    v_ref_dot = (v_ref,n+1 - v_ref,n) / h with the same one-step prediction as DAAC's d,
    eq. (51); v_ref and nu~ as in eqs. (19)-(20).
    """

    design = "CT"
    n_blocks = 0

    def __init__(self, gains: CTGains, body: RigidBody):
        gains.validate()
        self.gains = gains
        self.body = body
        self.reset()

    def reset(self) -> None:
        self.last = None

    def step(self, t_s, eta_m, nu_m, ref_n, ref_n1):
        g = self.gains
        eta_m = np.asarray(eta_m, dtype=float)
        nu_m = np.asarray(nu_m, dtype=float)
        err = tracking_errors(eta_m, nu_m, ref_n, ref_n1, g.K_p, g.h_s)
        v_ref_dot = (err.v_ref_next - err.v_ref) / g.h_s
        tau = self.body.M_diag * v_ref_dot - g.K_v @ err.nu_err - self.body.p(eta_m, nu_m)
        self.last = StepDiagnostics(t_s, err.eta_err, err.nu_err, tau,
                                    float(err.eta_err @ err.eta_err + err.nu_err @ err.nu_err),
                                    float("nan"), "none", NO_ESTIMATES, False)
        return tau


@dataclass(frozen=True)
class BaselineConfig:
    """Which baseline, tuned how; build(h_s) mirrors control/config.py ControllerConfig.build.

    PID : per DOF a critically damped (zeta) second-order loop of natural frequency
    omega_n on the nominal M: K_P = M_n omega^2, K_D = 2 zeta omega M_n, K_I = K_P omega /
    integral_ratio, with omega = min(omega_n, omega_h_max / h) per DOF so that omega h stays small
    for the forward-Euler integral and the ZOH. integral_limit_N : (6,) anti-windup bound.
    CT : K_p = kp_h / h I and K_v = kv_h M_n / h. kp_h = kv_h = 1 (the adaptive laws' scaled
    choice with M_n for M_lower) is deadbeat and, measured, diverges with the case study's
    measurement noise (docs/equations.md §3) at h = 0.05 s; 0.5 is the default.
    """
    design: str = "PID"
    omega_n: tuple = (2.0, 2.0, 2.0, 4.0, 4.0, 4.0)
    zeta: float = 1.0
    integral_ratio: float = 10.0
    omega_h_max: float = 0.2
    integral_limit_N: tuple = (300.0, 300.0, 300.0, 60.0, 60.0, 60.0)
    kp_h: float = 0.5
    kv_h: float = 0.5
    vehicle: VehicleParams = field(default_factory=VehicleParams)

    def validate(self) -> None:
        if self.design not in BASELINE_DESIGNS:
            raise ValueError(f"BaselineConfig.design must be one of {BASELINE_DESIGNS}, "
                             f"got {self.design!r}")
        for name in ("zeta", "integral_ratio", "omega_h_max", "kp_h", "kv_h"):
            _positive("BaselineConfig", name, getattr(self, name))
        for name in ("omega_n", "integral_limit_N"):
            if len(getattr(self, name)) != 6:
                raise ValueError(f"BaselineConfig.{name} must have 6 entries, "
                                 f"got {getattr(self, name)!r}")
            _positive("BaselineConfig", name, getattr(self, name))

    def build(self, h_s: float):
        """The baseline for sampling period h_s; raises ValueError on invalid settings."""
        self.validate()
        _positive("BaselineConfig", "h_s", h_s)
        body = RigidBody.from_params(self.vehicle)
        M_n = body.M_diag
        if self.design == "PID":
            omega = np.minimum(np.asarray(self.omega_n, dtype=float), self.omega_h_max / h_s)
            K_P = M_n * omega ** 2
            return PID(PIDGains(float(h_s), np.diag(K_P), np.diag(K_P * omega / self.integral_ratio),
                                np.diag(2.0 * self.zeta * omega * M_n),
                                np.asarray(self.integral_limit_N, dtype=float)))
        return ComputedTorque(CTGains(float(h_s), np.eye(6) * self.kp_h / h_s,
                                      np.diag(self.kv_h * M_n / h_s)), body)
