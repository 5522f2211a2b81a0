"""`rov-sim report`: every experiment, its tables and figures, and report.md, from seeds.

The report states, for each of the paper's three claims, what the measurements show,
whichever way that comes out (the claims of the paper's Section VI, Conclusions).
"""
import time
from dataclasses import dataclass
from pathlib import Path

from rov_adaptive_control.control.baselines import BaselineConfig
from rov_adaptive_control.experiments import figures, montecarlo, studies, sweep
from rov_adaptive_control.experiments.runner import run_all
from rov_adaptive_control.experiments.tables import markdown_table, write_csv
from rov_adaptive_control.io.plots import path_error_figures, run_arrays
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.sim.closed_loop import simulate

SUMMARY_COLUMNS = ("runs", "bounded_fraction", "rms_pos_m", "max_pos_m", "rms_att_rad",
                   "ss_rms_pos_m", "first_divergence_s", "satisfies_42_43")
MISSION_H_S = 0.05


@dataclass(frozen=True)
class ReportPlan:
    """Everything the report runs. montecarlo_seeds: seeds of the Monte Carlo at h = 0.05 s."""
    grid: sweep.SweepGrid = sweep.SweepGrid()
    study_plan: studies.StudyPlan = studies.StudyPlan()
    montecarlo_seeds: tuple = tuple(range(20))
    mission_duration_s: float = 300.0

    def validate(self) -> None:
        self.grid.validate()
        self.study_plan.validate()
        if not self.montecarlo_seeds:
            raise ValueError(f"ReportPlan.montecarlo_seeds must be non-empty, "
                             f"got {self.montecarlo_seeds!r}")


QUICK_PLAN = ReportPlan(grid=sweep.QUICK_GRID, study_plan=studies.QUICK_PLAN,
                        montecarlo_seeds=(0, 1), mission_duration_s=8.0)


def _fmt(value, unit="") -> str:
    if value is None or value != value:
        return "n/a"
    return f"{value:.3g}{unit}"


def _cell(summary, **match):
    for s in summary:
        if all(s[k] == v for k, v in match.items()):
            return s
    return None


def claim1_text(dist: dict, h_summary: list) -> str:
    dac, daac = dist["DAC"], dist["DAAC"]
    lines = ["## Claim 1: DAC has smaller path errors than DAAC", ""]
    lines.append(f"Monte Carlo at h = {MISSION_H_S:g} s, noise on, {dac['runs']} seeds "
                 f"(`montecarlo.md`, ![distributions](montecarlo_rms_pos.png)):")
    evidence = []  # (agrees with the paper, why), one per comparison
    for key in ("rms_pos_m", "max_pos_m", "rms_att_rad"):
        a, b = dac[key], daac[key]
        if a is None or b is None:
            lines.append(f"- {key}: not comparable (a design has no bounded run).")
            continue
        evidence.append((a["p50"] < b["p50"], f"noise on, median {key}: DAC {_fmt(a['p50'])}, "
                                              f"DAAC {_fmt(b['p50'])}"))
        lines.append(f"- {key} p50 / p95: DAC {_fmt(a['p50'])} / {_fmt(a['p95'])}, "
                     f"DAAC {_fmt(b['p50'])} / {_fmt(b['p95'])}.")
    lines.append(f"- bounded fraction: DAC {dac['bounded_fraction']:.2f}, "
                 f"DAAC {daac['bounded_fraction']:.2f}.")
    if dac["bounded_fraction"] != daac["bounded_fraction"]:
        evidence.append((dac["bounded_fraction"] > daac["bounded_fraction"],
                         f"noise on, bounded fraction: DAC {dac['bounded_fraction']:.2f}, "
                         f"DAAC {daac['bounded_fraction']:.2f}"))
    for noise in ("off", "on"):
        cells = [(_cell(h_summary, choice="scaled", design=d, noise=noise, h_s=MISSION_H_S))
                 for d in ("DAC", "DAAC")]
        if all(cells):
            lines.append(f"- h sweep, scaled gains, noise {noise}: RMS position DAC "
                         f"{_fmt(cells[0]['rms_pos_m'], ' m')}, DAAC "
                         f"{_fmt(cells[1]['rms_pos_m'], ' m')}.")
            a, b = cells[0]["rms_pos_m"], cells[1]["rms_pos_m"]
            if noise == "off" and a is not None and b is not None and a == a and b == b:
                evidence.append((a < b, f"noise off, RMS position: DAC {_fmt(a, ' m')}, "
                                        f"DAAC {_fmt(b, ' m')}"))
    agreeing = [why for agrees, why in evidence if agrees]
    disagreeing = [why for agrees, why in evidence if not agrees]
    if agreeing and not disagreeing:
        verdict = "**agree** with the paper"
    elif disagreeing and not agreeing:
        verdict = "**do not agree** with the paper"
    else:
        verdict = "**partly agree** with the paper"
    lines += ["", f"Our measurements {verdict}."]
    if agreeing:
        lines.append("In favour of DAC: " + "; ".join(agreeing) + ".")
    if disagreeing:
        lines.append("In favour of DAAC (or equal): " + "; ".join(disagreeing) + ".")
    return "\n".join(lines) + "\n"


