"""`rov-mission`: the Python stand-in for a launch file.

Starts plant_sim, reference_path and adaptive_controller as separate processes (each in its own
process group, ros/launcher.py) with the config files and the command-line values, runs the
mission monitor (ros/monitor.py: ground truth, reference, wrench and controller state), prints
progress, and at the end writes DIR/metrics.json (the keys of simulate(...).metrics, written
as rov-sim writes them), DIR/timeseries.csv (rov-sim run's columns, then the controller's
internals: `rov-sim plot DIR` draws it) and DIR/wrench.csv (n, t_s, tau X..N as published).
DIR/pids.json names the processes, DIR/<node>.log holds each node's output.

The scenario and design options are the flags of the nodes' parameters
(rov_adaptive_control.parameters): same defaults, same rules. Each value goes to every node
that declares that parameter: --h is h_s of all three nodes, --path the plant's and the
reference's path.

Deadline: rov-mission always ends. A cap on the whole run (--timeout; by default
default_timeout_s: STARTUP_ALLOWANCE_S, plus LOCKSTEP_S_PER_SAMPLE per sample in lock-step or
REALTIME_CAP_FACTOR x the duration in real time), and a no-progress watchdog: no sample 0
within STARTUP_ALLOWANCE_S, or no new sample for --stall-timeout s (wall), ends the run. Both
exit 4 with what the monitor holds (which stream the next sample waits for).

Exit codes: 0 finished; 2 bad arguments; 3 a node died (named on stderr); 4 a deadline passed
(the cap or the no-progress watchdog); 5 finished, but the monitor refused messages it cannot
read (a NaN or off-grid wrench, a bad state...: one line each on stderr, the first reason
again at the end; metrics and time series written); 6 the vehicle's state was lost
(plant_sim could not integrate it: pitch at +-90 deg or a non-finite state; its reason on
stderr); 7 ROS 2 (rclpy, domain_coordinator) or an extra is not installed (one line);
130 interrupted (SIGINT/SIGTERM). Every
child is stopped: SIGINT to its process group, SIGTERM after a deadline, SIGKILL after
another; a child also gets SIGTERM from the kernel when rov-mission dies (ros/launcher.py).
"""
import argparse
import contextlib
import json
import math
import os
import re
import signal
import sys
import time
from pathlib import Path

from rov_adaptive_control.model.vehicle_file import load_vehicle
from rov_adaptive_control.parameters.allocator import THRUSTER_ALLOCATOR
from rov_adaptive_control.parameters.common import (H_S, PATH, PATH_SCALE, PATH_SPEED, VEHICLE,
                                                    WAYPOINTS_FILE, path_source_rule)
from rov_adaptive_control.parameters.controller import ADAPTIVE_CONTROLLER
from rov_adaptive_control.parameters.declaration import value_text
from rov_adaptive_control.parameters.fault_relay import FAULT_RELAY
from rov_adaptive_control.parameters.flags import HELP_FORMATTER, Flag, add_flags, flag_values
from rov_adaptive_control.parameters.plant import PLANT_SIM, scenario as plant_scenario
from rov_adaptive_control.parameters.reference import REFERENCE_PATH
from rov_adaptive_control.parameters.taps import FOXGLOVE_BRIDGE, MCAP_RECORDER
from rov_adaptive_control.ros.commands import EXIT_NO_ROS, missing_dependency
from rov_adaptive_control.sim.plant import EXIT_STATE_LOST
from rov_adaptive_control.ros import profiling, scheduling, transport
from rov_adaptive_control.sim.warm_up import load_kernels

# name, module, parameters file, declarations of the three vehicle nodes
NODES = (
    ("plant_sim", "rov_adaptive_control.ros.nodes.plant", "plant_sim.yaml", PLANT_SIM),
    ("reference_path", "rov_adaptive_control.ros.nodes.reference", "reference_path.yaml",
     REFERENCE_PATH),
    ("adaptive_controller", "rov_adaptive_control.ros.nodes.controller",
     "adaptive_controller.yaml", ADAPTIVE_CONTROLLER),
)
FAULT_RELAY_NODE = ("fault_relay", "rov_adaptive_control.ros.nodes.fault_relay",
                    "fault_relay.yaml", FAULT_RELAY)
