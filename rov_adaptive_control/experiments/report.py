"""`rov-sim report`: every experiment, its tables and figures, and report.md, from seeds.

report.md measures the paper's three claims (1: DAC has smaller path errors than DAAC; 2: DAAC
goes unstable for other choices of K_p and K_v; 3: DAC stays stable at h of about 0.5 s where
DAAC does not) and states what the runs show, whichever way that comes out. Each claim is a
few compact tables (a K_p x K_v grid per h and noise setting, counts of unbounded runs, the h
sweep, the Monte Carlo medians) beside its figures; every number in report.md comes from the
runs of the same call.
"""
import time
from dataclasses import dataclass
from pathlib import Path

from rov_adaptive_control.control.baselines import BaselineConfig
from rov_adaptive_control.control.config import ControllerConfig
from rov_adaptive_control.experiments import figures, montecarlo, studies, sweep
from rov_adaptive_control.experiments.runner import default_workers, run_all
from rov_adaptive_control.experiments.tables import (BROKEN_MARK, markdown_table,
                                                     paired_outcomes, stability_cell,
                                                     stability_grid, unbounded_counts,
                                                     write_csv)
from rov_adaptive_control.io.plots import path_error_figures, run_arrays
from rov_adaptive_control.sim.closed_loop import simulate
from rov_adaptive_control.sim.scenario import Scenario

SUMMARY_COLUMNS = ("runs", "bounded_fraction", "rms_pos_m", "max_pos_m", "rms_att_rad",
                   "ss_rms_pos_m", "first_divergence_s", "satisfies_42_43")
MISSION_H_S = 0.05
CLAIM3_H_S = 0.5  # the paper's "h of about 0.5 s"; claim 3 is read at the nearest swept h
DESIGNS = sweep.ADAPTIVE_DESIGNS  # (DAC, DAAC): the designs the claims compare
STUDY_DESCRIPTIONS = {
    "gamma": "Gamma_i = gamma I (the paper's Gamma is I)",
    "m_lower": "M_lower = s diag(M_n) or the paper's (60); K_v = M_lower/h follows it",
    "noise_scale": "the measurement-noise standard deviations times s",
    "initial_offset": "eta(0) - eta_r(0)",
    "tau2_rule": "DAC's tau2 by eq. (32) ('paper') or always by (46) ('vertex')",
    "baselines": "PID and computed torque (CT) beside DAC and DAAC",
}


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


@dataclass(frozen=True)
class SweepResults:
    """The rows (one per run) and per-cell summaries of the h sweep and of the gain grid."""
    h_rows: list
    grid_rows: list
    h_summary: list
    grid_summary: list


def _fmt(value, unit="") -> str:
    if value is None or value != value:
        return "n/a"
    return f"{value:.4g}{unit}"


def _values(values, sep: str = ", ") -> str:
    """Distinct values, in first-seen order, joined by sep."""
    return sep.join(f"{v:g}" if isinstance(v, float) else str(v)
                    for v in dict.fromkeys(values))


def _cell(summary, **match):
    for s in summary:
        if all(s[k] == v for k, v in match.items()):
            return s
    return None


def _noises(summary) -> list:
    return list(dict.fromkeys(s["noise"] for s in summary))


def _condition_title(h_s, noise) -> str:
    return f"h = {h_s:g} s, noise {noise}"


def claim1(dist: dict, h_summary: list) -> tuple:
    """Claim 1 as (markdown, one-line result): DAC's and DAAC's Monte Carlo medians and
    bounded fractions, and their RMS position errors in the h sweep at MISSION_H_S."""
    comparisons = []  # (what, DAC value, DAAC value, the better one is "lower" | "higher")
    for key in ("rms_pos_m", "max_pos_m", "rms_att_rad"):
        a, b = dist["DAC"][key], dist["DAAC"][key]
        comparisons.append((f"Monte Carlo, median {key}", a and a["p50"], b and b["p50"],
                            "lower"))
    comparisons.append(("Monte Carlo, bounded fraction", dist["DAC"]["bounded_fraction"],
                        dist["DAAC"]["bounded_fraction"], "higher"))
    for noise in _noises(h_summary):
        a, b = (_cell(h_summary, choice="scaled", design=d, noise=noise, h_s=MISSION_H_S)
                for d in DESIGNS)
        if a is not None and b is not None:
            comparisons.append((f"h sweep, scaled gains, {_condition_title(MISSION_H_S, noise)}"
                                f", mean rms_pos_m", a["rms_pos_m"], b["rms_pos_m"], "lower"))
    rows = []
    for what, a, b, better in comparisons:
        if _fmt(a) == "n/a" or _fmt(b) == "n/a":
            ahead = "not comparable (no bounded run)"
        elif a == b:
            ahead = "equal"
        else:
            ahead = "DAC" if (a < b) == (better == "lower") else "DAAC"
        rows.append({"comparison": what, "DAC": _fmt(a), "DAAC": _fmt(b),
                     "smaller error or more bounded": ahead})
    tally = {k: sum(r["smaller error or more bounded"] == k for r in rows)
             for k in ("DAC", "DAAC", "equal")}
    result = (f"DAC ahead in {tally['DAC']} of {len(rows)} comparisons, DAAC in "
              f"{tally['DAAC']}, equal in {tally['equal']}, "
              f"{len(rows) - sum(tally.values())} not comparable")
    runs = dist["DAC"]["runs"]
    text = [
        "## Claim 1: DAC has smaller path errors than DAAC", "",
        f"Monte Carlo: h = {MISSION_H_S:g} s, noise on, {runs} seeds per design "
        f"(distributions in `montecarlo.md` and below); h sweep: mean over the bounded runs "
        f"of the cell (`sweep_h.md`). Medians and means are over bounded runs only.", "",
        markdown_table(rows),
        f"Result: {result}.", "",
        "![distributions](montecarlo_rms_pos.png)", ""]
    return "\n".join(text), result


