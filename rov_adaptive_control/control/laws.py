"""The two adaptive control laws behind one interface.

DAC (Design I): the direct discrete-time speed-gradient law, paper eqs. (19)-(47), in
control/dac.py. DAAC (Design II): the digitalised analog speed-gradient law, paper eqs.
(48)-(52), in control/daac.py. Both as docs/equations.md reads them, on the state that
control/adaptation.py's AdaptiveLaw holds. Each equation is written once, as a kernel that
numba compiles where it is enabled and that runs as Python otherwise.
"""
from rov_adaptive_control.control.adaptation import AdaptiveLaw, StepDiagnostics
from rov_adaptive_control.control.daac import DAAC
from rov_adaptive_control.control.dac import DAC, ZERO_CONTRACTION_NORM
from rov_adaptive_control.control.gains import AdaptiveGains

DESIGNS = ("DAC", "DAAC")

__all__ = ["AdaptiveLaw", "DAC", "DAAC", "DESIGNS", "StepDiagnostics",
           "ZERO_CONTRACTION_NORM", "make_law"]


def make_law(design: str, gains: AdaptiveGains, **kwargs) -> AdaptiveLaw:
    """DAC or DAAC by name; kwargs go to its constructor (U0, robust, and DAC's
    enforce_sampling_conditions)."""
    if design == "DAC":
        return DAC(gains, **kwargs)
    if design == "DAAC":
        return DAAC(gains, **kwargs)
    raise ValueError(f"design must be one of {DESIGNS}, got {design!r}")
