"""Load the numba kernels a process calls before its loop starts.

numba loads a cached kernel (or compiles it, the first time after an edit) at the first call
of its dispatcher, and each Python-level dispatcher loads on its own: a kernel inlined into a
law's step does not load the same kernel called from Python. Unwarmed, a node's first
reference window or first plant sample paid that load (about 0.15 s for the kinematics), in
real time a run of late wrenches at the start. load_kernels calls every kernel family a node
or the mission monitor uses once, on a sample of the paper mission, so that the cost falls
before the loop.
"""
import time

import numpy as np

from rov_adaptive_control import compilation
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.control.safety_limits import SafetyLimits
from rov_adaptive_control.control.supervisor import Supervisor
from rov_adaptive_control.control.tracking import tracking_errors
from rov_adaptive_control.model import kinematics
from rov_adaptive_control.sim.plant import PlantSimulator
from rov_adaptive_control.sim.reference import make_path
from rov_adaptive_control.sim.scenario import Scenario, plant_params

H_S = 0.05


def load_kernels() -> float:
    """Call each kernel family once (kinematics, reference paths, tracking errors, both laws,
    the supervisor, the plant's sample); returns the wall seconds it took (0 without numba).
    """
    if not compilation.ENABLED:
        return 0.0
    start = time.perf_counter()
    path = make_path("paper_mission")
    ref_n, ref_n1 = path.sample(0.0), path.sample(H_S)
    path.sample_many(np.arange(3) * H_S)
    eta = np.array(ref_n.eta_r, dtype=float)
    kinematics.J_and_inverse(eta)
    kinematics.pose_error(eta, ref_n1.eta_r)
    kinematics.wrap_angle(np.zeros(3))
    kinematics.body_velocities(np.zeros((2, 6)), np.zeros((2, 6)))
    kinematics.gimbal_locked(np.zeros(2))
    tracking_errors(eta, np.zeros(6), ref_n, ref_n1, np.eye(6), H_S)
    # A law steps a zero sample at construction and a Supervisor calls its output check
    # (AdaptiveLaw._warm_up, Supervisor.__init__): building them loads their kernels.
    for design in ("DAC", "DAAC"):
        Supervisor(ControllerConfig(design).build(H_S), H_S, SafetyLimits(),
                   wait_for_clock=False)
    PlantSimulator(plant_params(Scenario(h_s=H_S), path), H_S, eta).step(np.zeros(6))
    return time.perf_counter() - start
