"""Aggregating rows of runner.run_all over seeds, and writing them as CSV and markdown:
per-cell summaries, stability grids (K_p x K_v) and counts of unbounded runs."""
import csv
import math
from pathlib import Path

import numpy as np

# Per-cell summaries: errors over the bounded seeds only (an unbounded run's errors up to
# its divergence say nothing about tracking), and the earliest divergence time.
ERROR_KEYS = ("rms_pos_m", "max_pos_m", "rms_att_rad", "max_att_rad", "ss_rms_pos_m")


def finite(values) -> list:
    """The values that are finite numbers, as floats (None, NaN, inf and non-numbers left out)."""
    return [float(v) for v in values
            if v is not None and isinstance(v, (int, float)) and math.isfinite(v)]


def group_rows(rows: list, keys: tuple) -> dict:
    """Rows by their values of keys: {(value, ...): [row, ...]}, in first-seen order."""
    groups = {}
    for row in rows:
        groups.setdefault(tuple(row[k] for k in keys), []).append(row)
    return groups


def aggregate(rows: list, keys: tuple) -> list:
    """One summary per distinct value of keys (in first-seen order), over its seeds.

    Each summary: the keys, runs, bounded_runs, bounded_fraction, mean of each ERROR_KEYS
    over bounded runs (NaN if none), first_divergence_s (min diverged_at_s, None if all
    bounded), satisfies_42_43 (of the first run) and mean U_norm_final of the bounded runs.
    """
    out = []
    for key, members in group_rows(rows, keys).items():
        bounded = [r for r in members if r["bounded"]]
        summary = dict(zip(keys, key))
        summary["runs"] = len(members)
        summary["bounded_runs"] = len(bounded)
        summary["bounded_fraction"] = len(bounded) / len(members)
        for name in ERROR_KEYS + ("U_norm_final",):
            values = finite(r[name] for r in bounded)
            summary[name] = float(np.mean(values)) if values else float("nan")
        divergences = finite(r["diverged_at_s"] for r in members)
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


def markdown_table(rows: list, columns: tuple = None, headers: tuple = None) -> str:
    """rows as a markdown table, numbers to 4 significant digits, None as '-'.

    columns : the keys shown, in order (default: those of the first row); headers : their
    titles (default: the keys).
    """
    if not rows:
        return "(no runs)\n"
    columns = tuple(rows[0]) if columns is None else tuple(columns)
    headers = columns if headers is None else tuple(headers)
    if len(headers) != len(columns):
        raise ValueError(f"markdown_table: {len(headers)} headers for {len(columns)} columns")
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_cell(row.get(c)) for c in columns) + " |" for row in rows]
    return "\n".join(lines) + "\n"


# The verdict of one cell (its runs of one design and gains) on stability.
def stability_cell(summary) -> str:
    """'ok' when every run of the summary is bounded; else the first divergence time
    ('5.25 s'), followed by '(k of n)' when only k of its n runs are unbounded; '-' for no
    summary."""
    if summary is None:
        return "-"
    runs, unbounded = summary["runs"], summary["runs"] - summary["bounded_runs"]
    if unbounded == 0:
        return "ok"
    t = summary["first_divergence_s"]
    text = "unbounded" if t is None else f"{t:.3g} s"
    return text if unbounded == runs else f"{text} ({unbounded} of {runs})"


def _find(summary: list, **match):
    for s in summary:
        if all(s[k] == v for k, v in match.items()):
            return s
    return None


BROKEN_MARK = "†"  # on a grid cell whose gains break (42)-(43)


def stability_grid(summary: list, designs, kp_multiples, kv_multiples, **match) -> str:
    """A markdown K_v (rows) x K_p (columns) table of the grid summaries (sweep.GRID_KEYS)
    that match (e.g. h_s=0.05, noise='off'): each cell is the stability_cell of every design,
    joined by ' / ', with BROKEN_MARK where the gains break (42)-(43)."""
    header = "| K_v [M_lower/h] \\ K_p [I/h] | " + " | ".join(f"{a:g}" for a in kp_multiples) + " |"
    lines = [header, "|" + "---|" * (1 + len(kp_multiples))]
    for b in kv_multiples:
        cells = []
        for a in kp_multiples:
            found = [_find(summary, design=d, kp_mult=a, kv_mult=b, **match) for d in designs]
            text = " / ".join(stability_cell(s) for s in found)
            if any(s is not None and s["satisfies_42_43"] is False for s in found):
                text += f" {BROKEN_MARK}"
            cells.append(text)
        lines.append(f"| {b:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def region_42_43(row) -> str:
    """'hold' or 'broken': whether the row's gains satisfy (42)-(43)."""
    return "hold" if row["satisfies_42_43"] else "broken"


def unbounded_counts(rows: list, designs, keys: tuple) -> list:
    """Per distinct value of keys (first-seen order), for each design and region r of
    (42)-(43) ('hold', 'broken'): runs_<design>_<r> and unbounded_<design>_<r>, the runs and
    the unbounded runs among them; and pairs_<r>, the distinct (kp_mult, kv_mult) of r."""
    regions = ("hold", "broken")
    out, pairs = {}, {}
    for row in rows:
        if row["design"] not in designs:
            continue
        key = tuple(row[k] for k in keys)
        if key not in out:
            out[key] = dict(zip(keys, key))
            out[key].update({f"{n}_{d}_{r}": 0 for n in ("runs", "unbounded")
                             for d in designs for r in regions})
            pairs[key] = {r: set() for r in regions}
        region = region_42_43(row)
        out[key][f"runs_{row['design']}_{region}"] += 1
        out[key][f"unbounded_{row['design']}_{region}"] += not row["bounded"]
        pairs[key][region].add((row["kp_mult"], row["kv_mult"]))
    for key, counts in out.items():
        counts.update({f"pairs_{r}": len(pairs[key][r]) for r in regions})
    return list(out.values())


def paired_outcomes(rows: list, designs: tuple, keys: tuple, pair_keys: tuple) -> list:
    """Runs of designs (a, b) that share every key of keys + pair_keys (same gains, h, noise
    and seed), counted per distinct value of keys and (42)-(43) region (of a's run): runs,
    both_bounded, only_<a>_unbounded, only_<b>_unbounded, both_unbounded (which add up to
    runs). A run without its partner raises ValueError."""
    a, b = designs
    by_key = {}
    for row in rows:
        if row["design"] in designs:
            by_key.setdefault(tuple(row[k] for k in keys + pair_keys), {})[row["design"]] = row
    out = {}
    for key, pair in by_key.items():
        if set(pair) != {a, b}:
            raise ValueError(f"paired_outcomes: no {set(designs) - set(pair)} run for {key}")
        region = region_42_43(pair[a])
        counts = out.setdefault(key[:len(keys)] + (region,), {
            **dict(zip(keys, key)), "conditions_42_43": region, "runs": 0, "both_bounded": 0,
            f"only_{a}_unbounded": 0, f"only_{b}_unbounded": 0, "both_unbounded": 0})
        counts["runs"] += 1
        bounded_a, bounded_b = pair[a]["bounded"], pair[b]["bounded"]
        name = ("both_bounded" if bounded_a and bounded_b else "both_unbounded"
                if not (bounded_a or bounded_b) else
                f"only_{a}_unbounded" if bounded_b else f"only_{b}_unbounded")
        counts[name] += 1
    return sorted(out.values(), key=lambda c: tuple(c[k] for k in keys)
                  + (c["conditions_42_43"] != "hold",))
