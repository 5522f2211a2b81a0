"""`rov-sim`: the offline simulator's command line (run, compare)."""
import argparse
import sys
from pathlib import Path

import numpy as np

from rov_adaptive_control.control.baselines import BASELINE_DESIGNS, BaselineConfig
from rov_adaptive_control.experiments.cli import add_experiment_commands
from rov_adaptive_control.control.gains import TAU2_RULES
from rov_adaptive_control.control.laws import DESIGNS
from rov_adaptive_control.cli.plot import add_plot_command
from rov_adaptive_control.io.plots import path_error_figures, run_arrays
from rov_adaptive_control.sim.reference import PATH_NAMES
from rov_adaptive_control.control.robust import RobustAdaptation
from rov_adaptive_control.io.run_files import write_metrics, write_timeseries
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.model.vehicle import PAPER_M_LOWER

# Below this many samples a run finishes before a progress bar is worth drawing.
PROGRESS_MIN_STEPS = 1000


def _vector6(values, name):
    if values is None:
        return None
    if len(values) == 1:
        return np.full(6, values[0])
    if len(values) != 6:
        raise SystemExit(f"--{name} takes 1 or 6 numbers, got {len(values)}")
    return np.array(values)


def _add_scenario_arguments(parser):
    parser.add_argument("--path", choices=PATH_NAMES, default="paper_mission")
    parser.add_argument("--h", type=float, default=0.05, help="sampling period h, s")
    parser.add_argument("--duration", type=float, default=300.0, help="run length, s")
    parser.add_argument("--substeps", type=int, default=10, help="RK4 substeps per sample")
    parser.add_argument("--noise", choices=("off", "on"), default="off")
    parser.add_argument("--noise-scale", type=float, default=1.0,
                        help="multiplies the note's measurement-noise sigmas")
    parser.add_argument("--seed", type=int, default=0, help="noise seed")
    parser.add_argument("--no-mass-events", action="store_true",
                        help="keep the nominal masses (no pick-up at A', no deposit at B')")
    parser.add_argument("--initial-offset", type=float, nargs=6, default=[0.0] * 6,
                        metavar=("X", "Y", "Z", "PHI", "THETA", "PSI"),
                        help="eta(0) - eta_r(0), m and rad")
    parser.add_argument("--Kp", type=float, nargs="+", help="K_p diagonal, 1/s (default I/h)")
    parser.add_argument("--Kv", type=float, nargs="+",
                        help="K_v diagonal, N s/m and N m s/rad (default M_lower/h)")
    parser.add_argument("--M-lower", type=float, nargs=6, default=list(PAPER_M_LOWER),
                        help="lower bound of M, kg and kg m^2 (eq. (60))")
    parser.add_argument("--gamma", type=float, default=1.0, help="Gamma_i = gamma I")
    parser.add_argument("--tau2-rule", choices=TAU2_RULES, default="paper")
    parser.add_argument("--projection-bound", type=float, default=None,
                        help="robust adaptation: radius of ||U_i - U_i(0)||_F (default off)")
    parser.add_argument("--sigma", type=float, default=0.0,
                        help="robust adaptation: leakage towards U(0), 1/s (default 0, off)")
    parser.add_argument("--dead-zone", type=float, default=0.0,
                        help="robust adaptation: no update while |nu~| is below this "
                        "(default 0, off)")
    parser.add_argument("--allow-unstable-gains", action="store_true",
                        help="run DAC even when its gains break (42)-(43)")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--quiet", action="store_true", help="no progress bar or summary")


def scenario_from(args) -> Scenario:
    return Scenario(path=args.path, duration_s=args.duration, h_s=args.h,
                    substeps=args.substeps, noise=args.noise == "on",
                    noise_scale=args.noise_scale, seed=args.seed,
                    mass_events=not args.no_mass_events,
                    initial_offset=tuple(args.initial_offset))


def controller_from(args, design: str):
    """The adaptive law's config from the flags, or a baseline's (PID, CT: its own tuning)."""
    if design in BASELINE_DESIGNS:
        return BaselineConfig(design=design)
    return ControllerConfig(design=design, K_p=_vector6(args.Kp, "Kp"),
                            K_v=_vector6(args.Kv, "Kv"), M_lower=tuple(args.M_lower),
                            gamma=args.gamma, tau2_rule=args.tau2_rule,
                            enforce_sampling_conditions=not args.allow_unstable_gains,
                            robust=RobustAdaptation(args.projection_bound, args.sigma,
                                                    args.dead_zone))


