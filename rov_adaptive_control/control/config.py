"""Which law, with which gains: the controller's configuration, and the law built from it."""
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.control.gains import DAAC_BLOCKS, DAC_BLOCKS, make_gains
from rov_adaptive_control.control.laws import AdaptiveLaw, make_law
from rov_adaptive_control.control.robust import NO_ROBUST, RobustAdaptation
from rov_adaptive_control.model.vehicle import PAPER_M_LOWER


@dataclass(frozen=True)
class ControllerConfig:
    """Which law, with which gains. None means the case study's choice scaled to h:
    K_p = I/h, K_v = M_lower/h (6-vectors or 6x6); gamma is a scalar, 15/16 scalars or
    a (n_blocks, 6, 6) array. robust : projection / leakage / dead zone of the estimate
    update (control/robust.py); the default is off, the paper's law. These defaults are also
    the adaptive_controller node's (rov_adaptive_control.parameters.controller)."""
    design: str = "DAC"
    K_p: object = None
    K_v: object = None
    M_lower: tuple = PAPER_M_LOWER
    gamma: object = 1.0
    tau2_rule: str = "paper"
    enforce_sampling_conditions: bool = True
    robust: RobustAdaptation = NO_ROBUST

    def build(self, h_s: float, U0=None) -> AdaptiveLaw:
        """The law for sampling period h_s; raises ValueError on invalid gains or an
        unknown design (make_law names the designs)."""
        M_lower = np.asarray(self.M_lower, dtype=float)
        K_p = np.full(6, 1.0 / h_s) if self.K_p is None else self.K_p
        K_v = (M_lower if M_lower.ndim == 2 else np.diag(M_lower)) / h_s \
            if self.K_v is None else self.K_v
        n_blocks = DAC_BLOCKS if self.design == "DAC" else DAAC_BLOCKS
        gains = make_gains(h_s, K_p, K_v, M_lower, self.gamma, n_blocks, self.tau2_rule)
        options = dict(enforce_sampling_conditions=self.enforce_sampling_conditions) \
            if self.design == "DAC" else {}
        return make_law(self.design, gains, U0=U0, robust=self.robust, **options)
