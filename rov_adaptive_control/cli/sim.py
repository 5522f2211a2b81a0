"""`rov-sim`: the offline simulator's command line (run, compare)."""
import argparse
import sys
from pathlib import Path

from rov_adaptive_control.control.baselines import BASELINE_DESIGNS, BaselineConfig
from rov_adaptive_control.experiments.cli import add_experiment_commands
from rov_adaptive_control.control.laws import DESIGNS
from rov_adaptive_control.cli.plot import add_plot_command
from rov_adaptive_control.io.plots import path_error_figures, run_arrays
from rov_adaptive_control.control.safety_limits import SafetyLimits
from rov_adaptive_control.model.thrusters import capped
from rov_adaptive_control.model.vehicle_file import load_vehicle
from rov_adaptive_control.io.run_files import write_metrics, write_timeseries
from rov_adaptive_control.parameters.controller import ADAPTIVE_CONTROLLER, controller_config
from rov_adaptive_control.parameters.declaration import value_text
from rov_adaptive_control.parameters.flags import HELP_FORMATTER, Flag, add_flags, flag_values
from rov_adaptive_control.parameters.plant import PLANT_SIM, scenario as plant_scenario
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.sim.closed_loop import simulate

# Below this many samples a run finishes before a progress bar is worth drawing.
PROGRESS_MIN_STEPS = 1000


PLANT = PLANT_SIM.__getitem__
LAW = ADAPTIVE_CONTROLLER.__getitem__
# The scenario and law options, each the flag of a node parameter: same default, same rule.
SCENARIO_FLAGS = (
    Flag(PLANT("vehicle"), "--vehicle"),
    Flag(PLANT("path"), "--path"),
    Flag(PLANT("h_s"), "--h"),
    Flag(PLANT("duration_s"), "--duration"),
    Flag(PLANT("substeps"), "--substeps"),
    Flag(PLANT("noise"), "--noise"),
    Flag(PLANT("noise_scale"), "--noise-scale"),
    Flag(PLANT("seed"), "--seed"),
    Flag(PLANT("mass_events"), "--no-mass-events", switch="negate"),
    Flag(PLANT("thrusters"), "--thrusters"),
    Flag(PLANT("thruster_failures"), "--thruster-failures", metavar="NAME@T_S"),
    Flag(PLANT("initial_offset"), "--initial-offset",
         metavar=("X", "Y", "Z", "PHI", "THETA", "PSI")),
    Flag(PLANT("path_scale"), "--path-scale"),
    Flag(PLANT("path_speed_mps"), "--path-speed"),
    Flag(PLANT("waypoints_file"), "--waypoints", metavar="FILE"),
    Flag(PLANT("attitude"), "--attitude"),
    Flag(PLANT("current_mean_mps"), "--current", metavar=("N", "E", "D")),
    Flag(PLANT("current_sigma_mps"), "--current-sigma", broadcast=True),
    Flag(PLANT("current_time_constant_s"), "--current-time-constant"),
)
LAW_FLAGS = (
    Flag(LAW("K_p"), "--Kp", broadcast=True),
    Flag(LAW("K_v"), "--Kv", broadcast=True),
    Flag(LAW("M_lower"), "--M-lower"),
    Flag(LAW("gamma"), "--gamma"),
    Flag(LAW("tau2_rule"), "--tau2-rule"),
    Flag(LAW("projection_bound"), "--projection-bound"),
    Flag(LAW("sigma"), "--sigma"),
    Flag(LAW("dead_zone"), "--dead-zone"),
    Flag(LAW("enforce_sampling_conditions"), "--allow-unstable-gains", switch="negate"),
)
# The controller node's limits that act offline, where rov-sim's supervisor applies them as
# the node does: the saturation and the runaway bound of the estimates (the input ranges and
# the timeouts concern messages and wall time).
LIMIT_FLAGS = (
    Flag(LAW("use_applied_wrench"), "--applied-wrench"),
    Flag(LAW("tau_max"), "--tau-max", broadcast=True),
    Flag(LAW("max_estimate_deviation"), "--max-estimate-deviation"),
)
DESIGN_FLAG = Flag(LAW("design"), "--design", extra_choices=BASELINE_DESIGNS,
                   extra_help="or a non-adaptive baseline: " + ", ".join(BASELINE_DESIGNS))