# With --thruster-allocator, between the controller's wrench and the plant's thrusters; it
# takes its parameters' defaults (no parameters file), the mission's vehicle and h.
THRUSTER_ALLOCATOR_NODE = ("thruster_allocator", "rov_adaptive_control.ros.nodes.allocator",
                           None, THRUSTER_ALLOCATOR)
# rov-mission's own nice increment in real time (--monitor-nice): the monitor yields a core
# to the loop, and still gets a quarter of a core beside two CPU-bound processes.
MONITOR_NICE = 5
# The nodes of the control loop: --rt-priority and --cpus apply to them.
LOOP_NODES = tuple(name for name, _, _, _ in NODES) + (THRUSTER_ALLOCATOR_NODE[0],)
# Parameters rclpy declares on every node, which --param may set too.
RCLPY_PARAMETERS = ("use_sim_time",)
MISSION_FLAGS = (
    Flag(ADAPTIVE_CONTROLLER["design"], "--design"),
    Flag(VEHICLE, "--vehicle"),
    Flag(PATH, "--path"),
    Flag(PATH_SCALE, "--path-scale"),
    Flag(PATH_SPEED, "--path-speed"),
    Flag(WAYPOINTS_FILE, "--waypoints", metavar="FILE"),
    Flag(H_S, "--h"),
    Flag(PLANT_SIM["duration_s"], "--duration"),
    Flag(PLANT_SIM["mode"], "--mode"),
    Flag(PLANT_SIM["noise"], "--noise"),
    Flag(PLANT_SIM["seed"], "--seed"),
    Flag(PLANT_SIM["mass_events"], "--mass-events"),
)
# With --fault-relay the plant re-publishes a lost sample this often, s.
RELAY_REPUBLISH_PERIOD_S = 0.05
# Domain ids that rmw maps to valid DDS ports on Linux (ROS 2 "The ROS_DOMAIN_ID").
DOMAIN_ID_RANGE = (0, 232)
EXIT_OK, EXIT_USAGE, EXIT_NODE_DIED, EXIT_DEADLINE, EXIT_BAD_MESSAGE, EXIT_INTERRUPTED = \
    0, 2, 3, 4, 5, 130
# The default deadline (wall s): the nodes' start and sample 0 (several numba-cached imports
# and DDS discovery on a loaded machine) ...
STARTUP_ALLOWANCE_S = 180.0
# ... then per lock-step sample (a floor of 20 samples/s; unloaded the loop runs ~400/s) ...
LOCKSTEP_S_PER_SAMPLE = 0.05
# ... or this many times the duration in real time.
REALTIME_CAP_FACTOR = 2.0
# In lock-step odometry n waits this long (wall s) for the plant's applied wrench of n-1
# when it comes first (the executor does not keep the plant's order of the two): the run
# then equals the offline one whatever the machine's load.
LOCKSTEP_APPLIED_WAIT_S = 5.0
# In real time the odometry gap that trips the controller's latched failsafe keeps its span
# in time whatever h: the default input_timeout_samples (3) is 0.15 s at the paper's h = 0.05 s
# but 30 ms at 100 Hz, shorter than the 40-130 ms scheduling stalls of a shared machine
# (docs/benchmarks.md), and one such stall then stops the vehicle for good.
REALTIME_INPUT_GAP_S = 0.15
# No new sample for this long (wall s) is no progress: above the plant's default
# wrench_timeout_s (30 s), after which a lock-step plant advances without a wrench.
STALL_TIMEOUT_S = 120.0


def realtime_input_timeout_samples(h_s: float) -> int:
    """input_timeout_samples of a real-time run at sampling period h_s (s): the samples in
    REALTIME_INPUT_GAP_S, and never fewer than the declaration's default."""
    default = ADAPTIVE_CONTROLLER["input_timeout_samples"].default
    return max(default, math.ceil(REALTIME_INPUT_GAP_S / h_s - 1e-9))


def default_timeout_s(duration_s: float, h_s: float, mode: str) -> float:
    """The cap on a run's wall time without --timeout, s (see the module docstring)."""
    if mode == "lockstep":
        return STARTUP_ALLOWANCE_S + round(duration_s / h_s) * LOCKSTEP_S_PER_SAMPLE
    return STARTUP_ALLOWANCE_S + REALTIME_CAP_FACTOR * duration_s


