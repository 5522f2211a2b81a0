"""LeanExecutor: a single-threaded executor whose hot path is short.

On every wake rclpy's SingleThreadedExecutor gathers every entity of every node into a new
wait set and wraps each ready callback in a Task, all in Python. Here the wait set is built
once, and again only after the executor's guard condition fired: rclpy triggers it whenever
a node creates or destroys an entity and when a node is added or removed. Ready
subscriptions are taken and their callbacks called directly, then ready timers. Anything
else that is ready is handed to SingleThreadedExecutor and served exactly as before: a
service (the parameter services), a client, a guard condition, a waitable, a task, a
coroutine callback. Callbacks still run one at a time, in the spinning thread.
"""
import inspect

from rclpy.exceptions import InvalidHandle
from rclpy.executors import (ExternalShutdownException, ShutdownException,
                             SingleThreadedExecutor, TimeoutException)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.utilities import timeout_sec_to_nsec
from rclpy.waitable import NumberOfEntities


def _plain(entity) -> bool:
    """A coroutine callback needs rclpy's Task machinery: such an entity is not taken here."""
    return not inspect.iscoroutinefunction(entity.callback)


class LeanExecutor(SingleThreadedExecutor):
    """SingleThreadedExecutor that serves subscriptions and timers from a cached wait set."""

    def __init__(self, *, context=None):
        super().__init__(context=context)
        self._stale = True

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
        count = NumberOfEntities(len(subs), len(guards), len(timers), len(clients),
                                 len(services))
        for waitable in waitables:
            count += waitable.get_num_entities()
        wait_set = _rclpy.WaitSet(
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

    def spin_once(self, timeout_sec=None) -> None:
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
            wait_set.wait(timeout_sec_to_nsec(timeout_sec))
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

    @staticmethod
    def _take_and_call(sub) -> None:
        try:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
        except InvalidHandle:
            return                          # destroyed by a callback of this same wake
        if taken is None:
            return
        if sub._callback_type is Subscription.CallbackType.MessageOnly:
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