def claim2(sweep_results: SweepResults, grid: sweep.SweepGrid) -> tuple:
    """Claim 2 as (markdown, one-line result): counts of unbounded runs inside and outside
    (42)-(43), DAC and DAAC paired run by run, and a K_p x K_v stability grid per condition."""
    keys = ("h_s", "noise")
    counts = unbounded_counts(sweep_results.grid_rows, DESIGNS, keys)
    count_rows = []
    for c in counts:
        row = {"h_s": c["h_s"], "noise": c["noise"],
               "gain pairs (hold / broken)": f"{c['pairs_hold']} / {c['pairs_broken']}"}
        for region in ("hold", "broken"):
            for d in DESIGNS:
                row[f"{d} unbounded, (42)-(43) {region}"] = (
                    f"{c[f'unbounded_{d}_{region}']} of {c[f'runs_{d}_{region}']}")
        count_rows.append(row)
    paired = paired_outcomes(sweep_results.grid_rows, DESIGNS, keys,
                             ("kp_mult", "kv_mult", "seed"))
    pair_columns = ("h_s", "noise", "conditions_42_43", "runs", "both_bounded",
                    "only_DAC_unbounded", "only_DAAC_unbounded", "both_unbounded")
    pair_headers = ("h_s", "noise", "(42)-(43)", "runs", "both bounded", "only DAC unbounded",
                    "only DAAC unbounded", "both unbounded")
    totals = {region: {k: sum(p[k] for p in paired if p["conditions_42_43"] == region)
                       for k in pair_columns[3:]} for region in ("hold", "broken")}
    result = "; ".join(
        f"(42)-(43) {region}: of {t['runs']} paired runs, DAAC alone is unbounded in "
        f"{t['only_DAAC_unbounded']}, DAC alone in {t['only_DAC_unbounded']}, both in "
        f"{t['both_unbounded']}" for region, t in totals.items() if t["runs"])
    text = [
        "## Claim 2: DAAC goes unstable for other choices of K_p and K_v", "",
        f"Gain grid K_p = a I/h, K_v = b M_lower/h, a in {_values(grid.kp_multiples)}, "
        f"b in {_values(grid.kv_multiples)}; (42)-(43) hold for a < 2 and b < 2 and are "
        f"not enforced. Unbounded runs per design (`sweep_grid.md`, `sweep_runs.csv`):", "",
        markdown_table(count_rows),
        "The same runs paired: DAC and DAAC with the same gains, h, noise and seed.", "",
        markdown_table(paired, pair_columns, pair_headers),
        f"Result: {result}.", "",
        f"Each cell below is DAC / DAAC: `ok` when every run is bounded, else the time of "
        f"the first divergence, with (k of n) when only k of the n runs diverge; "
        f"{BROKEN_MARK}: the gains break (42)-(43).", ""]
    for h_s in grid.grid_h_values:
        for noise in ("on" if n else "off" for n in grid.noise):
            text += [f"### {_condition_title(h_s, noise)}", "",
                     stability_grid(sweep_results.grid_summary, DESIGNS, grid.kp_multiples,
                                    grid.kv_multiples, h_s=h_s, noise=noise),
                     f"![stability map](stability_h{h_s:g}_noise_{noise}.png)", ""]
    return "\n".join(text), result


def _h_cell(summary) -> str:
    text = stability_cell(summary)
    return f"ok, {_fmt(summary['rms_pos_m'], ' m')}" if text == "ok" else text