def find_config_dir() -> Path:
    """config/ of the source tree (editable install) or share/rov_adaptive_control/config."""
    here = Path(__file__).resolve().parent
    candidates = [here.parents[1] / "config",
                  Path(sys.prefix) / "share" / "rov_adaptive_control" / "config"]
    # colcon install: <install>/lib/python3.x/site-packages/rov_adaptive_control
    for parent in here.parents:
        candidates.append(parent / "share" / "rov_adaptive_control" / "config")
    for c in candidates:
        if (c / "plant_sim.yaml").is_file():
            return c
    raise FileNotFoundError("no config directory with plant_sim.yaml found")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rov-mission", description=__doc__.split("\n\n")[0],
                                 formatter_class=HELP_FORMATTER)
    add_flags(ap, MISSION_FLAGS)
    domain = ap.add_mutually_exclusive_group()
    domain.add_argument("--domain-id", type=int, default=None,
                        help=f"ROS_DOMAIN_ID of every process, {DOMAIN_ID_RANGE[0]} to "
                        f"{DOMAIN_ID_RANGE[1]} (default: the exported ROS_DOMAIN_ID; none "
                        "exported: a free one from domain_coordinator)")
    domain.add_argument("--isolated", action="store_true",
                        help="run in a free domain from domain_coordinator, even when "
                        "ROS_DOMAIN_ID is exported")
    ap.add_argument("--namespace", default="", metavar="NS",
                    help="run the vehicle's nodes (and the monitor, recorder and bridge) in "
                    "namespace NS: topics NS/rov/..., NS/clock, NS/diagnostics, so that "
                    "several vehicles share a domain (default: the root namespace, /rov/...)")
    ap.add_argument("--discovery-range", default="LOCALHOST",
                    help="ROS_AUTOMATIC_DISCOVERY_RANGE for every process")
    ap.add_argument("--loopback-only", choices=("on", "off"), default=None,
                    help="on: every process loads config/fastdds_loopback.xml (DDS on "
                    "127.0.0.1 only); off: Fast DDS's defaults, every interface (nodes on "
                    "several hosts; with --discovery-range SUBNET). A "
                    f"{transport.PROFILE_VARIABLE} of the environment wins over both "
                    f"(default: {transport.LOOPBACK_SWITCH} of the environment, else on)")
    ap.add_argument("--rt-priority", type=int, default=None, metavar="N",
                    help="run the three loop nodes with a real-time scheduling class at "
                    "priority N (1-99) where the OS permits it (else each node says why "
                    "and runs with the default policy) (default: the default policy)")
    ap.add_argument("--rt-policy", choices=tuple(scheduling.POLICIES), default="fifo",
                    help="the real-time class of --rt-priority")
    ap.add_argument("--cpus", default=None, metavar="LIST",
                    help="CPU affinity of the three loop nodes, e.g. 1 or 0,1 (default: "
                    "every CPU)")
    ap.add_argument("--monitor-nice", type=int, default=None, metavar="N",
                    help="raise the nice value of this process (the mission monitor, an "
                    "observer of the loop) by N, 0..19, once the nodes are started (they "
                    "keep the default), so that it takes a core only when the loop does "
                    f"not want it; 0: off (default: {MONITOR_NICE} in real time; 0 in "
                    "lock-step, where the loop runs as fast as its processes go and a "
                    "monitor that lagged behind would lose samples)")
    ap.add_argument("--out", default="out/mission", help="output directory")
    ap.add_argument("--config-dir", default=None,
                    help="directory of the nodes' yaml files (default: the package's "
                    "config)")
    ap.add_argument("--param", action="append", default=[], metavar="NODE:NAME:=VALUE",
                    help="extra parameter override, e.g. adaptive_controller:gamma:=[0.5]")
    ap.add_argument("--timeout", type=float, default=None,
                    help="cap on the run's wall time, s (default: the default cap, "
                    f"{STARTUP_ALLOWANCE_S:g} s + {LOCKSTEP_S_PER_SAMPLE:g} s per sample in "
                    f"lockstep, + {REALTIME_CAP_FACTOR:g} x duration in realtime)")
    ap.add_argument("--stall-timeout", type=float, default=STALL_TIMEOUT_S,
                    help="no-progress watchdog: end the run (exit 4) when no new sample came "
                    f"for this long, s (and no sample 0 within {STARTUP_ALLOWANCE_S:g} s)")
    ap.add_argument("--quiet", action="store_true",
                    help="print nothing but errors (no domain line, no progress lines)")
    ap.add_argument("--fault-relay", type=int, default=None, metavar="SEED",
                    help="put fault_relay (config/fault_relay.yaml, this seed) on the odometry "
                    "path; in lockstep the plant then re-publishes a lost sample every "
                    f"{RELAY_REPUBLISH_PERIOD_S * 1e3:g} ms (default: no relay)")
    ap.add_argument("--thruster-allocator", action="store_true",
                    help="allocate in a thruster_allocator node between /rov/wrench and the "
                    "plant's thrusters (the controller's allocate:=false, the plant's "
                    "thrusters:=true; needs a vehicle with thrusters; default: no node, "
                    "the controller allocates when the plant has thrusters:=true)")
    ap.add_argument("--record", metavar="FILE.mcap", default=None,
                    help="record every /rov topic, /clock and /diagnostics (rosbag2 MCAP) "
                    "(default: no recording)")
    ap.add_argument("--foxglove", metavar="PORT", type=int, nargs="?",
                    const=FOXGLOVE_BRIDGE["port"].default, default=None,
                    help="serve the topics live on ws://127.0.0.1:PORT (default: no live "
                    f"view; without PORT: {FOXGLOVE_BRIDGE['port'].default})")
    return ap


