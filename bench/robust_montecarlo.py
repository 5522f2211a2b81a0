"""Monte Carlo of the robust-adaptation options on the paper mission (issue #4, item 7).

For DAC and DAAC (the paper's gains), each option of rov_adaptive_control.control.robust
(none, projection, sigma, dead zone, the best combination) and noise at 0.5x, 1x and 2x the
measurement-noise sigmas of docs/equations.md §3: N seeds each, through the process pool of
experiments.runner. Writes OUT/robust_montecarlo.json (rows and the table) and
OUT/robust_montecarlo.md. Results are written after every option, so a long run that is
stopped keeps what it finished.

    nice -n 19 python bench/robust_montecarlo.py --seeds 100 --out out/robust_mc
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

from rov_adaptive_control.experiments.runner import RunSpec, run_all
from rov_adaptive_control.control.robust import RobustAdaptation
from rov_adaptive_control.sim.scenario import Scenario
from rov_adaptive_control.control.config import ControllerConfig

# Chosen from pilot runs (DAAC, seeds 0-2, 1x and 2x noise): the estimates of the blocks stay
# near their true size (||U_i|| ~ 1e2) without noise, a projection radius of 50 keeps them
# there; sigma 1/s and |nu~| 0.6 are above the noise floor of the leakage and of nu~
# (p50 of |nu~| is ~0.3 at 1x noise, driven by K_p eta noise).
OPTIONS = {
    "best (projection 50 + sigma 1.0)": RobustAdaptation(projection_bound=50.0, sigma=1.0),
    "none": RobustAdaptation(),
    "projection 50": RobustAdaptation(projection_bound=50.0),
    "sigma 0.2": RobustAdaptation(sigma=0.2),
    "dead zone 0.6": RobustAdaptation(dead_zone=0.6),
}
DESIGNS = ("DAC", "DAAC")
NOISE_SCALES = (0.5, 1.0, 2.0)
P95_KEYS = ("rms_pos_m", "max_pos_m", "rms_att_rad", "ss_rms_pos_m")


def specs_for(option: str, robust, seeds, duration_s: float) -> list:
    return [RunSpec(Scenario(duration_s=duration_s, noise=True, noise_scale=scale, seed=seed),
                    ControllerConfig(design, robust=robust),
                    (("option", option), ("design", design), ("noise_scale", scale)))
            for design in DESIGNS for scale in NOISE_SCALES for seed in seeds]


def table(rows: list) -> list:
    """One entry per (option, design, noise_scale): runs, bounded fraction, p95 of P95_KEYS
    over the bounded runs, failing seeds with their divergence time."""
    out = []
    keys = dict.fromkeys((r["option"], r["design"], r["noise_scale"]) for r in rows)
    for option, design, scale in keys:
        group = [r for r in rows if (r["option"], r["design"], r["noise_scale"])
                 == (option, design, scale)]
        bounded = [r for r in group if r["bounded"]]
        entry = {"option": option, "design": design, "noise_scale": scale, "runs": len(group),
                 "bounded_fraction": len(bounded) / len(group),
                 "failing_seeds": [(r["seed"], r["diverged_at_s"]) for r in group
                                   if not r["bounded"]]}
        for key in P95_KEYS:
            values = np.array([r[key] for r in bounded if r[key] is not None], dtype=float)
            values = values[np.isfinite(values)]
            entry[f"p95_{key}"] = float(np.percentile(values, 95)) if values.size else None
        out.append(entry)
    return out


def markdown(entries: list, header: str) -> str:
    lines = [header, "", "| option | design | noise | runs | bounded | p95 RMS pos [m] | "
             "p95 max pos [m] | p95 RMS att [rad] | p95 steady RMS pos [m] | failing seeds "
             "(diverged at s) |", "|" + "---|" * 10]
    for e in entries:
        fails = ", ".join(f"{s} ({t:.1f})" for s, t in e["failing_seeds"][:12])
        if len(e["failing_seeds"]) > 12:
            fails += f", ... ({len(e['failing_seeds'])} in all)"
        cells = [e["option"], e["design"], f"{e['noise_scale']:g}x", str(e["runs"]),
                 f"{e['bounded_fraction']:.2f}"]
        cells += ["-" if e[f"p95_{k}"] is None else f"{e[f'p95_{k}']:.4g}" for k in P95_KEYS]
        cells.append(fails or "-")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=100, help="seeds 0 .. N-1 per cell")
    ap.add_argument("--duration", type=float, default=300.0, help="mission time, s")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    ap.add_argument("--out", type=Path, default=Path("out/robust_mc"))
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    seeds = range(args.seeds)
    rows = []
    start = time.monotonic()
    header = (f"# Robust adaptation Monte Carlo: paper mission, {args.duration:g} s, "
              f"h = 0.05 s, paper gains, {args.seeds} seeds per cell, noise on")
    for option, robust in OPTIONS.items():
        rows += run_all(specs_for(option, robust, seeds, args.duration), args.workers)
        entries = table(rows)
        options = {name: {"projection_bound": r.projection_bound, "sigma": r.sigma,
                          "dead_zone": r.dead_zone} for name, r in OPTIONS.items()}
        (args.out / "robust_montecarlo.json").write_text(json.dumps(
            {"duration_s": args.duration, "seeds": args.seeds, "options": options,
             "table": entries, "rows": rows}, indent=1, default=float))
        (args.out / "robust_montecarlo.md").write_text(markdown(entries, header))
        print(f"{option}: done after {time.monotonic() - start:.0f} s", flush=True)
    print(markdown(table(rows), header))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