def claim3(h_summary: list, grid: sweep.SweepGrid) -> tuple:
    """Claim 3 as (markdown, one-line result): the stability of both designs at every h of
    the sweep, with the scaled and the fixed gains, read at the h nearest CLAIM3_H_S."""
    h_claim = min(grid.h_values, key=lambda h: abs(h - CLAIM3_H_S))
    noises = _noises(h_summary)
    rows = []
    for choice in ("scaled", "fixed"):
        for h_s in grid.h_values:
            cells = {(d, n): _cell(h_summary, choice=choice, design=d, noise=n, h_s=h_s)
                     for n in noises for d in DESIGNS}
            flags = {c["satisfies_42_43"] for c in cells.values() if c is not None}
            row = {"gains": choice, "h_s": h_s,
                   "(42)-(43)": "/".join("hold" if f else "broken" for f in sorted(flags))}
            row.update({f"{d}, noise {n}": _h_cell(c) if c else "-"
                        for (d, n), c in cells.items()})
            rows.append(row)
    bounded = {}
    for d in DESIGNS:
        cells = [c for c in (_cell(h_summary, choice="scaled", design=d, noise=n, h_s=h_claim)
                             for n in noises) if c is not None]
        bounded[d] = (sum(c["bounded_runs"] for c in cells), sum(c["runs"] for c in cells))
    (dac_ok, dac_n), (daac_ok, daac_n) = bounded["DAC"], bounded["DAAC"]
    outcome = ("holds" if dac_ok == dac_n and daac_ok < daac_n else "does not hold")
    largest = {}
    for d in DESIGNS:
        cells = [s for s in h_summary if s["choice"] == "scaled" and s["design"] == d]
        failing = {s["h_s"] for s in cells if s["bounded_runs"] < s["runs"]}
        ok = [s["h_s"] for s in cells if s["h_s"] not in failing]
        largest[d] = f"{max(ok):g} s" if ok else "none"
    result = (f"at h = {h_claim:g} s with the scaled gains DAC is bounded in {dac_ok} of "
              f"{dac_n} runs, DAAC in {daac_ok} of {daac_n}: the claim {outcome} there; "
              f"largest h with every run bounded (scaled gains): "
              + ", ".join(f"{d} {v}" for d, v in largest.items()))
    text = [
        "## Claim 3: DAC stays stable at h of about 0.5 s where DAAC does not", "",
        f"h sweep (`sweep_h.md`): scaled gains K_p = I/h, K_v = M_lower/h; fixed gains "
        f"K_p = {1.0 / sweep.FIXED_GAINS_H_S:g} I, K_v = M_lower/{sweep.FIXED_GAINS_H_S:g} "
        f"at every h. A cell is `ok` and the mean RMS position error when every run is "
        f"bounded, else the first divergence, with (k of n) when only k of n runs diverge.",
        "", markdown_table(rows),
        f"Result: {result}.", "",
        "![h sweep](h_sweep.png)", ""]
    return "\n".join(text), result


def _describe(name: str, rows: list, design_key: str = "design") -> dict:
    """One row of the setup table: what the rows of one experiment ran."""
    return {"experiment": name, "runs": len(rows),
            "designs": _values(r[design_key] for r in rows),
            "h_s": _values(sorted(r["h_s"] for r in rows)),
            "noise": _values(r["noise"] for r in rows),
            "seeds": _values(sorted(r["seed"] for r in rows)),
            "duration_s": _values(r["duration_s"] for r in rows)}


def studies_overview(study_rows: list) -> str:
    """A markdown table of the studies: what each changes, its values, designs and runs."""
    rows = []
    for name in dict.fromkeys(r["study"] for r in study_rows):
        members = [r for r in study_rows if r["study"] == name]
        rows.append({"study": name, "what changes": STUDY_DESCRIPTIONS.get(name, "-"),
                     "values": _values((r["value"] for r in members), "; "),
                     "designs": _values(r["design"] for r in members),
                     "h_s": _values(sorted(r["h_s"] for r in members)),
                     "seeds": _values(sorted(r["seed"] for r in members)),
                     "runs": len(members)})
    return markdown_table(rows)


def _mission_runs(out_dir: Path, plan: ReportPlan) -> list:
    """The paper mission with both designs: its figures in out_dir, and one metrics row per
    design."""
    scenario = Scenario(duration_s=plan.mission_duration_s, h_s=MISSION_H_S, noise=True)
    results = {d: simulate(scenario, ControllerConfig(design=d).build(MISSION_H_S))
               for d in DESIGNS}
    path_error_figures(out_dir, {d: run_arrays(r) for d, r in results.items()},
                       results["DAC"].mass_event_times_s, prefix="mission_")
    return [{"design": d, "h_s": scenario.h_s, "noise": "on", "seed": scenario.seed,
             "duration_s": scenario.duration_s, **r.metrics} for d, r in results.items()]


