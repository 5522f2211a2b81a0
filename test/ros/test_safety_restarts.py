"""Issue #14: restarts and re-arming are safe. A lock-step loop (plant_sim, reference_path,
adaptive_controller in this process, noise on, seed 3) has its controller, or its reference
node, killed at t = 60 s and a new one started; the vehicle must be back within 0.1 m of the
path within 30 s, with no failsafe after the (re-)start (control/rejoin.py: control that
starts mid-run follows a re-join trajectory from the measured pose). The real-time variant
is a benchmark (bench/restart_bench.py)."""
import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from conftest import DEADLINE_S, wait_future
from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.ros.nodes.controller import ControllerNode
from rov_adaptive_control.ros.nodes.plant import PlantNode
from rov_adaptive_control.ros.nodes.reference import ReferenceNode
from rov_adaptive_control.ros.parameters import RUN_READER_QOS
from rov_adaptive_control.sim.reference import make_path

H = 0.05
KILL_AT = 1200                  # t = 60 s
BACK_WITHIN = 600               # 30 s
DURATION_S = 95.0
SIM = [Parameter("use_sim_time", value=True)]


class Loop:
    """The three nodes in one executor; kill/start replace one of them."""

    def __init__(self, spinner, inbox):
        self.spinner, self.inbox = spinner, inbox
        self.reference = self.start(ReferenceNode)
        self.controller = self.start(ControllerNode)
        test = spinner.add(Node("restart_test", context=spinner.context))
        test.create_subscription(Odometry, "/rov/odometry/ground_truth",
                                 inbox.callback("truth"), RUN_READER_QOS)
        test.create_subscription(WrenchStamped, "/rov/wrench", inbox.callback("wrench"),
                                 RUN_READER_QOS)
        self.test = test
        self.plant = spinner.add(PlantNode(context=spinner.context, parameter_overrides=[
            Parameter("duration_s", value=DURATION_S), Parameter("noise", value=True),
            Parameter("seed", value=3), Parameter("min_ground_truth_subscribers", value=1)]))

    def start(self, kind):
        return self.spinner.add(kind(context=self.spinner.context, parameter_overrides=SIM))

    def kill(self, node):
        """Out of the executor and destroyed, in the spin thread between two callbacks
        (conftest's Spinner.remove)."""
        self.spinner.remove(node)

    def truth(self):
        """{n: eta (6,)} of the ground truth received (re-publications collapse)."""
        return {rc.sample_index(m.header.stamp, H): rc.pose_to_eta(m.pose.pose)
                for m in self.inbox.get("truth")}

    def wait_sample(self, n, timeout=DEADLINE_S):
        self.inbox.wait(lambda _: self.plant.plant.n >= n, timeout=timeout,
                        what=f"sample {n} (plant at {self.plant.plant.n})")

    def arm(self):
        client = self.test.create_client(Trigger, "/adaptive_controller/arm")
        assert client.wait_for_service(timeout_sec=DEADLINE_S)
        return wait_future(client.call_async(Trigger.Request()), what="~/arm")

    def back_within_30_s(self, controller, capsys, label):
        """Waits for the run's end; asserts that from the re-join on the vehicle is back
        within 0.1 m of the path within 30 s and stays there, and reports the figures."""
        n_join = controller.supervisor.last_rejoin_n
        self.inbox.wait(lambda _: self.plant.finished, timeout=240, what="the run's end")
        ns, errors, pitch = self.errors_after(n_join)
        back = back_on_the_path(ns, errors)
        counters = {k: controller.counters[k] for k in ("rejoins", "failsafe_trips",
                                                          "saturated")}
        with capsys.disabled():
            print(f"\n[{label}] joined at sample {n_join}; max error after {errors.max():.3g} "
                  f"m, back within 0.1 m at "
                  f"{'never' if back is None else f'{(back - n_join) * H:.3g} s'}; pitch "
                  f"{np.degrees(pitch.min()):.3g} .. {np.degrees(pitch.max()):.3g} deg; "
                  f"counters {counters}")
        assert back is not None and back - n_join <= BACK_WITHIN
        assert ns[-1] >= n_join + BACK_WITHIN

    def errors_after(self, n0):
        """Position errors (m) and pitch (rad) of every sample from n0 to the end."""
        path = make_path("paper_mission")
        truth = self.truth()
        ns = [n for n in sorted(truth) if n >= n0]
        errors = np.array([np.linalg.norm(truth[n][:3] - path.sample(n * H).eta_r[:3])
                           for n in ns])
        return np.array(ns), errors, np.array([truth[n][4] for n in ns])


def back_on_the_path(ns, errors):
    """The first sample from which every error is below 0.1 m (None if never)."""
    above = np.nonzero(errors >= 0.1)[0]
    if len(above) == 0:
        return ns[0]
    return None if above[-1] + 1 >= len(ns) else ns[above[-1] + 1]


@pytest.mark.timeout(300)
def test_a_controller_restarted_at_60_s_rejoins_the_path_without_failsafe(spinner, inbox,
                                                                            capsys):
    """Probe: a restarted controller resumed without arming and diverged (pitch -69 to +43
    deg, "estimates diverged"), 2 of 2 runs."""
    loop = Loop(spinner, inbox)
    loop.wait_sample(KILL_AT, timeout=240)
    loop.kill(loop.controller)
    loop.controller = new = loop.start(ControllerNode)
    inbox.wait(lambda _: new.counters["samples"] > 0, timeout=120, what="new controller")
    loop.back_within_30_s(new, capsys, "restart controller")
    assert new.counters["rejoins"] == 1 and new.counters["failsafe_trips"] == 0


@pytest.mark.timeout(300)
def test_a_restarted_reference_node_and_a_rearm_rejoin_the_path(spinner, inbox, capsys):
    """Probe: reference node restarted, controller re-armed: saturated wrenches, pitch to -51
    deg in under 2 s, plant_sim crashed, 2 of 2 runs."""
    loop = Loop(spinner, inbox)
    controller = loop.controller
    loop.wait_sample(KILL_AT, timeout=240)
    loop.kill(loop.reference)
    inbox.wait(lambda _: controller.failsafe is not None, timeout=120,
               what="failsafe without reference")
    reason = controller.failsafe
    loop.reference = loop.start(ReferenceNode)
    inbox.wait(lambda _: loop.reference.published > 0, timeout=120, what="new windows")
    response = loop.arm()
    while not response.success:                  # until its windows are fresh again
        assert "no recent reference window" in response.message, response.message
        seen = len(inbox.get("wrench"))
        inbox.wait(lambda ib: len(ib.get("wrench")) > seen, what="a zero wrench")
        response = loop.arm()
    trips = controller.counters["failsafe_trips"]
    inbox.wait(lambda _: controller.counters["rejoins"] == 1, timeout=60, what="re-join")
    loop.back_within_30_s(controller, capsys, f"restart reference, failsafe {reason!r}")
    assert controller.counters["failsafe_trips"] == trips      # none after the re-arm