def parse_args(argv=None) -> argparse.Namespace:
    """The parsed options; args.values holds the flags' parameter values by name. Exit 2
    with the rule broken (naming the option) for a bad value."""
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        args.values = flag_values(MISSION_FLAGS, args)
        path_source_rule(args.values)
        for option, value, declaration in (
                ("--fault-relay", args.fault_relay, FAULT_RELAY["seed"]),
                ("--record", args.record, MCAP_RECORDER["output"]),
                ("--foxglove", args.foxglove, FOXGLOVE_BRIDGE["port"])):
            if value is not None:
                try:
                    declaration.validate(value)
                except ValueError as exc:
                    raise ValueError(f"{option}: {exc}") from None
        if args.thruster_allocator and \
                load_vehicle(args.values["vehicle"]).thrusters is None:
            raise ValueError(f"--thruster-allocator: the vehicle {args.values['vehicle']!r} "
                             "has no thrusters")
        for p in args.param:
            parse_override(p, fault_relay=args.fault_relay is not None,
                           allocator=args.thruster_allocator)
        if args.monitor_nice is None:
            args.monitor_nice = MONITOR_NICE if args.values["mode"] == "realtime" else 0
        if not 0 <= args.monitor_nice <= 19:
            raise ValueError(f"--monitor-nice {args.monitor_nice}: expected 0..19")
        if args.rt_priority is not None:
            scheduling.parse_priority(f"{args.rt_policy}:{args.rt_priority}")
        if args.cpus is not None:
            scheduling.parse_cpus(args.cpus)
        for option, value in (("--timeout", args.timeout),
                              ("--stall-timeout", args.stall_timeout)):
            if value is not None and not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{option} must be a finite number of seconds > 0, got "
                                 f"{value!r}")
        chosen_domain(args, os.environ)
        args.namespace = checked_namespace(args.namespace)
    except ValueError as exc:
        ap.error(str(exc))
    return args


def chosen_domain(args, environ) -> tuple:
    """(ROS_DOMAIN_ID, where it came from) of a mission: --domain-id; else the exported
    ROS_DOMAIN_ID unless --isolated; else (None, ...): take a free one from
    domain_coordinator. ValueError for a domain id out of range (either source)."""
    if args.domain_id is not None:
        domain, source = args.domain_id, "--domain-id"
    elif not args.isolated and environ.get("ROS_DOMAIN_ID", "").strip():
        text = environ["ROS_DOMAIN_ID"].strip()
        if not text.isdigit():
            raise ValueError(f"the exported ROS_DOMAIN_ID={text!r} is not a domain id")
        domain, source = int(text), "the exported ROS_DOMAIN_ID"
    else:
        return None, "a free one from domain_coordinator" + (
            " (--isolated)" if args.isolated else "")
    lo, hi = DOMAIN_ID_RANGE
    if not lo <= domain <= hi:
        raise ValueError(f"ROS_DOMAIN_ID {domain} from {source} is outside {lo}..{hi}")
    return domain, source