def write_sweep(out_dir: Path, grid: sweep.SweepGrid, workers: int = None) -> SweepResults:
    """Run the h sweep and the K_p x K_v grid; write sweep_runs.csv, sweep_h.{csv,md},
    sweep_grid.{csv,md}, h_sweep.png and stability_h<h>_noise_<on|off>.png in out_dir."""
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
    return SweepResults(h_rows, grid_rows, h_summary, grid_summary)


def build_report(out_dir: Path, plan: ReportPlan = ReportPlan(), workers: int = None) -> Path:
    """Run every experiment of plan, write tables, figures and report.md; return its path."""
    plan.validate()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    timings = {}

    t = time.perf_counter()
    swept = write_sweep(out_dir, plan.grid, workers)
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
    study_rows = run_all(studies.study_specs(plan.study_plan), workers)
    study_summary = studies.summarize_studies(study_rows)
    write_csv(out_dir / "studies.csv", study_summary)
    study_md = []
    for name in dict.fromkeys(s["study"] for s in study_summary):
        figures.study_figure(out_dir / f"study_{name}.png", study_summary, name)
        rows = [s for s in study_summary if s["study"] == name]
        study_md += [f"### {name}", "", markdown_table(
            rows, ("value", "design", "runs", "bounded_fraction", "rms_pos_m", "max_pos_m",
                   "rms_att_rad", "U_norm_final", "first_divergence_s")),
            f"![{name}](study_{name}.png)", ""]
    timings["studies"] = time.perf_counter() - t

    t = time.perf_counter()
    mission_rows = _mission_runs(out_dir, plan)
    timings["mission"] = time.perf_counter() - t
    total = time.perf_counter() - started

    claims = [claim1(dist, swept.h_summary), claim2(swept, plan.grid),
              claim3(swept.h_summary, plan.grid)]
    setup = [_describe("h sweep", swept.h_rows), _describe("K_p x K_v grid", swept.grid_rows),
             _describe("Monte Carlo", mc_rows, "label"), _describe("studies", study_rows),
             _describe("paper mission", mission_rows)]
    workers_used = default_workers() if workers is None else workers
    text = [
        "# DAC vs DAAC: the paper's three claims, measured", "",
        f"Regenerate with `rov-sim report --out DIR{' --quick' if plan == QUICK_PLAN else ''}`."
        f" Paper mission; DAC's sampling conditions (42)-(43) are checked for every run but "
        f"not enforced. A run is unbounded from the sample at which it diverges; errors are "
        f"over bounded runs only.", "",
        "| claim | result |", "|---|---|",
        *(f"| {title} | {result} |" for title, (_, result) in zip(
            ("1: DAC has smaller path errors than DAAC",
             "2: DAAC goes unstable for other choices of K_p and K_v",
             "3: DAC stays stable at h of about 0.5 s where DAAC does not"), claims)),
        "", "## What ran", "", markdown_table(setup),
        "## The paper mission (analogues of Figs. 3 and 4)", "",
        f"h = {MISSION_H_S:g} s, noise on, seed {mission_rows[0]['seed']}, scaled gains, "
        f"Gamma = I.", "",
        markdown_table(mission_rows, ("design", "bounded", "diverged_at_s", "rms_pos_m",
                                      "max_pos_m", "rms_att_rad", "max_att_rad")),
        "![geometric path errors](mission_path_errors.png)", "",
        "![rate path errors](mission_rate_errors.png)", "",
        *(markdown for markdown, _ in claims),
        "## Monte Carlo with baselines", "",
        f"h = {MISSION_H_S:g} s, noise on, {len(plan.montecarlo_seeds)} seeds per controller; "
        f"percentiles over the bounded runs.", "",
        montecarlo.distributions_markdown(dist),
        "## Beyond the paper's settings", "", studies_overview(study_rows),
        *study_md,
        "## Files", "",
        "- `sweep_h.md` / `sweep_h.csv` and `sweep_grid.md` / `sweep_grid.csv`: every cell;",
        "- `sweep_runs.csv`: every sweep run; `studies.csv`; `montecarlo.json`.", "",
        "## Run time", "",
        f"Wall time of this report with {workers_used} workers: "
        + ", ".join(f"{k} {v:.0f} s" for k, v in timings.items()) + f"; total {total:.0f} s.",
        ""]
    path = out_dir / "report.md"
    path.write_text("\n".join(text))
    return path
