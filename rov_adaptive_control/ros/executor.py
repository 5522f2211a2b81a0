"""LeanExecutor: a single-threaded executor whose hot path is short.

On every wake rclpy's SingleThreadedExecutor gathers every entity of every node into a new
wait set and wraps each ready callback in a Task, all in Python. Here the wait set is built
once, and again only after the executor's guard condition fired: rclpy triggers it whenever
a node creates or destroys an entity and when a node is added or removed. Ready
subscriptions are taken and their callbacks called directly, then ready timers. Anything
else that is ready is handed to SingleThreadedExecutor and served exactly as before: a
service (the parameter services), a client, a guard condition, a waitable, a task, a
coroutine callback. Callbacks still run one at a time, in the spinning thread.

The lean path uses rclpy internals that are not public API: the C extension's WaitSet and
entity handles (rclpy.impl.implementation_singleton.rclpy_implementation), private attributes
of the executor, subscriptions and guard conditions. `internals_mismatches` checks each of
them, at construction, against the shape this module was written for (rclpy 7, ROS 2 Jazzy).
If anything differs, the executor logs one warning naming every difference and serves
everything through SingleThreadedExecutor instead (`lean` is False): slower, never wrong.
"""
import inspect
import threading

import rclpy.executors
import rclpy.guard_condition
import rclpy.impl.implementation_singleton
import rclpy.logging
import rclpy.node
import rclpy.subscription
import rclpy.timer
import rclpy.utilities
import rclpy.waitable
from rclpy.exceptions import InvalidHandle
from rclpy.executors import (ExternalShutdownException, ShutdownException,
                             SingleThreadedExecutor, TimeoutException)

# Methods of the C extension's classes the lean path calls: class -> {method: number of
# arguments after self}.
IMPLEMENTATION_METHODS = {
    "WaitSet": {"__init__": 7, "clear_entities": 0, "add_subscription": 1, "add_timer": 1,
                "add_service": 1, "add_client": 1, "add_guard_condition": 1, "wait": 1,
                "get_ready_entities": 1},
    "Subscription": {"take_message": 2},
    "Timer": {"is_timer_ready": 0, "call_timer": 0},
}
# Handles entered while waiting (a context manager each) and told apart by their pointer.
IMPLEMENTATION_HANDLES = ("Subscription", "Timer", "Service", "Client", "GuardCondition",
                          "Context")
HANDLE_ATTRIBUTES = ("pointer", "__enter__", "__exit__")
# Positional parameters of NumberOfEntities, in the order the wait set is sized with them.
NUMBER_OF_ENTITIES_PARAMETERS = ("num_subs", "num_gcs", "num_timers", "num_clients",
                                 "num_services")
NUMBER_OF_ENTITIES_FIELDS = ("num_subscriptions", "num_guard_conditions", "num_timers",
                             "num_clients", "num_services", "num_events")
NODE_ENTITY_LISTS = ("subscriptions", "timers", "services", "clients", "guards", "waitables")
WAITABLE_METHODS = ("get_num_entities", "add_to_wait_set", "is_ready")


def _positional_count(signature_text: str):
    """Arguments after self in a pybind11 / nanobind signature line 'name(self: T, a: int) ->
    R'; None when the text is not one."""
    start = signature_text.find("(")
    if start < 0:
        return None
    depth, parts, current = 0, [], ""
    for char in signature_text[start + 1:]:
        if char in "([{":
            depth += 1
        elif char in ")]}":
            if depth == 0:
                break
            depth -= 1
        if char == "," and depth == 0:
            parts.append(current.strip())
            current = ""
        else:
            current += char
    else:
        return None
    parts.append(current.strip())
    parts = [p for p in parts if p and p not in ("/", "*")]
    if any(p.startswith("*") for p in parts):
        return None                     # *args: an overloaded pybind11 function
    if parts and parts[0].split(":")[0].strip() == "self":
        parts = parts[1:]
    return len(parts)