def _add_scenario_arguments(parser):
    add_flags(parser, SCENARIO_FLAGS + LAW_FLAGS)
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--quiet", action="store_true", help="no progress bar or summary")


def scenario_from(args) -> Scenario:
    """The Scenario of the flags (ValueError naming the option of a bad value)."""
    scenario = plant_scenario(flag_values(SCENARIO_FLAGS, args))
    scenario.validate()
    return scenario


def controller_from(args, design: str):
    """The adaptive law's config from the flags, or a baseline's (PID, CT: its own tuning)."""
    if design in BASELINE_DESIGNS:
        return BaselineConfig(design=design)
    values = flag_values(LAW_FLAGS, args)
    values["design"] = LAW("design").validate(design)
    values["vehicle"] = LAW("vehicle").validate(args.vehicle)
    ADAPTIVE_CONTROLLER.check_relations(values)
    return controller_config(values)


def limits_from(args) -> SafetyLimits:
    """The supervisor's limits: the flags', the node's defaults for the rest; tau_max at
    most what the vehicle's thrusters can give, as the node caps it."""
    values = flag_values(LIMIT_FLAGS, args)
    values.pop("use_applied_wrench")
    return vehicle_limits(args.vehicle, values)


def vehicle_limits(vehicle: str, values: dict) -> SafetyLimits:
    """SafetyLimits of `values` (by name; the defaults for the rest) with tau_max at most
    the wrench the vehicle file's thrusters can give."""
    limits = SafetyLimits(**values)
    bound = load_vehicle(vehicle).wrench_bound()
    return SafetyLimits(**dict(values, tau_max=capped(limits.tau_max, bound)))


def _run_one(scenario, config, quiet: bool, label: str, limits=SafetyLimits(),
             applied_wrench: bool = True):
    law = config.build(scenario.h_s)
    if quiet or scenario.steps < PROGRESS_MIN_STEPS:
        return simulate(scenario, law, limits=limits, applied_wrench=applied_wrench)
    from tqdm import tqdm
    with tqdm(total=scenario.steps, desc=label, unit="sample", file=sys.stderr) as bar:
        return simulate(scenario, law, progress=lambda done, _total: bar.update(done - bar.n),
                        limits=limits, applied_wrench=applied_wrench)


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
                      args.design, limits_from(args),
                      LAW("use_applied_wrench").validate(args.applied_wrench == "on"))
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
    limits = vehicle_limits(scenario.vehicle, {})
    results = {d: _run_one(scenario, controller_from(args, d), args.quiet, d, limits)
               for d in DESIGNS}
    for design, result in results.items():
        _write_run(args.out / design, result)
    path_error_figures(args.out, {d: run_arrays(r) for d, r in results.items()},
                       results["DAC"].mass_event_times_s, prefix="compare_")
    header = (f"# DAC vs DAAC on {scenario.path}\n\nh = {scenario.h_s:g} s, "
              f"{scenario.duration_s:g} s, noise {'on' if scenario.noise else 'off'} "
              f"(scale {scenario.noise_scale:g}), seed {scenario.seed}, gamma "
              f"{value_text(args.gamma) if len(args.gamma) > 1 else f'{args.gamma[0]:g}'}, "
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
    run = commands.add_parser("run", help="one design on one scenario",
                              formatter_class=HELP_FORMATTER)
    DESIGN_FLAG.add_to(run)
    _add_scenario_arguments(run)
    add_flags(run, LIMIT_FLAGS)
    run.set_defaults(handler=command_run)
    compare = commands.add_parser("compare", help="DAC and DAAC on the same scenario and seed",
                                  formatter_class=HELP_FORMATTER)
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
