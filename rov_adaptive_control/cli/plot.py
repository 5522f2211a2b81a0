"""`rov-sim plot SOURCE`: the figures of one run from a recording (run.mcap, written by
`rov-mission --record` or `mcap_recorder`) or from an offline run's folder (timeseries.csv and
metrics.json of `rov-sim run`), drawn by rov_adaptive_control.io.plots.run_figures.

From a recording, of the vehicle in `--namespace NS` (/NS/rov/..., /NS/diagnostics; by
default the only vehicle recorded, the root namespace's /rov/... or a namespaced one;
several without --namespace: refused in one line), samples are joined on their stamps t_n: true state (ground truth), reference,
wrench and the controller's |U_i|; eta~ = eta - eta_r (angles wrapped, eq. (19)) and nu - v_r
as `rov-sim run` writes them; the mass-change times are those the plant reports in its
diagnostics (mass_events_applied).

A source without data (a folder without timeseries.csv or metrics.json, a recording without
a complete sample, a recording whose recorder was killed) is said in one line on stderr and
`rov-sim plot` exits EXIT_NO_DATA (3).

`rov-sim recover FILE.mcap` rewrites a recording whose recorder was killed (no summary) as a
complete file (io/recording.py:recover).

Registered by cli/sim.py's build_parser through add_plot_command(commands).
"""
from pathlib import Path

import numpy as np

from rov_adaptive_control.model.kinematics import pose_error, quaternion_to_euler
from rov_adaptive_control.io.plots import run_figures
from rov_adaptive_control.io.run_files import POSE_NAMES, VELOCITY_NAMES, WRENCH_NAMES, \
    read_timeseries

# rov-sim plot's exit code when the source holds nothing to plot.
EXIT_NO_DATA = 3


class NoData(Exception):
    """The source holds nothing to plot; the message says what is missing."""


# The vehicle's topics, relative: in its namespace (rov-mission --namespace NS --record
# records /NS/rov/...; the root namespace /rov/...).
TOPICS = ("rov/odometry/ground_truth", "rov/reference", "rov/wrench", "rov/controller/state",
          "diagnostics")


def vehicle_namespaces(topics) -> list:
    """The namespaces ('' for the root, else '/NS') of the vehicles whose ground truth is
    among `topics` (names of a recording's channels), sorted."""
    suffix = "/" + TOPICS[0]
    return sorted(t[:-len(suffix)] for t in topics if t.endswith(suffix))


def chosen_namespace(path, topics, namespace=None) -> str:
    """The namespace to plot of a recording holding `topics`: `namespace` (NS or /NS;
    NoData unless it holds a vehicle there), else the only one recorded; NoData naming
    them when there are several (or none)."""
    found = vehicle_namespaces(topics)
    shown = ", ".join(ns or "/ (root)" for ns in found)
    if namespace is not None:
        wanted = "/" + namespace.strip("/") if namespace.strip("/") else ""
        if wanted not in found:
            raise NoData(f"{path}: no vehicle in namespace {wanted or '/'} (its "
                         f"{TOPICS[0]}); recorded: {shown or 'none'}")
        return wanted
    if len(found) > 1:
        raise NoData(f"{path}: holds the vehicles of namespaces {shown}; choose one with "
                     "--namespace NS")
    return found[0] if found else ""


def _stamp_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _eta(pose) -> np.ndarray:
    """eta (6,) of a decoded geometry_msgs/Pose: NED position, m; zyx Euler angles, rad."""
    q = np.array([pose.orientation.w, pose.orientation.x, pose.orientation.y,
                  pose.orientation.z])
    p = pose.position
    return np.concatenate([[p.x, p.y, p.z], quaternion_to_euler(q / np.linalg.norm(q))])


def _vector6(linear, angular) -> np.ndarray:
    return np.array([linear.x, linear.y, linear.z, angular.x, angular.y, angular.z])


def _mass_event_times(text: str) -> tuple:
    """Times of "name@t_s,name@t_s" (the plant's mass_events_applied), s."""
    return tuple(float(item.rpartition("@")[2]) for item in text.split(",") if "@" in item)


def load_recording(path: Path, namespace: str = None) -> tuple:
    """(run dict for plots.run_figures, mass-change times s, design label) of a recording:
    of the vehicle in `namespace` (chosen_namespace: the only one recorded by default)."""
    from rov_adaptive_control.io.recording import (name_in_namespace, read_messages,
                                                   recorded_topics)

    ns = chosen_namespace(path, recorded_topics(path), namespace)
    truth_topic, ref_topic, wrench_topic, state_topic, diag_topic = topics = \
        tuple(name_in_namespace(t, ns or "/") for t in TOPICS)
    truth, ref, tau, U = {}, {}, {}, {}
    events, design = (), "run"
    for topic, _type, msg, _log_ns in read_messages(path, topics):
        if topic == truth_topic:
            truth[_stamp_ns(msg.header.stamp)] = (
                _eta(msg.pose.pose), _vector6(msg.twist.twist.linear, msg.twist.twist.angular))
        elif topic == ref_topic:
            ref[_stamp_ns(msg.header.stamp)] = (
                _eta(msg.pose.pose), _vector6(msg.twist.twist.linear, msg.twist.twist.angular))
        elif topic == wrench_topic:
            tau[_stamp_ns(msg.header.stamp)] = _vector6(msg.wrench.force, msg.wrench.torque)
        elif topic == state_topic:
            values = {kv.key: kv.value for kv in msg.values}
            # t_s is written with repr: the same float, hence the same stamp, as t_n = n h
            U[int(round(float(values["t_s"]) * 1e9))] = np.array(
                [float(v) for k, v in values.items() if k.startswith("U_norm[")])
            design = values["design"]
        else:
            for status in msg.status:
                values = {kv.key: kv.value for kv in status.values}
                if status.name == "plant_sim" and values.get("mass_events_applied"):
                    events = _mass_event_times(values["mass_events_applied"])
    stamps = sorted(set(truth) & set(ref) & set(tau) & set(U))
    if not stamps:
        raise NoData(f"{path}: no sample has ground truth, reference, wrench and "
                     "controller state (topics " + ", ".join(topics[:4]) + ")")
    eta = np.array([truth[s][0] for s in stamps])
    eta_r = np.array([ref[s][0] for s in stamps])
    run = {
        "t_s": np.array(stamps) * 1e-9,
        "eta": eta,
        "eta_r": eta_r,
        "eta_err": np.array([pose_error(a, b) for a, b in zip(eta, eta_r)]),
        "nu_minus_v_r": np.array([truth[s][1] - ref[s][1] for s in stamps]),
        "tau": np.array([tau[s] for s in stamps]),
        "U_norms": np.array([U[s] for s in stamps]),
    }
    return run, events, design