def claim2_text(grid_summary: list, grid) -> str:
    lines = ["## Claim 2: DAAC goes unstable for other choices of K_p and K_v", ""]
    for h in grid.grid_h_values:
        for noise in ("on" if n else "off" for n in grid.noise):
            cells = [s for s in grid_summary if s["h_s"] == h and s["noise"] == noise]
            inside = [s for s in cells if s["satisfies_42_43"]]
            n_in = len(inside) // 2
            unstable = {d: [s for s in inside if s["design"] == d and s["bounded_fraction"] < 1]
                        for d in ("DAC", "DAAC")}
            outside = {d: [s for s in cells if s["design"] == d and not s["satisfies_42_43"]
                           and s["bounded_fraction"] < 1] for d in ("DAC", "DAAC")}
            n_out = (len(cells) - len(inside)) // 2
            tag = f"h{h:g}_noise_{noise}"
            lines.append(f"- h = {h:g} s, noise {noise} (![map](stability_{tag}.png)): of "
                         f"{n_in} gain pairs inside (42)-(43), DAC is unbounded in "
                         f"{len(unstable['DAC'])}, DAAC in {len(unstable['DAAC'])}; of {n_out} "
                         f"outside, DAC in {len(outside['DAC'])}, DAAC in "
                         f"{len(outside['DAAC'])}.")
            for s in unstable["DAAC"]:
                lines.append(f"  - DAAC unbounded at K_p = {s['kp_mult']:g}/h, K_v = "
                             f"{s['kv_mult']:g} M_lower/h (bounded fraction "
                             f"{s['bounded_fraction']:.2f}, first divergence "
                             f"{_fmt(s['first_divergence_s'], ' s')}).")
    lines += ["", "Where DAAC is unbounded for gains that keep DAC bounded, the claim holds; "
              "the counts above say for how many of our gain pairs that happens."]
    return "\n".join(lines) + "\n"


def claim3_text(h_summary: list, grid) -> str:
    h_max = max(grid.h_values)
    lines = ["## Claim 3: DAC stays stable at h of about 0.5 s where DAAC does not", "",
             f"h sweep (`sweep_h.md`, ![h sweep](h_sweep.png)), at h = {h_max:g} s:"]
    for choice in ("scaled", "fixed"):
        for noise in ("off", "on"):
            cells = {d: _cell(h_summary, choice=choice, design=d, noise=noise, h_s=h_max)
                     for d in ("DAC", "DAAC")}
            if not all(cells.values()):
                continue
            parts = [f"{d} bounded fraction {c['bounded_fraction']:.2f}, first divergence "
                     f"{_fmt(c['first_divergence_s'], ' s')}, (42)-(43) "
                     f"{'hold' if c['satisfies_42_43'] else 'broken'}"
                     for d, c in cells.items()]
            lines.append(f"- {choice} gains, noise {noise}: " + "; ".join(parts) + ".")
    for design in ("DAC", "DAAC"):
        for noise in ("off", "on"):
            cells = [s for s in h_summary if s["choice"] == "scaled" and s["design"] == design
                     and s["noise"] == noise]
            ok = sorted(s["h_s"] for s in cells if s["bounded_fraction"] == 1.0)
            failing = sorted(s["h_s"] for s in cells if s["bounded_fraction"] < 1.0)
            lines.append(f"- {design}, scaled gains, noise {noise}: bounded in every run for h "
                         f"in {ok} s; unbounded in some run for h in {failing} s.")
    dac = [_cell(h_summary, choice="scaled", design="DAC", noise=n, h_s=h_max) for n in ("off", "on")]
    daac = [_cell(h_summary, choice="scaled", design="DAAC", noise=n, h_s=h_max) for n in ("off", "on")]
    dac_ok = all(c is None or c["bounded_fraction"] == 1.0 for c in dac)
    daac_ok = all(c is None or c["bounded_fraction"] == 1.0 for c in daac)
    verdict = ("**agree**: DAC is bounded and DAAC is not" if dac_ok and not daac_ok else
               "**do not agree**: " + ("both stay bounded" if dac_ok else
                                       "DAC is not bounded in every run either"
                                       if not daac_ok else "DAC fails, DAAC does not"))
    lines += ["", f"At h = {h_max:g} s with the scaled gains our measurements {verdict}."]
    return "\n".join(lines) + "\n"


def _mission_figures(out_dir: Path, plan: ReportPlan) -> list:
    scenario = Scenario(duration_s=plan.mission_duration_s, h_s=MISSION_H_S, noise=True)
    results = {d: simulate(scenario, ControllerConfig(design=d).build(MISSION_H_S))
               for d in ("DAC", "DAAC")}
    return path_error_figures(out_dir, {d: run_arrays(r) for d, r in results.items()},
                              results["DAC"].mass_event_times_s, prefix="mission_")


