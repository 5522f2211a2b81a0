"""LeanExecutor, the executor of every node's main and of the conftest Spinner, serves what
rclpy's SingleThreadedExecutor serves: subscriptions with and without MessageInfo, timers (a
cancelled one stays quiet), entities created and destroyed from callbacks, and, handed to the
base executor, parameter services, guard conditions and coroutine callbacks. A callback's
exception leaves spin_once. When the rclpy internals it uses differ from what it expects, it
warns and falls back to SingleThreadedExecutor (simulated by monkeypatching them)."""
import threading
import time

import pytest
from std_msgs.msg import Int32

from conftest import DEADLINE_S, parameter_client, wait_future


def wait_until(predicate, what):
    end = time.monotonic() + DEADLINE_S
    event = threading.Event()
    while not predicate():
        if time.monotonic() > end:
            pytest.fail(f"timed out waiting for {what}")
        event.wait(0.01)


def publish_until(pub, predicate, what):
    """Publish increasing integers until predicate() holds (late matching is fine)."""
    i = 0
    end = time.monotonic() + DEADLINE_S
    event = threading.Event()
    while not predicate():
        if time.monotonic() > end:
            pytest.fail(f"timed out waiting for {what}")
        pub.publish(Int32(data=i))
        i += 1
        event.wait(0.01)


def make_node(spinner, name):
    from rclpy.node import Node

    return spinner.add(Node(name, context=spinner.context))


def test_spinner_runs_the_lean_executor(spinner):
    from rov_adaptive_control.ros.executor import LeanExecutor

    assert type(spinner.executor) is LeanExecutor


def test_subscriptions_with_and_without_message_info(spinner):
    node = make_node(spinner, "lean_subs")
    plain, with_info = [], []
    node.create_subscription(Int32, "lean_topic", plain.append, 10)
    node.create_subscription(Int32, "lean_topic", lambda m, info: with_info.append((m, info)), 10)
    pub = node.create_publisher(Int32, "lean_topic", 10)
    publish_until(pub, lambda: plain and with_info, "both subscriptions")
    msg, info = with_info[-1]
    assert isinstance(msg, Int32) and isinstance(plain[-1], Int32)
    assert info["received_timestamp"] >= info["source_timestamp"] > 0


def test_timer_cancelled_in_its_callback_stays_quiet(spinner):
    node = make_node(spinner, "lean_timer")
    ticks, got = [], []

    def on_tick():
        ticks.append(time.monotonic())
        if len(ticks) == 3:
            timer.cancel()

    timer = node.create_timer(0.005, on_tick)
    node.create_subscription(Int32, "lean_after_cancel", got.append, 100)
    pub = node.create_publisher(Int32, "lean_after_cancel", 100)
    wait_until(lambda: len(ticks) >= 3, "three timer callbacks")
    # many later wakes, each longer than the period, while the cancelled timer stays quiet
    publish_until(pub, lambda: len(got) >= 20, "20 messages after the cancel")
    assert len(ticks) == 3


def test_entities_created_and_destroyed_from_callbacks(spinner):
    """A timer callback creates a subscription and destroys its own timer (as the mission
    monitor does): the new subscription is served, the timer runs no more."""
    node = make_node(spinner, "lean_dynamic")
    ticks, got = [], []

    def on_tick():
        ticks.append(1)
        node.create_subscription(Int32, "lean_late_topic", got.append, 10)
        node.destroy_timer(timer)

    timer = node.create_timer(0.005, on_tick)
    pub = node.create_publisher(Int32, "lean_late_topic", 10)
    wait_until(lambda: ticks, "the timer callback")
    publish_until(pub, lambda: len(got) >= 5, "the subscription created by the timer")
    assert len(ticks) == 1


def test_parameter_services_guard_conditions_and_coroutines(spinner):
    """What the lean path hands to SingleThreadedExecutor is still served."""
    from rclpy.parameter import Parameter

    node = make_node(spinner, "lean_params")
    node.declare_parameter("gain", 1.0)
    client = parameter_client(spinner, "lean_params")
    result = wait_future(client.set_parameters([Parameter("gain", value=2.5)]), what="set")
    assert result.results[0].successful
    got = wait_future(client.get_parameters(["gain"]), what="get")
    assert got.values[0].double_value == 2.5 and node.get_parameter("gain").value == 2.5

    fired = threading.Event()
    guard = node.create_guard_condition(fired.set)
    guard.trigger()
    assert fired.wait(DEADLINE_S), "guard condition callback"

    seen = []

    async def on_msg(msg):
        seen.append(msg.data)

    node.create_subscription(Int32, "lean_coroutine", on_msg, 10)
    pub = node.create_publisher(Int32, "lean_coroutine", 10)
    publish_until(pub, lambda: seen, "the coroutine subscription")


