"""ROS fixtures: one ROS_DOMAIN_ID (domain_coordinator) and one rclpy Context per test,
executors spun in daemon threads, waits on conditions/futures with deadlines.

Teardown order (avoids "terminate called without an active exception" at exit): shut the
executor down, join its spin thread, then destroy the nodes, then shut the context down.
"""
import os
import subprocess
import sys
import threading
import time

import pytest

# Generous: the machine is shared and loaded; nothing here asserts on timing.
DEADLINE_S = 60.0
# A test that uses one of these fixtures (directly or through another) talks DDS.
ROS_FIXTURES = {"ros_domain", "ros_context", "spinner", "run_mission"}
ROS_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "ros")


def pytest_collection_modifyitems(config, items):
    """Mark every test under test/ros/, and every test that uses a ROS fixture, `ros`:
    `pytest -m "not ros"` runs the pure suite (no rclpy, no DDS)."""
    for item in items:
        in_ros_dir = os.path.abspath(str(item.fspath)).startswith(ROS_DIR + os.sep)
        if in_ros_dir or ROS_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.ros)


@pytest.fixture
def ros_domain(monkeypatch):
    """A free ROS_DOMAIN_ID for this test, DDS on loopback (discovery range LOCALHOST and
    the package's Fast DDS profile), exported for child processes."""
    import domain_coordinator

    from rov_adaptive_control.ros import transport

    with domain_coordinator.domain_id() as domain:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
        monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        # the test process's participants load the nodes' loopback profile too
        if not os.environ.get(transport.PROFILE_VARIABLE):
            monkeypatch.setenv(transport.PROFILE_VARIABLE, str(transport.find_profile()))
        yield int(domain)


@pytest.fixture
def ros_context(ros_domain):
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain,
               signal_handler_options=SignalHandlerOptions.NO)
    yield context
    rclpy.try_shutdown(context=context)


class Spinner:
    """The nodes' executor (LeanExecutor, as run_node uses) spinning the added nodes in a
    daemon thread."""

    def __init__(self, context):
        from rov_adaptive_control.ros.executor import LeanExecutor

        self.context = context
        self.executor = LeanExecutor(context=context)
        self.nodes = []
        self.thread = None

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        if self.thread is None:
            self.thread = threading.Thread(target=self._spin, daemon=True)
            self.thread.start()
        return node

    def remove(self, node, timeout_s: float = DEADLINE_S):
        """Take node out of the spin and destroy it in the spin thread, between two
        callbacks (an executor task): destroyed from this thread while one of its callbacks
        runs there, the callback meets a destroyed publisher (InvalidHandle) and the spin
        thread ends with it."""
        done, errors = threading.Event(), []

        def destroy():
            try:
                self.executor.remove_node(node)
                node.destroy_node()
            except Exception as exc:        # shown in this thread below
                errors.append(exc)
            finally:
                done.set()

        self.executor.create_task(destroy)
        if not done.wait(timeout_s):
            pytest.fail(f"the spin thread did not destroy {node.get_name()} within {timeout_s} s")
        if errors:
            raise errors[0]
        self.nodes.remove(node)

    def _spin(self):
        from rclpy.executors import ExternalShutdownException

        try:
            self.executor.spin()
        except ExternalShutdownException:
            pass

    def close(self):
        self.executor.shutdown(timeout_sec=10.0)
        if self.thread is not None:
            self.thread.join(timeout=30.0)
        for node in reversed(self.nodes):
            node.destroy_node()
        self.nodes = []


@pytest.fixture
def spinner(ros_context):
    s = Spinner(ros_context)
    yield s
    s.close()


class Inbox:
    """Thread-safe message lists per topic, with waits on a condition (no sleeps)."""

    def __init__(self):
        self.cond = threading.Condition()
        self.msgs = {}

    def callback(self, key):
        def on_msg(msg):
            with self.cond:
                self.msgs.setdefault(key, []).append(msg)
                self.cond.notify_all()
        return on_msg

    def get(self, key):
        with self.cond:
            return list(self.msgs.get(key, []))

    def notify(self):
        with self.cond:
            self.cond.notify_all()

    def wait(self, predicate, timeout=DEADLINE_S, what="condition"):
        """Wait until predicate(self) is true; fail the test after timeout seconds."""
        end = time.monotonic() + timeout
        with self.cond:
            while not predicate(self):
                left = end - time.monotonic()
                if left <= 0:
                    pytest.fail(f"timed out after {timeout} s waiting for {what}")
                self.cond.wait(timeout=min(left, 0.5))


