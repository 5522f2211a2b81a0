"""Real-time scheduling class and CPU affinity of a node process, where the OS permits them.

Read from the environment before rclpy starts, so that every thread the process starts
afterwards (the executor's, Fast DDS's receive, event and watchdog threads) inherits them:
  ROV_RT_PRIORITY   N (1-99): SCHED_FIFO at priority N; "rr:N": SCHED_RR; unset or "off":
                    the default policy (SCHED_OTHER);
  ROV_CPU_AFFINITY  a CPU list such as "1" or "0,1" or "0-1": the CPUs the process may use.
`rov-mission --rt-priority N [--rt-policy rr] [--cpus LIST]` sets them for the three loop
nodes (plant_sim, reference_path, adaptive_controller). Where the OS refuses (no
CAP_SYS_NICE and RLIMIT_RTPRIO below N, a container without the capability, a CPU not in the
process's cpuset) the process says why on stderr and runs on with what it has: the option
never stops a node. docs/benchmarks.md has its measured effect.
"""
import os
import resource

PRIORITY_VARIABLE = "ROV_RT_PRIORITY"
AFFINITY_VARIABLE = "ROV_CPU_AFFINITY"
POLICIES = {"fifo": os.SCHED_FIFO, "rr": os.SCHED_RR}


def parse_priority(text: str):
    """(policy name, priority) of ROV_RT_PRIORITY's value, or None for "" / "off";
    ValueError naming the value unless it is N or fifo:N or rr:N with N in 1..99."""
    text = text.strip().lower()
    if text in ("", "off"):
        return None
    policy, _, number = text.rpartition(":")
    policy = policy or "fifo"
    try:
        priority = int(number)
    except ValueError:
        priority = 0
    if policy not in POLICIES or not 1 <= priority <= 99:
        raise ValueError(f"{PRIORITY_VARIABLE}={text!r}: expected N, fifo:N or rr:N with "
                         "N in 1..99, or off")
    return policy, priority


def parse_cpus(text: str) -> set:
    """The CPU numbers of a list such as "1", "0,1" or "0-3"; ValueError naming the value."""
    cpus = set()
    try:
        for part in text.split(","):
            lo, _, hi = part.strip().partition("-")
            cpus.update(range(int(lo), int(hi or lo) + 1))
    except ValueError:
        cpus = set()
    if not cpus or min(cpus) < 0:
        raise ValueError(f"{AFFINITY_VARIABLE}={text!r}: expected a CPU list such as 1 or "
                         "0,1 or 0-1")
    return cpus


def apply_from_environment(environ=None) -> list:
    """Apply ROV_RT_PRIORITY and ROV_CPU_AFFINITY to this process; returns one line per
    setting asked for: what took effect, or why the OS refused it (ValueError for a
    malformed value)."""
    environ = os.environ if environ is None else environ
    lines = []
    wanted = parse_priority(environ.get(PRIORITY_VARIABLE, ""))
    cpus_text = environ.get(AFFINITY_VARIABLE, "").strip()
    cpus = parse_cpus(cpus_text) if cpus_text else None
    if cpus is not None:
        try:
            os.sched_setaffinity(0, cpus)
            lines.append(f"CPU affinity {sorted(os.sched_getaffinity(0))}")
        except OSError as exc:
            lines.append(f"CPU affinity {sorted(cpus)} refused by the OS ({exc}); running on "
                         f"CPUs {sorted(os.sched_getaffinity(0))}")
    if wanted is not None:
        policy, priority = wanted
        try:
            os.sched_setscheduler(0, POLICIES[policy], os.sched_param(priority))
            lines.append(f"real-time scheduling SCHED_{policy.upper()} priority {priority}")
        except OSError as exc:
            soft, _hard = resource.getrlimit(resource.RLIMIT_RTPRIO)
            lines.append(
                f"real-time scheduling SCHED_{policy.upper()} priority {priority} refused by "
                f"the OS ({exc}): it needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at least "
                f"{priority} (now {soft}; `ulimit -r`, /etc/security/limits.conf rtprio); "
                "running with the default policy")
    return lines


def lower_priority(increment: int) -> list:
    """Raise the nice value of every thread of this process by increment (0..19; the OS
    permits any process to lower its own priority) and return the threads' nice values.
    rov-mission does it for its monitor once the node processes are started (they do not
    inherit it): an observer of the loop, it then takes a core only when the loop's
    processes do not want it (docs/benchmarks.md has the measured effect)."""
    if not 0 <= increment <= 19:
        raise ValueError(f"nice increment {increment!r}: expected 0..19")
    values = []
    for tid in sorted(int(t) for t in os.listdir("/proc/self/task")):
        try:
            nice = os.getpriority(os.PRIO_PROCESS, tid)
            if increment:
                os.setpriority(os.PRIO_PROCESS, tid, min(19, nice + increment))
            values.append(os.getpriority(os.PRIO_PROCESS, tid))
        except OSError:
            continue                    # the thread ended meanwhile
    return values