def test_callback_exception_leaves_spin_once(ros_context):
    from rclpy.node import Node

    from rov_adaptive_control.ros.executor import LeanExecutor

    executor = LeanExecutor(context=ros_context)
    node = Node("lean_raises", context=ros_context)
    executor.add_node(node)

    def on_msg(_msg):
        raise RuntimeError("callback failed")

    node.create_subscription(Int32, "lean_raise", on_msg, 10)
    pub = node.create_publisher(Int32, "lean_raise", 10)
    end = time.monotonic() + DEADLINE_S
    with pytest.raises(RuntimeError, match="callback failed"):
        while time.monotonic() < end:
            pub.publish(Int32(data=1))
            executor.spin_once(timeout_sec=0.05)
    executor.shutdown(timeout_sec=10.0)
    node.destroy_node()


def test_timer_cancelled_by_a_callback_of_the_same_wake(ros_context):
    """A subscription callback cancels a timer that is ready in the same wake: the timer's
    callback must not run (rcl refuses to call a cancelled timer)."""
    from rclpy.node import Node

    from rov_adaptive_control.ros.executor import LeanExecutor

    executor = LeanExecutor(context=ros_context)
    node = Node("lean_same_wake", context=ros_context)
    executor.add_node(node)
    ticks, got = [], []
    timer = node.create_timer(0.01, lambda: ticks.append(1))
    node.create_subscription(Int32, "lean_cancel", lambda m: (got.append(m), timer.cancel()), 10)
    pub = node.create_publisher(Int32, "lean_cancel", 10)
    wait_until(lambda: pub.get_subscription_count() == 1, "the reader matched")
    wait_until(lambda: timer.time_until_next_call() < 0, "the timer due")
    pub.publish(Int32(data=1))      # same process: in the reader's history when this returns
    executor.spin_once(timeout_sec=DEADLINE_S)
    assert got and not ticks and timer.is_canceled()
    executor.shutdown(timeout_sec=10.0)
    node.destroy_node()


def test_subscription_created_in_a_wake_that_also_serves_the_base_path(ros_context):
    """A callback creates a subscription in a wake in which a guard condition goes to the
    base executor as well (its own wait then sees the executor's wake-up first): the new
    subscription is served all the same."""
    from rclpy.node import Node

    from rov_adaptive_control.ros.executor import LeanExecutor

    executor = LeanExecutor(context=ros_context)
    node = Node("lean_create_and_guard", context=ros_context)
    executor.add_node(node)
    guard_calls, late = [], []
    guard = node.create_guard_condition(lambda: guard_calls.append(1))
    node.create_subscription(
        Int32, "lean_first",
        lambda _m: node.create_subscription(Int32, "lean_second", late.append, 10), 10)
    first = node.create_publisher(Int32, "lean_first", 10)
    second = node.create_publisher(Int32, "lean_second", 10)
    wait_until(lambda: first.get_subscription_count() == 1, "the first reader matched")
    executor.spin_once(timeout_sec=0)           # the wake-ups of the set-up are served
    guard.trigger()
    first.publish(Int32(data=1))    # same process: in the reader's history when this returns
    executor.spin_once(timeout_sec=DEADLINE_S)
    assert guard_calls, "the guard condition was served in the same wake"
    wait_until(lambda: second.get_subscription_count() == 1, "the second reader matched")
    end = time.monotonic() + DEADLINE_S
    while not late and time.monotonic() < end:
        second.publish(Int32(data=2))
        executor.spin_once(timeout_sec=0.05)
    assert late, "the subscription created by a callback was never served"
    executor.shutdown(timeout_sec=10.0)
    node.destroy_node()


def test_installed_rclpy_has_every_internal_the_lean_path_uses(ros_context):
    from rov_adaptive_control.ros.executor import LeanExecutor

    executor = LeanExecutor(context=ros_context)
    assert executor.internals_mismatches == () and executor.lean
    executor.shutdown(timeout_sec=10.0)


class _ImplementationWithoutClearEntities:
    """rclpy's C extension module as a future rclpy might ship it: WaitSet lost a method the
    lean path calls; everything else forwards to the real module."""

    def __init__(self, real):
        self._real = real
        real_wait_set = real.WaitSet
        self.WaitSet = type("WaitSet", (), {
            name: getattr(real_wait_set, name)
            for name in ("add_subscription", "add_timer", "add_service", "add_client",
                         "add_guard_condition", "wait", "get_ready_entities")})
        self.WaitSet.__init__ = real_wait_set.__init__

    def __getattr__(self, name):
        return getattr(self._real, name)