@pytest.fixture
def inbox():
    return Inbox()


def wait_future(future, timeout=DEADLINE_S, what="future"):
    """The result of an rclpy future completed by a spinning executor."""
    done = threading.Event()
    future.add_done_callback(lambda _f: done.set())
    if not done.wait(timeout):
        pytest.fail(f"timed out after {timeout} s waiting for {what}")
    return future.result()


def parameter_client(spinner, node_name):
    """An AsyncParameterClient of node_name on a helper node spun by spinner."""
    from rclpy.node import Node
    from rclpy.parameter_client import AsyncParameterClient

    helper = spinner.add(Node("param_client_" + node_name.strip("/").replace("/", "_"),
                              context=spinner.context))
    client = AsyncParameterClient(helper, node_name)
    assert client.wait_for_services(timeout_sec=DEADLINE_S), f"{node_name} parameter services"
    return client


@pytest.fixture
def run_mission(ros_domain, tmp_path):
    """Run rov-mission (module) in a child process; returns a starter that gives the Popen.

    Every process started is stopped at teardown (SIGINT, then kill after a deadline)."""
    procs = []

    def start(*args, out=None, domain_args=None):
        """domain_args: how the domain is chosen (default: --domain-id of the test's domain,
        which the environment exports too)."""
        out = out or tmp_path / "mission"
        if domain_args is None:
            domain_args = ["--domain-id", str(ros_domain)]
        argv = [sys.executable, "-m", "rov_adaptive_control.ros.mission", *domain_args,
                "--out", str(out), *args]
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, env=dict(os.environ))
        procs.append(proc)
        return proc, out

    yield start
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(2)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=30)


class ControllerDriver:
    """The test stands in for plant and reference of one controller node: sample by sample it
    publishes the reference window and the odometry of a core PlantSimulator, waits for the
    wrench stamped t_n and steps the plant with it. `inputs` keeps, per sample, exactly what
    the controller received (after the message round trip) for reference laws."""

    def __init__(self, spinner, inbox, h_s=0.05, noise=True, seed=3, window=10):
        from diagnostic_msgs.msg import DiagnosticStatus
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from rclpy.node import Node
        from trajectory_msgs.msg import MultiDOFJointTrajectory

        from rov_adaptive_control.sim.reference import make_path
        from rov_adaptive_control.ros.parameters import RUN_READER_QOS, STATE_QOS, STREAM_QOS
        from rov_adaptive_control.sim.scenario import Scenario, plant_params
        from rov_adaptive_control.sim.plant import PlantSimulator

        self.h_s, self.window, self.inbox = h_s, window, inbox
        scenario = Scenario(h_s=h_s, noise=noise, seed=seed)
        self.path = make_path(scenario.path)
        self.plant = PlantSimulator(plant_params(scenario, self.path), h_s,
                                    self.path.sample(0.0).eta_r, seed=seed)
        self.node = spinner.add(Node("controller_driver", context=spinner.context))
        self.odom_pub = self.node.create_publisher(Odometry, "/rov/odometry", STREAM_QOS)
        self.window_pub = self.node.create_publisher(MultiDOFJointTrajectory,
                                                     "/rov/reference/window", STATE_QOS)
        self.node.create_subscription(WrenchStamped, "/rov/wrench", inbox.callback("wrench"),
                                      RUN_READER_QOS)
        self.node.create_subscription(DiagnosticStatus, "/rov/controller/state",
                                      inbox.callback("state"), RUN_READER_QOS)
        self.inputs = []

    def wait_matched(self):
        self.inbox.wait(lambda _: self.odom_pub.get_subscription_count() >= 1
                        and self.window_pub.get_subscription_count() >= 1
                        and self.node.count_publishers("/rov/wrench") >= 1,
                        what="controller matched")

    def publish_window(self, n):
        from rov_adaptive_control.ros import conversions as rc

        samples = [self.path.sample((n + k) * self.h_s) for k in range(self.window)]
        msg = rc.references_to_window(rc.sample_stamp(n, self.h_s), samples, self.h_s, n)
        self.window_pub.publish(msg)
        return rc.window_to_references(msg, self.h_s)

    def odometry_msg(self):
        from rov_adaptive_control.ros import conversions as rc

        eta_m, nu_m = self.plant.measure()
        return rc.state_to_odometry(rc.sample_stamp(self.plant.n, self.h_s), eta_m, nu_m)

    def step(self):
        """One sample: returns (tau (6,), state values dict) answered by the controller."""
        from rov_adaptive_control.ros import conversions as rc

        n = self.plant.n
        refs = self.publish_window(n)
        msg = self.odometry_msg()
        self.inputs.append((n * self.h_s, *rc.odometry_to_state(msg), refs[n], refs[n + 1]))
        self.odom_pub.publish(msg)
        tau = self.wait_wrench(n)
        self.inbox.wait(lambda ib: any(rc.status_values(s)["sample"] == str(n)
                                       for s in ib.get("state")), what=f"state {n}")
        state = [rc.status_values(s) for s in self.inbox.get("state")
                 if rc.status_values(s)["sample"] == str(n)][-1]
        self.plant.step(tau)
        return tau, state

    def wait_wrench(self, n):
        from rov_adaptive_control.ros import conversions as rc

        def answered(ib):
            return any(rc.sample_index(w.header.stamp, self.h_s) == n for w in ib.get("wrench"))

        self.inbox.wait(answered, what=f"wrench {n}")
        return [rc.wrench_to_tau(w) for w in self.inbox.get("wrench")
                if rc.sample_index(w.header.stamp, self.h_s) == n][-1]


