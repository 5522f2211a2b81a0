"""The experiments' `rov-sim` subcommands: sweep, montecarlo, report.

Registered by cli/sim.py's build_parser through add_experiment_commands(commands).
"""
import time
from dataclasses import replace
from pathlib import Path

from rov_adaptive_control.control.baselines import BASELINE_DESIGNS
from rov_adaptive_control.experiments import figures, montecarlo, report, sweep, trials
from rov_adaptive_control.experiments.runner import dask_scheduler, default_workers, run_all
from rov_adaptive_control.experiments.tables import write_csv
from rov_adaptive_control.control.laws import DESIGNS

ALL_DESIGNS = DESIGNS + BASELINE_DESIGNS


def _add_common(parser) -> None:
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--workers", type=int, default=default_workers(),
                        help="worker processes (default: os.cpu_count())")


def command_sweep(args) -> int:
    grid = sweep.QUICK_GRID if args.quick else sweep.SweepGrid()
    changes = {k: tuple(v) if isinstance(v, list) else v for k, v in
               (("h_values", args.h), ("grid_h_values", args.grid_h), ("seeds", args.seeds),
                ("duration_s", args.duration), ("kp_multiples", args.kp_multiples),
                ("kv_multiples", args.kv_multiples)) if v is not None}
    grid = replace(grid, **changes)
    started = time.perf_counter()
    with dask_scheduler(args.scheduler):
        report.write_sweep(args.out, grid, args.workers)
    print(f"sweep done in {time.perf_counter() - started:.0f} s; "
          f"wrote {args.out}/sweep_h.md, sweep_grid.md, *.csv, h_sweep.png, stability_*.png")
    return 0


def command_montecarlo(args) -> int:
    from rov_adaptive_control.cli.sim import controller_from, scenario_from

    designs = ALL_DESIGNS if args.design == "all" else (args.design,)
    controllers = {d: controller_from(args, d) for d in designs}
    seeds = range(args.seed, args.seed + args.runs)
    started = time.perf_counter()
    rows = run_all(montecarlo.montecarlo_specs(scenario_from(args), controllers, seeds),
                   args.workers, args.scheduler)
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(args.out / "montecarlo_runs.csv", rows)
    dist = montecarlo.write_distributions(args.out, rows)
    figures.distribution_figure(args.out / "montecarlo_rms_pos.png", rows)
    print(montecarlo.distributions_markdown(dist))
    print(f"{len(rows)} runs in {time.perf_counter() - started:.0f} s; wrote {args.out}/"
          f"montecarlo.json, montecarlo.md, montecarlo_runs.csv, montecarlo_rms_pos.png")
    return 0


def command_report(args) -> int:
    started = time.perf_counter()
    plan = report.QUICK_PLAN if args.quick else report.ReportPlan()
    path = report.build_report(args.out, plan, args.workers)
    print(f"wrote {path} in {time.perf_counter() - started:.0f} s")
    return 0


def command_trials(args) -> int:
    plan = trials.QUICK_PLAN if args.quick else trials.TrialPlan()
    changes = {k: v for k, v in (("vehicle", args.vehicle), ("duration_s", args.duration),
                                 ("seeds", None if args.seeds is None
                                  else tuple(range(args.seeds))))
               if v is not None}
    plan = replace(plan, **changes)
    given = [("--quick", None) if args.quick else None] + [
        (flag, value) for flag, value in (("--vehicle", args.vehicle),
                                          ("--duration", args.duration),
                                          ("--seeds", args.seeds)) if value is not None]
    command = " ".join(["rov-sim trials --out", str(args.out)] + [
        flag if value is None else f"{flag} {value:g}" if isinstance(value, float)
        else f"{flag} {value}" for flag, value in filter(None, given)])
    started = time.perf_counter()
    path = trials.write_trials(args.out, plan, args.workers, command)
    print(f"wrote {path}, trials.csv, trial_rows.csv, gains.csv, gains_rows.csv, "
          f"trials_*.png in {time.perf_counter() - started:.0f} s")
    return 0


def _add_scheduler(parser) -> None:
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on this Dask distributed scheduler (e.g. tcp://host:8786) "
                             "instead of local worker processes; needs the 'dask' extra")


def add_experiment_commands(commands) -> None:
    """Add sweep, montecarlo and report to rov-sim's subparsers."""
    from rov_adaptive_control.cli.sim import _add_scenario_arguments

    s = commands.add_parser("sweep", help="DAC and DAAC over h and gain choices")
    _add_common(s)
    s.add_argument("--quick", action="store_true", help="tiny grid, short runs (tests)")
    s.add_argument("--h", type=float, nargs="+", help="sampling periods of the h sweep, s")
    s.add_argument("--grid-h", type=float, nargs="+", help="h of the K_p x K_v grid, s")
    s.add_argument("--kp-multiples", type=float, nargs="+", help="K_p = a I/h, values of a")
    s.add_argument("--kv-multiples", type=float, nargs="+",
                   help="K_v = b M_lower/h, values of b")
    s.add_argument("--seeds", type=int, nargs="+", help="noise seeds")
    s.add_argument("--duration", type=float, help="run length, s")
    _add_scheduler(s)
    s.set_defaults(handler=command_sweep)

    m = commands.add_parser("montecarlo", help="error distributions over N noise seeds")
    _add_scenario_arguments(m)  # brings --out and --seed (the first seed)
    m.add_argument("--workers", type=int, default=default_workers(),
                   help="worker processes (default: os.cpu_count())")
    m.add_argument("--design", choices=ALL_DESIGNS + ("all",), default="all")
    m.add_argument("--runs", type=int, default=20, help="number of seeds N")
    _add_scheduler(m)
    m.set_defaults(handler=command_montecarlo, noise="on")

    r = commands.add_parser("report", help="every experiment and report.md, from seeds")
    _add_common(r)
    r.add_argument("--quick", action="store_true", help="short runs, small grid (tests)")
    r.set_defaults(handler=command_report)

    t = commands.add_parser("trials", help="DAC, DAAC, PID, CT on a vehicle with thrusters: "
                                           "current, thruster limits, a failing thruster")
    _add_common(t)
    t.add_argument("--quick", action="store_true", help="2 seeds, 6 s runs (tests)")
    t.add_argument("--vehicle", help="vehicle file with thrusters (default bluerov2_heavy)")
    t.add_argument("--duration", type=float, help="run length, s (default 90)")
    t.add_argument("--seeds", type=int, help="number of seeds of the main table (default 20)")
    t.set_defaults(handler=command_trials)