def parse_override(text: str, fault_relay: bool, allocator: bool = False) -> tuple:
    """(node, 'NAME:=VALUE') of a --param NODE:NAME:=VALUE; ValueError unless NODE is a node
    rov-mission starts and NAME one of its parameters."""
    nodes = {name: parameters for name, _, _, parameters in
             NODES + ((FAULT_RELAY_NODE,) if fault_relay else ())
             + ((THRUSTER_ALLOCATOR_NODE,) if allocator else ())}
    node, _, assignment = text.partition(":")
    name, sep, _value = assignment.partition(":=")
    if node not in nodes or not sep:
        raise ValueError(f"--param {text!r}: expected NODE:NAME:=VALUE with NODE one of "
                         f"{list(nodes)}")
    if name not in nodes[node] and name not in RCLPY_PARAMETERS:
        raise ValueError(f"--param {text!r}: {node} has no parameter {name!r}")
    return node, assignment


def handed_values(values: dict, parameters) -> list:
    """'name:=value' of each flag value (by parameter name) that `parameters` (a node's
    NodeParameters) declares: the same declaration, not only the same name. An unset value
    (None: the node's own default, as --path-speed left out) is not handed."""
    return [f"{flag.parameter.name}:={value_text(values[flag.parameter.name])}"
            for flag in MISSION_FLAGS
            if any(d is flag.parameter for d in parameters)
            and values[flag.parameter.name] is not None]


def namespace_remaps(namespace: str) -> list:
    """The --ros-args remapping rules that put a node into the vehicle's namespace: its
    namespace, and /clock (absolute in rclpy's time source) to the namespace's clock, so
    that two simulated vehicles in one domain each run on their own mission time. None for
    the root namespace."""
    if not namespace:
        return []
    return ["-r", f"__ns:={namespace}", "-r", "/clock:=clock"]


def checked_namespace(text: str) -> str:
    """'/vehicle2' of --namespace vehicle2 (or /vehicle2); '' for the root namespace;
    ValueError unless each segment is a ROS name (a letter, then letters, digits, _)."""
    stripped = text.strip().strip("/")
    segments = stripped.split("/") if stripped else []
    for segment in segments:
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", segment):
            raise ValueError(f"--namespace {text!r}: {segment!r} is not a ROS name (a letter, "
                             "then letters, digits or _)")
    return "/" + "/".join(segments) if segments else ""


def node_commands(args, config_dir: Path) -> dict:
    """{node name: argv} of the processes: each node gets its parameters file, then every
    flag value it declares, then what the mission itself needs, then the --param overrides."""
    taps = 1 + (args.record is not None)     # the monitor, and the recorder
    own = {
        # sample 0 waits for the monitor (and the recorder) as readers
        "plant_sim": [f"min_ground_truth_subscribers:={taps}",
                      f"min_odometry_subscribers:={taps}"],
        "reference_path": [],
        "adaptive_controller": [],
    }
    overrides = [parse_override(p, fault_relay=args.fault_relay is not None,
                                allocator=args.thruster_allocator) for p in args.param]
    if args.values["mode"] == "lockstep":
        # the first commands and states wait until their writers have matched every reader
        # of the whole run (ros/start_gate.py): the monitor's and recorder's were created
        # before the nodes, but a writer may match them later than they match it, and a
        # short lock-step run can be over by then
        recorder = int(args.record is not None)
        # the wrench's loop reader: the allocator, else the plant unless it takes thrusters
        plant_thrusters = any(node == "plant_sim" and a.replace(" ", "") == "thrusters:=true"
                              for node, a in overrides)
        loop_reader = int(args.thruster_allocator or not plant_thrusters)
        own["adaptive_controller"] += [f"min_wrench_subscribers:={loop_reader + taps}",
                                       f"min_state_subscribers:={taps}",
                                       f"applied_wrench_wait_s:={LOCKSTEP_APPLIED_WAIT_S!r}"]
        own["reference_path"] += [f"min_reference_subscribers:={taps}",
                                  f"min_window_subscribers:={1 + recorder}"]  # + controller
    else:
        own["adaptive_controller"].append(
            f"input_timeout_samples:={realtime_input_timeout_samples(args.values['h_s'])}")
    nodes = NODES
    if args.fault_relay is not None:
        own["plant_sim"] += [f"odometry_topic:={FAULT_RELAY['input_topic'].default}",
                             f"republish_period_s:={RELAY_REPUBLISH_PERIOD_S!r}"]
        own["fault_relay"] = [f"seed:={args.fault_relay}"]
        nodes = NODES + (FAULT_RELAY_NODE,)
    if args.thruster_allocator:
        own["plant_sim"].append("thrusters:=true")
        own["adaptive_controller"].append("allocate:=false")
        own["thruster_allocator"] = []
        nodes = nodes + (THRUSTER_ALLOCATOR_NODE,)
    for node, assignment in overrides:
        own[node].append(assignment)
    out = {}
    for name, module, yaml, parameters in nodes:
        argv = [sys.executable, "-m", module, "--ros-args", *namespace_remaps(args.namespace)]
        if yaml is not None:
            argv += ["--params-file", str(config_dir / yaml)]
        for assignment in handed_values(args.values, parameters) + own[name]:
            argv += ["-p", assignment]
        out[name] = argv
    return out


