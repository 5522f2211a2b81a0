"""Aggregating rows of runner.run_all over seeds, and writing them as CSV and markdown."""
import csv
import math
from pathlib import Path

import numpy as np

# Per-cell summaries: errors over the bounded seeds only (an unbounded run's errors up to
# its divergence say nothing about tracking), and the earliest divergence time.
ERROR_KEYS = ("rms_pos_m", "max_pos_m", "rms_att_rad", "max_att_rad", "ss_rms_pos_m")


def _finite(values) -> list:
    return [float(v) for v in values
            if v is not None and isinstance(v, (int, float)) and math.isfinite(v)]


def aggregate(rows: list, keys: tuple) -> list:
    """One summary per distinct value of keys (in first-seen order), over its seeds.

    Each summary: the keys, runs, bounded_fraction, mean of each ERROR_KEYS over bounded
    runs (NaN if none), first_divergence_s (min diverged_at_s, None if all bounded),
    satisfies_42_43 (of the first run) and mean U_norm_final of the bounded runs.
    """
    groups = {}
    for row in rows:
        groups.setdefault(tuple(row[k] for k in keys), []).append(row)
    out = []
    for key, members in groups.items():
        bounded = [r for r in members if r["bounded"]]
        summary = dict(zip(keys, key))
        summary["runs"] = len(members)
        summary["bounded_fraction"] = len(bounded) / len(members)
        for name in ERROR_KEYS + ("U_norm_final",):
            values = _finite(r[name] for r in bounded)
            summary[name] = float(np.mean(values)) if values else float("nan")
        divergences = _finite(r["diverged_at_s"] for r in members)
        summary["first_divergence_s"] = min(divergences) if divergences else None
        summary["satisfies_42_43"] = members[0].get("satisfies_42_43")
        out.append(summary)
    return out


def _cell(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "nan" if not math.isfinite(value) else f"{value:.4g}"
    return str(value)


def write_csv(path: Path, rows: list) -> None:
    """rows (dicts) as CSV with the union of their keys; None, NaN and absent are empty."""
    if not rows:
        Path(path).write_text("")
        return
    with Path(path).open("w", newline="") as handle:
        fields = list(dict.fromkeys(k for row in rows for k in row))
        writer = csv.DictWriter(handle, fieldnames=fields, restval="")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if v is None or (isinstance(v, float) and not math.isfinite(v))
                             else v for k, v in row.items()})


def markdown_table(rows: list, columns: tuple = None) -> str:
    """rows as a markdown table, numbers to 4 significant digits, None as '-'."""
    if not rows:
        return "(no runs)\n"
    columns = tuple(rows[0]) if columns is None else columns
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_cell(row.get(c)) for c in columns) + " |" for row in rows]
    return "\n".join(lines) + "\n"