def _arity(function, method: bool):
    """Number of positional parameters of a Python function or a compiled method (after self
    when `method`); None when it cannot be read."""
    try:
        parameters = list(inspect.signature(function).parameters.values())
    except (TypeError, ValueError):
        doc = (getattr(function, "__doc__", None) or "").strip().splitlines()
        return _positional_count(doc[0]) if doc else None
    if any(p.kind is p.VAR_POSITIONAL for p in parameters):
        return None
    count = sum(p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in parameters)
    if method and parameters and parameters[0].name == "self":
        count -= 1
    return count


def _assigns(function, attribute: str) -> bool:
    """True when the Python function's code sets or reads `attribute` on some object."""
    code = getattr(function, "__code__", None)
    return code is not None and attribute in code.co_names


def internals_mismatches(executor) -> list:
    """Every rclpy internal the lean path relies on that is missing or shaped differently,
    one line each ('what: how it differs'); [] when all are as expected. `executor` is an
    initialised SingleThreadedExecutor (its private attributes are checked too)."""
    problems = []
    impl = getattr(rclpy.impl.implementation_singleton, "rclpy_implementation", None)
    if impl is None:
        return ["rclpy.impl.implementation_singleton.rclpy_implementation: missing"]
    for class_name, methods in IMPLEMENTATION_METHODS.items():
        cls = getattr(impl, class_name, None)
        if cls is None:
            problems.append(f"rclpy_implementation.{class_name}: missing")
            continue
        for name, expected in methods.items():
            where = f"rclpy_implementation.{class_name}.{name}"
            function = cls.__dict__.get(name) if name == "__init__" else getattr(cls, name, None)
            if function is None:
                problems.append(f"{where}: missing")
                continue
            arity = _arity(function, method=True)
            if arity != expected:
                problems.append(f"{where}: takes {'unreadable' if arity is None else arity} "
                                f"arguments, expected {expected}")
    for class_name in IMPLEMENTATION_HANDLES:
        cls = getattr(impl, class_name, None)
        if cls is None:
            problems.append(f"rclpy_implementation.{class_name}: missing")
            continue
        for name in HANDLE_ATTRIBUTES:
            if not hasattr(cls, name):
                problems.append(f"rclpy_implementation.{class_name}.{name}: missing")

    subscription = rclpy.subscription.Subscription
    callback_type = getattr(subscription, "CallbackType", None)
    if not hasattr(callback_type, "MessageOnly"):
        problems.append("Subscription.CallbackType.MessageOnly: missing")
    callback = getattr(subscription, "callback", None)
    if not (isinstance(callback, property) and _assigns(callback.fset, "_callback_type")):
        problems.append("Subscription.callback: not a property whose setter sets "
                        "_callback_type")
    for attribute in ("msg_type", "raw"):
        if not _assigns(subscription.__init__, attribute):
            problems.append(f"Subscription.{attribute}: not set by Subscription.__init__")
    if not _assigns(rclpy.timer.Timer.__init__, "callback"):
        problems.append("Timer.callback: not set by Timer.__init__")
    if not _assigns(rclpy.guard_condition.GuardCondition.__init__, "_executor_triggered"):
        problems.append("GuardCondition._executor_triggered: not set by "
                        "GuardCondition.__init__")
    for cls in (subscription, rclpy.timer.Timer, rclpy.guard_condition.GuardCondition):
        if not isinstance(getattr(cls, "handle", None), property):
            problems.append(f"{cls.__name__}.handle: not a property")

    number = getattr(rclpy.waitable, "NumberOfEntities", None)
    if number is None:
        problems.append("rclpy.waitable.NumberOfEntities: missing")
    else:
        names = tuple(list(inspect.signature(number.__init__).parameters)[1:6])
        if names != NUMBER_OF_ENTITIES_PARAMETERS:
            problems.append(f"NumberOfEntities.__init__: parameters {names}, expected "
                            f"{NUMBER_OF_ENTITIES_PARAMETERS}")
        slots = getattr(number, "__slots__", ())
        missing = [f for f in NUMBER_OF_ENTITIES_FIELDS if f not in slots]
        if missing or not hasattr(number, "__add__"):
            problems.append(f"NumberOfEntities: fields {missing} or __add__ missing")
    for name in NODE_ENTITY_LISTS:
        if not isinstance(getattr(rclpy.node.Node, name, None), property):
            problems.append(f"Node.{name}: not a property")
    for name in WAITABLE_METHODS:
        if not callable(getattr(rclpy.waitable.Waitable, name, None)):
            problems.append(f"Waitable.{name}: missing")
    if _arity(getattr(rclpy.utilities, "timeout_sec_to_nsec", None), method=False) != 1:
        problems.append("rclpy.utilities.timeout_sec_to_nsec: not a function of one argument")
    waiter = getattr(rclpy.executors.Executor, "_wait_for_ready_callbacks", None)
    if waiter is None or "timeout_sec" not in inspect.signature(waiter).parameters:
        problems.append("Executor._wait_for_ready_callbacks: no timeout_sec parameter")

    for name, needs in (("_guard", ("handle", "_executor_triggered", "trigger")),
                        ("_sigint_gc", ("handle",)), ("_context", ("handle", "ok"))):
        value = getattr(executor, name, None)
        lacking = [n for n in needs if not hasattr(value, n)]
        if value is None or lacking:
            problems.append(f"executor.{name}: missing" if value is None
                            else f"executor.{name}: lacks {', '.join(lacking)}")
    if not isinstance(getattr(executor, "_is_shutdown", None), bool):
        problems.append("executor._is_shutdown: not a bool")
    return problems