def _run_one(scenario, config, quiet: bool, label: str):
    law = config.build(scenario.h_s)
    if quiet or scenario.steps < PROGRESS_MIN_STEPS:
        return simulate(scenario, law)
    from tqdm import tqdm
    with tqdm(total=scenario.steps, desc=label, unit="sample", file=sys.stderr) as bar:
        return simulate(scenario, law, progress=lambda done, _total: bar.update(done - bar.n))


def _write_run(out_dir: Path, result) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    write_metrics(out_dir / "metrics.json", result.metrics)
    write_timeseries(out_dir / "timeseries.csv", result)
    path_error_figures(out_dir, {result.metrics["design"]: run_arrays(result)},
                       result.mass_event_times_s)


def _summary_line(metrics: dict) -> str:
    state = "bounded" if metrics["bounded"] else f"DIVERGED at {metrics['diverged_at_s']:g} s"
    return (f"{metrics['design']}: {state}; RMS position {metrics['rms_pos_m']:.4g} m, "
            f"RMS attitude {metrics['rms_att_rad']:.4g} rad, steady-state RMS position "
            f"{metrics['ss_rms_pos_m']:.4g} m; {metrics['steps']} samples in "
            f"{metrics['wall_time_s']:.1f} s ({metrics['real_time_factor']:.0f}x real time)")


def command_run(args) -> int:
    result = _run_one(scenario_from(args), controller_from(args, args.design), args.quiet,
                      args.design)
    _write_run(args.out, result)
    if not args.quiet:
        print(_summary_line(result.metrics))
        print(f"wrote {args.out}/metrics.json, timeseries.csv, path_errors.png, rate_errors.png")
    return 0


COMPARISON_ROWS = (("bounded", "bounded"), ("rms_pos_m", "RMS position error [m]"),
                   ("max_pos_m", "max position error [m]"),
                   ("rms_att_rad", "RMS attitude error [rad]"),
                   ("max_att_rad", "max attitude error [rad]"),
                   ("rms_nu_vr_err", "RMS norm of nu - v_r"), ("rms_nu_err", "RMS norm of nu~"),
                   ("ss_rms_pos_m", "steady-state RMS position error [m]"),
                   ("ss_rms_att_rad", "steady-state RMS attitude error [rad]"),
                   ("ss_max_pos_m", "steady-state max position error [m]"))


def comparison_table(metrics_by_design: dict) -> str:
    """A markdown table with one column per design."""
    designs = list(metrics_by_design)
    lines = ["| metric | " + " | ".join(designs) + " |", "|---|" + "---|" * len(designs)]
    for key, label in COMPARISON_ROWS:
        cells = []
        for design in designs:
            value = metrics_by_design[design][key]
            cells.append(str(value) if isinstance(value, bool) else f"{value:.4g}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def command_compare(args) -> int:
    scenario = scenario_from(args)
    results = {d: _run_one(scenario, controller_from(args, d), args.quiet, d) for d in DESIGNS}
    for design, result in results.items():
        _write_run(args.out / design, result)
    path_error_figures(args.out, {d: run_arrays(r) for d, r in results.items()},
                       results["DAC"].mass_event_times_s, prefix="compare_")
    header = (f"# DAC vs DAAC on {scenario.path}\n\nh = {scenario.h_s:g} s, "
              f"{scenario.duration_s:g} s, noise {'on' if scenario.noise else 'off'} "
              f"(scale {scenario.noise_scale:g}), seed {scenario.seed}, gamma {args.gamma:g}, "
              f"tau2 rule {args.tau2_rule}.\n\n")
    table = comparison_table({d: r.metrics for d, r in results.items()})
    (args.out / "comparison.md").write_text(header + table)
    if not args.quiet:
        for result in results.values():
            print(_summary_line(result.metrics))
        print(table)
        print(f"wrote {args.out}/comparison.md, compare_path_errors.png, compare_rate_errors.png")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rov-sim", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="one design on one scenario")
    run.add_argument("--design", choices=DESIGNS + BASELINE_DESIGNS, default="DAC",
                     help="adaptive law (DAC, DAAC) or non-adaptive baseline (PID, CT)")
    _add_scenario_arguments(run)
    run.set_defaults(handler=command_run)
    compare = commands.add_parser("compare", help="DAC and DAAC on the same scenario and seed")
    _add_scenario_arguments(compare)
    compare.set_defaults(handler=command_compare)
    add_experiment_commands(commands)
    add_plot_command(commands)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except ValueError as error:
        print(f"rov-sim: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