@pytest.fixture
def controller_driver(spinner, inbox):
    """A running ControllerNode (noise on, seed 3, h = 0.05 s) and its driver."""
    from rov_adaptive_control.ros.nodes.controller import ControllerNode

    node = spinner.add(ControllerNode(context=spinner.context))
    driver = ControllerDriver(spinner, inbox)
    driver.controller = node
    driver.wait_matched()
    return driver


class InProcessController:
    """A ControllerNode in its own Context, not spun: the test calls its message callbacks
    directly (fast, deterministic) and sees every wrench it publishes in `wrenches`."""

    def __init__(self, context, h_s=0.05, overrides=()):
        from rclpy.parameter import Parameter

        from rov_adaptive_control.ros.nodes.controller import ControllerNode
        from rov_adaptive_control.sim.reference import make_path

        self.h_s = h_s
        self.path = make_path("paper_mission")
        self.node = ControllerNode(context=context, parameter_overrides=[
            Parameter(name, value=value) for name, value in overrides])
        self.wrenches = []
        publish = self.node.wrench_pub.publish

        def record(msg):
            self.wrenches.append(msg)
            publish(msg)
        self.node.wrench_pub.publish = record

    def window_msg(self, n, samples=10):
        from rov_adaptive_control.ros import conversions as rc

        refs = [self.path.sample((n + k) * self.h_s) for k in range(samples)]
        return rc.references_to_window(rc.sample_stamp(n, self.h_s), refs, self.h_s, n)

    def odometry_msg(self, n, eta=None, nu=None):
        from rov_adaptive_control.ros import conversions as rc

        eta = self.path.sample(n * self.h_s).eta_r if eta is None else eta
        nu = [0.0] * 6 if nu is None else nu
        return rc.state_to_odometry(rc.sample_stamp(n, self.h_s), eta, nu)

    def sample(self, n, window=True, **kwargs):
        """Window n (optional) then odometry n; the wrenches published meanwhile."""
        before = len(self.wrenches)
        if window:
            self.node._on_window(self.window_msg(n))
        self.node._on_odometry(self.odometry_msg(n, **kwargs))
        return self.wrenches[before:]

    def taus(self, msgs=None):
        from rov_adaptive_control.ros import conversions as rc

        return [rc.wrench_to_tau(m) for m in (self.wrenches if msgs is None else msgs)]

    def arm(self):
        from std_srvs.srv import Trigger

        return self.node._on_arm(Trigger.Request(), Trigger.Response())


@pytest.fixture
def controller_in_process(ros_context):
    """Factory of InProcessController(overrides=[(name, value), ...]); nodes destroyed at
    teardown."""
    made = []

    def make(**kwargs):
        made.append(InProcessController(ros_context, **kwargs))
        return made[-1]

    yield make
    for c in made:
        c.node.destroy_node()