def _plain(entity) -> bool:
    """A coroutine callback needs rclpy's Task machinery: such an entity is not taken here."""
    return not inspect.iscoroutinefunction(entity.callback)


class LeanExecutor(SingleThreadedExecutor):
    """SingleThreadedExecutor that serves subscriptions and timers from a cached wait set.

    lean : True when rclpy's internals are as expected; False when the construction check
        found a difference (`internals_mismatches`, logged as a warning): every spin_once is
        then SingleThreadedExecutor's own."""

    # rclpy's Executor.__del__ reads self._sigint_gc, which its __init__ sets last: a signal
    # that interrupts the construction (SIGINT / SIGTERM at start-up) left an object whose
    # finalizer printed "Exception ignored ... AttributeError" at exit. The class default
    # makes that finalizer a no-op until __init__ has set it.
    _sigint_gc = None

    def __init__(self, *, context=None):
        super().__init__(context=context)
        # held by the thread inside spin_once; shutdown waits for it (see shutdown)
        self._spinning = threading.RLock()
        self._stale = True
        self.internals_mismatches = tuple(internals_mismatches(self))
        self.lean = not self.internals_mismatches
        if self.lean:
            self._impl = rclpy.impl.implementation_singleton.rclpy_implementation
            self._to_nsec = rclpy.utilities.timeout_sec_to_nsec
            self._message_only = rclpy.subscription.Subscription.CallbackType.MessageOnly
        else:
            rclpy.logging.get_logger("lean_executor").warning(
                "rclpy internals differ from those LeanExecutor was written for: "
                + "; ".join(self.internals_mismatches)
                + ". Falling back to rclpy's SingleThreadedExecutor.")

    def _build_wait_set(self) -> None:
        self._stale = False
        subs, timers, services, clients, guards, waitables = [], [], [], [], [], []
        for node in self.get_nodes():
            subs += node.subscriptions
            timers += node.timers
            services += node.services
            clients += node.clients
            guards += node.guards
            waitables += node.waitables
        node_guards = list(guards)
        guards += [self._guard, self._sigint_gc]
        count = rclpy.waitable.NumberOfEntities(len(subs), len(guards), len(timers),
                                                len(clients), len(services))
        for waitable in waitables:
            count += waitable.get_num_entities()
        wait_set = self._impl.WaitSet(
            count.num_subscriptions, count.num_guard_conditions, count.num_timers,
            count.num_clients, count.num_services, count.num_events, self._context.handle)
        self._adders = [(wait_set.add_subscription, s.handle) for s in subs]
        self._adders += [(wait_set.add_timer, t.handle) for t in timers]
        self._adders += [(wait_set.add_service, s.handle) for s in services]
        self._adders += [(wait_set.add_client, c.handle) for c in clients]
        self._adders += [(wait_set.add_guard_condition, g.handle) for g in guards]
        # entered while waiting, so that no other thread destroys them under rcl_wait
        self._held = [handle for _, handle in self._adders] + waitables + [self._context.handle]
        self._waitables = waitables
        self._subs = {s.handle.pointer: s for s in subs if _plain(s)}
        self._timers = {t.handle.pointer: t for t in timers if _plain(t)}
        self._node_guards = {g.handle.pointer: g for g in node_guards}
        self._executor_guard = self._guard.handle.pointer
        self._wait_set = wait_set

    def shutdown(self, timeout_sec=None) -> bool:
        """Stop spinning; wait (up to timeout_sec, None: for ever) until the spinning thread
        has left spin_once, then destroy the executor's guard conditions. False (nothing
        destroyed) when it has not left by then.

        rclpy 7's Executor.shutdown skips its wait for the callbacks (it tests _is_shutdown
        right after setting it) and sets _guard and _sigint_gc to None at once: a thread
        still inside spin_once then raised AttributeError ('NoneType' object has no
        attribute 'handle' / 'trigger') from the wait set's rebuild or a base-path handler,
        printed by pytest at a ROS test's teardown."""
        with self._shutdown_lock:
            if not self._is_shutdown:
                self._is_shutdown = True
                self._guard.trigger()
        wait = -1 if timeout_sec is None or timeout_sec < 0 else timeout_sec
        if not self._spinning.acquire(timeout=wait):
            return False
        try:
            return super().shutdown(timeout_sec=timeout_sec)
        finally:
            self._spinning.release()

    def spin_once(self, timeout_sec=None) -> None:
        with self._spinning:
            self._spin_once(timeout_sec)

    def _spin_once(self, timeout_sec) -> None:
        if not self.lean:
            super().spin_once(timeout_sec)
            return
        if self._is_shutdown:
            return
        if self._stale:
            self._build_wait_set()
        wait_set = self._wait_set
        entered = []
        try:
            for handle in self._held:
                handle.__enter__()
                entered.append(handle)
            wait_set.clear_entities()
            for add, handle in self._adders:
                add(handle)
            for waitable in self._waitables:
                waitable.add_to_wait_set(wait_set)
            wait_set.wait(self._to_nsec(timeout_sec))
            others = any(w.is_ready(wait_set) for w in self._waitables)
        except InvalidHandle:
            self._stale = True      # destroyed meanwhile: rebuild
            return
        finally:
            for handle in reversed(entered):
                handle.__exit__(None, None, None)
        if self._is_shutdown:
            return
        if not self._context.ok():
            raise ExternalShutdownException()
        others = others or bool(wait_set.get_ready_entities("service")
                                or wait_set.get_ready_entities("client"))
        for pointer in wait_set.get_ready_entities("guard_condition"):
            others = True
            guard = self._node_guards.get(pointer)
            if guard is not None:
                guard._executor_triggered = True    # the base executor re-triggers it
            elif pointer == self._executor_guard:
                self._stale = True  # a node or an entity was added or removed
        for kind, served, call in (("subscription", self._subs, self._take_and_call),
                                   ("timer", self._timers, self._call_timer)):
            for pointer in wait_set.get_ready_entities(kind):
                entity = served.get(pointer)
                if entity is None:
                    others = True
                else:
                    call(entity)
        if others:
            self._serve_others()

    def _take_and_call(self, sub) -> None:
        try:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
        except InvalidHandle:
            return                          # destroyed by a callback of this same wake
        if taken is None:
            return
        if sub._callback_type is self._message_only:
            sub.callback(taken[0])
        else:
            sub.callback(*taken)

    @staticmethod
    def _call_timer(timer) -> None:
        try:
            with timer.handle:
                if not timer.handle.is_timer_ready():
                    return                  # cancelled by a callback earlier in this wake
                timer.handle.call_timer()
        except InvalidHandle:
            return
        timer.callback()

    def _serve_others(self) -> None:
        """Everything ready that is not a plain subscription or timer, through the base
        executor's own wait, until it has nothing left."""
        while True:
            try:
                handler, _, _ = self.wait_for_ready_callbacks(timeout_sec=0)
            except (TimeoutException, ShutdownException):
                return
            handler()
            handler.result()                # raises the callback's exception, if any