def loop_scheduling(args) -> dict:
    """The environment of the loop nodes for --rt-priority / --cpus (ros/scheduling.py)."""
    env = {}
    if args.rt_priority is not None:
        env[scheduling.PRIORITY_VARIABLE] = f"{args.rt_policy}:{args.rt_priority}"
    if args.cpus is not None:
        env[scheduling.AFFINITY_VARIABLE] = args.cpus
    return env


def run(args) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    config_dir = Path(args.config_dir) if args.config_dir else find_config_dir()
    with contextlib.ExitStack() as stack:
        domain, source = chosen_domain(args, os.environ)
        if domain is None:
            import domain_coordinator
            domain = stack.enter_context(domain_coordinator.domain_id())
        if not args.quiet:              # the first line: a shell that inspects the run needs it
            print(f"rov-mission: ROS_DOMAIN_ID={domain} ({source})", flush=True)
        os.environ["ROS_DOMAIN_ID"] = str(domain)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = args.discovery_range
        if args.loopback_only is not None:
            os.environ[transport.LOOPBACK_SWITCH] = args.loopback_only
        transport.select_profile(config_dir=config_dir)   # this process and the nodes
        return _run_in_domain(args, out, config_dir, int(domain))


def _run_in_domain(args, out: Path, config_dir: Path, domain: int) -> int:
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from rov_adaptive_control.io.run_files import write_metrics
    from rov_adaptive_control.ros.executor import LeanExecutor
    from rov_adaptive_control.ros.launcher import NodeProcesses
    from rov_adaptive_control.ros.monitor import MissionMonitor
    from rov_adaptive_control.ros.nodes.recorder import MissionTaps
    from rov_adaptive_control.ros.parameters import freeze_startup_objects

    stop = {"signal": None}

    def on_signal(signum, _frame):
        stop["signal"] = signum

    old_handlers = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    values = args.values
    children = NodeProcesses()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain,
               signal_handler_options=SignalHandlerOptions.NO)
    scenario = plant_scenario(PLANT_SIM.validate(values))
    executor = LeanExecutor(context=context)
    say = (lambda *_: None) if args.quiet else (lambda s: print(s, flush=True))
    where = {"namespace": args.namespace} if args.namespace else {}
    with transport.restricted_shared_memory():
        # the taps' readers before the monitor's parameter clients (ros/monitor.py)
        taps = MissionTaps(args.record, args.foxglove, context, executor, say, **where)
        monitor = MissionMonitor(scenario, values["design"], values["mode"], context=context,
                                 **where)
    freeze_startup_objects()
    executor.add_node(monitor)
    code = EXIT_OK
    profile = None
    try:
        env = dict(os.environ)
        loop_env = dict(env, **loop_scheduling(args))
        for name, argv in node_commands(args, config_dir).items():
            children.start(name, argv, loop_env if name in LOOP_NODES else env,
                           out / f"{name}.log")
        scheduling.lower_priority(args.monitor_nice)    # after the children: not theirs
        (out / "pids.json").write_text(json.dumps(
            {"rov-mission": os.getpid(), **{n: p.pid for n, p in children.procs.items()}}))
        say(f"rov-mission: {values['design']}, {scenario.path}, h = {scenario.h_s} s, "
            f"{scenario.duration_s} s, {values['mode']}, noise {args.noise}, seed "
            f"{scenario.seed}, ROS_DOMAIN_ID={domain}, namespace {args.namespace or '/'}, "
            f"logs in {out}")
        timeout_s = args.timeout if args.timeout is not None else default_timeout_s(
            scenario.duration_s, scenario.h_s, values["mode"])
        started = time.monotonic()
        wall_end = started + timeout_s
        progress, progress_wall = monitor.progress(), started
        last_print = 0.0
        told = False
        # ROV_PROFILE_DIR (ros/profiling.py): the monitor's spin too, written when it ends
        profile = profiling.profiled("MissionMonitor")
        profile.__enter__()
        while True:
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if monitor.progress() != progress:
                progress, progress_wall = monitor.progress(), now
            if monitor.refused and not told:
                told = True             # one line now, the count at the end
                print(f"rov-mission: the monitor refused {monitor.refusal_line()}; the run "
                      f"goes on, exit code {EXIT_BAD_MESSAGE} at its end", file=sys.stderr)
            if stop["signal"] is not None:
                print(f"rov-mission: interrupted ({signal.Signals(stop['signal']).name}), "
                      "stopping the nodes", file=sys.stderr)
                code = EXIT_INTERRUPTED
                break
            dead = children.dead()
            if dead:
                name, rc_ = dead[0]
                if name == "plant_sim" and rc_ == EXIT_STATE_LOST:
                    print(f"rov-mission: plant_sim ended the run: "
                          f"{state_lost_reason(out / (name + '.log'))}", file=sys.stderr)
                    code = EXIT_STATE_LOST
                    break
                print(f"rov-mission: node {name} died (exit code {rc_}); stopping the others. "
                      f"See {out / (name + '.log')}", file=sys.stderr)
                code = EXIT_NODE_DIED
                break
            if monitor.complete():
                break
            stalled = None
            if now > wall_end:
                stalled = f"deadline of {timeout_s} s passed"
            elif progress[0] < 0 and now - progress_wall > STARTUP_ALLOWANCE_S:
                stalled = f"no sample 0 within {STARTUP_ALLOWANCE_S:g} s (no progress)"
            elif progress[0] >= 0 and now - progress_wall > args.stall_timeout:
                stalled = f"no new sample for {args.stall_timeout:g} s (no progress)"
            if stalled:
                print(f"rov-mission: {stalled} at t = {monitor.sim_time_s():.2f} s; "
                      f"{monitor.held_line()}", file=sys.stderr)
                code = EXIT_DEADLINE
                break
            if time.monotonic() - last_print > 2.0:
                last_print = time.monotonic()
                say(monitor.progress_line())
    finally:
        if profile is not None:
            profile.__exit__(None, None, None)
        taps.close(drain=code == EXIT_OK)   # while the nodes run: their last messages get in
        children.stop()
        executor.shutdown(timeout_sec=5.0)
        monitor.destroy_node()
        rclpy.try_shutdown(context=context)
        for s, h in old_handlers.items():
            signal.signal(s, h)
    if code == EXIT_OK:
        metrics = monitor.metrics()
        write_metrics(out / "metrics.json", metrics)
        monitor.write_timeseries(out / "timeseries.csv")
        monitor.write_wrench_csv(out / "wrench.csv")
        say(monitor.progress_line())
        say(f"rov-mission: wrote {out / 'metrics.json'}, timeseries.csv, wrench.csv: "
            f"rms_pos_m = {metrics['rms_pos_m']:.4g} m, bounded = {metrics['bounded']}")
        if monitor.lost_samples:
            print(f"rov-mission: the monitor lost {monitor.lost_samples} samples (their ground "
                  "truth or reference never reached it: this process lagged on a loaded "
                  "machine); the metrics leave them out", file=sys.stderr)
        if monitor.refused:
            print(f"rov-mission: the monitor refused {monitor.refusal_line()}", file=sys.stderr)
            code = EXIT_BAD_MESSAGE
    return code


def state_lost_reason(log: Path) -> str:
    """plant_sim's line that says why the vehicle's state was lost, from its log."""
    try:
        lines = [line for line in log.read_text(errors="replace").splitlines()
                 if "vehicle state lost" in line]
    except OSError:
        lines = []
    return lines[-1].split("]: ", 1)[-1] if lines else f"vehicle state lost (see {log})"


def main(argv=None) -> int:
    args = parse_args(argv)
    load_kernels()                      # the monitor's, before the nodes run beside it
    try:
        return run(args)
    except FileNotFoundError as exc:
        print(f"rov-mission: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ModuleNotFoundError as exc:  # without ROS 2: one line, no traceback
        line = missing_dependency("rov-mission", exc)
        if not line:
            raise
        print(line, file=sys.stderr)
        return EXIT_NO_ROS


if __name__ == "__main__":
    sys.exit(main())