def load_run_folder(folder: Path) -> tuple:
    """(run dict, mass-change times s, design label) of an offline run's folder."""
    import json

    from rov_adaptive_control.sim.reference import WAYPOINTS, make_path

    missing = [name for name in ("timeseries.csv", "metrics.json")
               if not (folder / name).is_file()]
    if missing:
        raise NoData(f"{folder}: no {' and no '.join(missing)} (rov-sim run and rov-mission "
                     "write them at the end of a run)")
    cols = read_timeseries(folder / "timeseries.csv")
    if not len(cols.get("t_s", ())):
        raise NoData(f"{folder / 'timeseries.csv'}: no samples")
    metrics = json.loads((folder / "metrics.json").read_text())
    stack = lambda names: np.column_stack([cols[n] for n in names])  # noqa: E731
    n_blocks = sum(1 for name in cols if name.startswith("U_") and name.endswith("_norm"))
    run = {
        "t_s": cols["t_s"],
        "eta": stack(POSE_NAMES),
        "eta_r": stack([f"{n}_ref" for n in POSE_NAMES]),
        "eta_err": stack([f"err_{n}" for n in POSE_NAMES]),
        "nu_minus_v_r": stack([f"nu_minus_v_r_{n}" for n in VELOCITY_NAMES]),
        "tau": stack([f"tau_{n}" for n in WRENCH_NAMES]),
        "U_norms": stack([f"U_{k + 1}_norm" for k in range(n_blocks)]),
    }
    # a waypoints file's path has no mass events (ReferencePath's default)
    events = tuple(make_path(metrics["path"]).mass_event_times_s) \
        if metrics.get("mass_events") and metrics["path"] != WAYPOINTS else ()
    return run, events, metrics["design"]


def _load(source: Path, namespace: str = None) -> tuple:
    """(run, events, label, default output folder) of a source; NoData, ValueError."""
    if source.is_dir():
        if namespace is not None:
            raise ValueError(f"--namespace is for a recording; {source} is a run folder")
        return (*load_run_folder(source), source)
    if source.suffix == ".mcap" and source.is_file():
        from mcap.exceptions import McapError

        try:
            return (*load_recording(source, namespace),
                    source.with_name(source.stem + "_plots"))
        except McapError as exc:
            raise NoData(f"{source}: not a complete MCAP file ({type(exc).__name__}: {exc}); "
                         f"if its recorder was killed, `rov-sim recover {source}` first"
                         ) from None
    raise ValueError(f"{source}: expected a .mcap recording or a run folder with "
                     "timeseries.csv")


def command_plot(args) -> int:
    import sys

    try:
        run, events, label, default_out = _load(Path(args.source), args.namespace)
    except NoData as exc:
        print(f"rov-sim plot: {exc}", file=sys.stderr)
        return EXIT_NO_DATA
    written = run_figures(args.out or default_out, run, events, label)
    print(f"wrote {len(run['t_s'])} samples of {label} to "
          + ", ".join(str(p) for p in written))
    return 0


def command_recover(args) -> int:
    from rov_adaptive_control.io.recording import recover

    result = recover(args.recording, args.out)
    if not result["rewritten"]:
        print(f"{args.recording}: complete already (its summary reads); "
              + (f"copied to {result['path']}" if args.out else "left as it is"))
    else:
        print(f"wrote {result['path']}: {result['messages']} messages on {result['topics']} "
              f"topics; {result['lost_bytes']} bytes after the last whole record dropped")
    return 0


def add_plot_command(commands) -> None:
    """`plot` and `recover` on the subcommands of rov-sim."""
    recover = commands.add_parser(
        "recover", help="make a recording whose recorder was killed readable (rewrite its "
        "summary)")
    recover.add_argument("recording", type=Path, help="the .mcap file")
    recover.add_argument("--out", type=Path, default=None,
                         help="write the recovered file here (default: rewrite in place)")
    recover.set_defaults(handler=command_recover)
    plot = commands.add_parser("plot", help="figures of a recording (.mcap) or a run folder")
    plot.add_argument("source", help="run.mcap, or a folder with timeseries.csv, metrics.json")
    plot.add_argument("--out", type=Path, default=None,
                      help="output folder (default: the run folder, or <name>_plots/ beside "
                           "the recording)")
    plot.add_argument("--namespace", metavar="NS", default=None,
                      help="of a recording: the vehicle in namespace NS (rov-mission "
                      "--namespace NS --record); default: the only vehicle it holds (refused "
                      "when it holds several)")
    plot.set_defaults(handler=command_plot)