def _without_clear_entities(monkeypatch):
    import rclpy.impl.implementation_singleton as singleton

    monkeypatch.setattr(singleton, "rclpy_implementation",
                        _ImplementationWithoutClearEntities(singleton.rclpy_implementation))
    return "rclpy_implementation.WaitSet.clear_entities: missing"


def _number_of_entities_reordered(monkeypatch):
    import rclpy.waitable

    class NumberOfEntities(rclpy.waitable.NumberOfEntities):
        __slots__ = ()

        def __init__(self, num_gcs=0, num_subs=0, num_timers=0, num_clients=0,
                     num_services=0, num_events=0):
            super().__init__(num_subs, num_gcs, num_timers, num_clients, num_services,
                             num_events)

    monkeypatch.setattr(rclpy.waitable, "NumberOfEntities", NumberOfEntities)
    return "NumberOfEntities.__init__: parameters ('num_gcs', 'num_subs'"


@pytest.mark.parametrize("change", [_without_clear_entities, _number_of_entities_reordered],
                         ids=["WaitSet.clear_entities removed", "NumberOfEntities reordered"])
def test_changed_internals_fall_back_to_single_threaded_executor(ros_context, monkeypatch,
                                                                 capfd, change):
    """An rclpy whose internals differ: the executor says so in a warning naming the
    difference and serves a subscription and a timer through SingleThreadedExecutor."""
    from rclpy.node import Node

    from rov_adaptive_control.ros.executor import LeanExecutor

    expected = change(monkeypatch)
    executor = LeanExecutor(context=ros_context)
    assert not executor.lean
    assert any(m.startswith(expected) for m in executor.internals_mismatches), \
        executor.internals_mismatches
    logged = capfd.readouterr().err
    assert "lean_executor" in logged and "Falling back" in logged and expected in logged

    node = Node("lean_fallback", context=ros_context)
    executor.add_node(node)
    ticks, got = [], []
    node.create_timer(0.01, lambda: ticks.append(1))
    node.create_subscription(Int32, "lean_fallback", got.append, 10)
    pub = node.create_publisher(Int32, "lean_fallback", 10)
    end = time.monotonic() + DEADLINE_S
    while (len(got) < 3 or len(ticks) < 3) and time.monotonic() < end:
        pub.publish(Int32(data=len(got)))
        executor.spin_once(timeout_sec=0.05)
    assert len(got) >= 3 and len(ticks) >= 3, (len(got), len(ticks))
    assert not hasattr(executor, "_wait_set"), "the lean path ran although it was disabled"
    executor.shutdown(timeout_sec=10.0)
    node.destroy_node()


def test_an_executor_whose_construction_a_signal_interrupted_finalizes_quietly():
    """SIGINT / SIGTERM during rclpy's Executor.__init__ (a node's start-up) leaves an object
    without _sigint_gc; its finalizer printed "Exception ignored ... AttributeError" at exit
    (2 of 240 runs of bench/shutdown_bench.py)."""
    from rov_adaptive_control.ros.executor import LeanExecutor

    half_built = LeanExecutor.__new__(LeanExecutor)
    half_built.__del__()                # raises AttributeError without the class default


def test_shutdown_waits_for_the_thread_inside_spin_once(ros_context):
    """shutdown from another thread while a callback runs (the conftest Spinner's close):
    rclpy 7's own shutdown set _guard to None at once, and the spinning thread then raised
    AttributeError at a test's teardown. LeanExecutor's waits until spin_once is left:
    False (nothing destroyed) while the callback still runs, True after."""
    from rclpy.node import Node

    from rov_adaptive_control.ros.executor import LeanExecutor

    executor = LeanExecutor(context=ros_context)
    node = Node("lean_shutdown", context=ros_context)
    executor.add_node(node)
    in_callback, release = threading.Event(), threading.Event()
    errors = []

    def tick():
        in_callback.set()
        release.wait(DEADLINE_S)

    def spin():
        try:
            executor.spin()
        except Exception as exc:        # what pytest printed as a thread exception
            errors.append(exc)

    node.create_timer(0.01, tick)
    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    assert in_callback.wait(DEADLINE_S), "the timer's callback never ran"
    assert executor.shutdown(timeout_sec=0.2) is False  # the callback waits for release
    assert executor._guard is not None
    release.set()
    assert executor.shutdown(timeout_sec=DEADLINE_S) is True
    thread.join(DEADLINE_S)
    assert not thread.is_alive() and errors == []
    assert executor._guard is None
    node.destroy_node()