def write_sweep(out_dir: Path, grid: sweep.SweepGrid, workers: int = None) -> tuple:
    """Run the h sweep and the K_p x K_v grid; write sweep_runs.csv, sweep_h.{csv,md},
    sweep_grid.{csv,md}, h_sweep.png and stability_h<h>_noise_<on|off>.png in out_dir.
    Returns (h_summary, grid_summary)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    h_rows = run_all(sweep.h_sweep_specs(grid), workers)
    grid_rows = run_all(sweep.gain_grid_specs(grid), workers)
    h_summary = sweep.summarize_h_sweep(h_rows)
    grid_summary = sweep.summarize_grid(grid_rows)
    write_csv(out_dir / "sweep_runs.csv", h_rows + grid_rows)
    write_csv(out_dir / "sweep_h.csv", h_summary)
    write_csv(out_dir / "sweep_grid.csv", grid_summary)
    (out_dir / "sweep_h.md").write_text(markdown_table(h_summary, sweep.H_KEYS + SUMMARY_COLUMNS))
    (out_dir / "sweep_grid.md").write_text(
        markdown_table(grid_summary, sweep.GRID_KEYS + SUMMARY_COLUMNS))
    figures.h_sweep_figure(out_dir / "h_sweep.png", h_summary)
    for h in grid.grid_h_values:
        for noise in ("on" if n else "off" for n in grid.noise):
            figures.stability_maps(out_dir / f"stability_h{h:g}_noise_{noise}.png",
                                   grid_summary, h, noise, grid.kp_multiples,
                                   grid.kv_multiples)
    return h_summary, grid_summary


def build_report(out_dir: Path, plan: ReportPlan = ReportPlan(), workers: int = None) -> Path:
    """Run every experiment of plan, write tables, figures and report.md; return its path."""
    plan.validate()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    timings = {}

    t = time.perf_counter()
    h_summary, grid_summary = write_sweep(out_dir, plan.grid, workers)
    timings["sweep"] = time.perf_counter() - t

    t = time.perf_counter()
    controllers = {"DAC": ControllerConfig(design="DAC"), "DAAC": ControllerConfig(design="DAAC"),
                   "PID": BaselineConfig(design="PID"), "CT": BaselineConfig(design="CT")}
    scenario = Scenario(duration_s=plan.mission_duration_s, h_s=MISSION_H_S, noise=True)
    mc_rows = run_all(montecarlo.montecarlo_specs(scenario, controllers, plan.montecarlo_seeds),
                      workers)
    dist = montecarlo.write_distributions(out_dir, mc_rows)
    figures.distribution_figure(out_dir / "montecarlo_rms_pos.png", mc_rows)
    timings["montecarlo"] = time.perf_counter() - t

    t = time.perf_counter()
    study_summary = studies.summarize_studies(run_all(studies.study_specs(plan.study_plan), workers))
    write_csv(out_dir / "studies.csv", study_summary)
    study_names = list(dict.fromkeys(s["study"] for s in study_summary))
    study_md = []
    for name in study_names:
        figures.study_figure(out_dir / f"study_{name}.png", study_summary, name)
        rows = [s for s in study_summary if s["study"] == name]
        study_md.append(f"### {name}\n\n![{name}](study_{name}.png)\n\n" + markdown_table(
            rows, ("value", "design", "runs", "bounded_fraction", "rms_pos_m", "max_pos_m",
                   "rms_att_rad", "U_norm_final", "first_divergence_s")))
    timings["studies"] = time.perf_counter() - t

    t = time.perf_counter()
    _mission_figures(out_dir, plan)
    timings["mission"] = time.perf_counter() - t
    total = time.perf_counter() - started

    g = plan.grid
    text = [
        "# DAC vs DAAC: what our measurements show", "",
        f"Regenerate with `rov-sim report --out DIR{' --quick' if plan == QUICK_PLAN else ''}`. "
        f"Paper mission, {g.duration_s:g} s per sweep run, h in {list(g.h_values)} s, "
        f"noise seeds {list(g.seeds)}; gains checked against DAC's (42)-(43) but not "
        f"enforced. Errors are means over the bounded runs of a cell.", "",
        "## The paper mission (analogues of Figs. 3 and 4)", "",
        f"h = {MISSION_H_S:g} s, noise on, seed 0, scaled gains, Gamma = I.", "",
        "![geometric path errors](mission_path_errors.png)", "",
        "![rate path errors](mission_rate_errors.png)", "",
        claim1_text(dist, h_summary), claim2_text(grid_summary, g), claim3_text(h_summary, g),
        "## Monte Carlo with baselines", "", montecarlo.distributions_markdown(dist),
        "## Beyond the paper's settings", "", studies.__doc__.strip(), "",
        "\n".join(study_md),
        "## Tables", "", "- `sweep_h.md` / `sweep_h.csv`: the h sweep per cell;",
        "- `sweep_grid.md` / `sweep_grid.csv`: the K_p x K_v grid per cell;",
        "- `sweep_runs.csv`: every run; `studies.csv`; `montecarlo.json`.", "",
        "## Run time", "",
        "Wall time of this report: " + ", ".join(f"{k} {v:.0f} s" for k, v in timings.items())
        + f"; total {total:.0f} s.", ""]
    path = out_dir / "report.md"
    path.write_text("\n".join(text))
    return path
