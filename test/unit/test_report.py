"""The report's tables: the quick report parsed back and checked against its own CSV and JSON
files, and the table builders on hand-made rows."""
import csv
import json
import re

import pytest

from rov_adaptive_control.cli.sim import main
from rov_adaptive_control.experiments import report
from rov_adaptive_control.experiments.tables import (BROKEN_MARK, paired_outcomes,
                                                     stability_cell, stability_grid,
                                                     unbounded_counts)
from test_stand_alone import offending_lines

GRID = report.QUICK_PLAN.grid
DESIGNS = ("DAC", "DAAC")
CELL = re.compile(r"^(?:ok|unbounded|(?P<t>\S+) s)(?: \((?P<k>\d+) of (?P<n>\d+)\))?$")
MAX_BULLETS = 8


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["report", "--quick", "--out", str(out), "--workers", "2"]) == 0
    return out


def _sections(text: str) -> dict:
    """Heading (without the #s) -> the lines under it, up to the next heading."""
    out, current = {}, None
    for line in text.splitlines():
        if line.startswith("#"):
            current = line.lstrip("#").strip()
            out[current] = []
        elif current is not None:
            out[current].append(line)
    return out


def _tables(lines: list) -> list:
    """The markdown tables in lines, each as a list of rows of stripped cells (header first,
    the |---| line dropped)."""
    tables, current = [], None
    for line in lines + [""]:
        if line.startswith("|"):
            if current is None:
                current = []
                tables.append(current)
            if not re.fullmatch(r"\|(-+\|)+", line):
                current.append([c.strip() for c in line.strip().strip("|").split("|")])
        else:
            current = None
    return tables


def _csv(path) -> list:
    with path.open() as handle:
        return list(csv.DictReader(handle))


def _float(text: str):
    return None if text == "" else float(text)


def _cell_agrees(text: str, summary: dict) -> None:
    """A stability_cell text against a summary row of a CSV."""
    runs, bounded = int(summary["runs"]), int(summary["bounded_runs"])
    match = CELL.fullmatch(text)
    assert match, text
    if text == "ok":
        assert bounded == runs
        return
    assert bounded < runs, text
    if match["k"] is None:
        assert bounded == 0, text
    else:
        assert (int(match["k"]), int(match["n"])) == (runs - bounded, runs)
    assert float(match["t"]) == pytest.approx(float(summary["first_divergence_s"]), rel=5e-3)


def _report(quick):
    return _sections((quick / "report.md").read_text())


def test_quick_report_mentions_each_claim_and_its_figures_exist(quick):
    text = (quick / "report.md").read_text()
    for claim in ("Claim 1", "Claim 2", "Claim 3"):
        assert claim in text
    figures = [part.split(")")[0] for part in text.split("](")[1:]]
    assert any("mission_path_errors.png" in f for f in figures)
    assert any("stability_h" in f for f in figures)
    assert figures and all((quick / f).is_file() for f in figures if f.endswith(".png"))


def test_every_grid_condition_has_a_kp_by_kv_table_that_agrees_with_the_csv(quick):
    sections = _report(quick)
    cells = {(r["design"], float(r["h_s"]), r["noise"], float(r["kp_mult"]),
              float(r["kv_mult"])): r for r in _csv(quick / "sweep_grid.csv")}
    seen = 0
    for h_s in GRID.grid_h_values:
        for noise in ("on" if n else "off" for n in GRID.noise):
            (table,) = _tables(sections[f"h = {h_s:g} s, noise {noise}"])
            header, rows = table[0], table[1:]
            assert [float(a) for a in header[1:]] == list(GRID.kp_multiples)
            assert [float(r[0]) for r in rows] == list(GRID.kv_multiples)
            for row, b in zip(rows, GRID.kv_multiples):
                assert len(row) == 1 + len(GRID.kp_multiples)
                for text, a in zip(row[1:], GRID.kp_multiples):
                    broken = text.endswith(BROKEN_MARK)
                    parts = text.removesuffix(BROKEN_MARK).strip().split(" / ")
                    assert len(parts) == len(DESIGNS), text
                    for design, part in zip(DESIGNS, parts):
                        summary = cells[(design, h_s, noise, a, b)]
                        _cell_agrees(part, summary)
                        assert broken == (summary["satisfies_42_43"] == "False")
                    seen += 1
    assert seen == len(GRID.grid_h_values) * len(GRID.noise) * len(GRID.kp_multiples) \
        * len(GRID.kv_multiples)


def _grid_runs(quick) -> list:
    return [r for r in _csv(quick / "sweep_runs.csv") if r["kp_mult"] != ""]


def test_claim2_counts_add_up_to_the_grid_runs_and_agree_with_them(quick):
    runs = _grid_runs(quick)
    counts, paired = _tables(_report(quick)["Claim 2: DAAC goes unstable for other choices "
                                            "of K_p and K_v"])[:2]
    header = counts[0]
    total = 0
    for row in counts[1:]:
        h_s, noise = float(row[0]), row[1]
        for name, text in zip(header[3:], row[3:]):
            design, region = re.fullmatch(r"(\w+) unbounded, \(42\)-\(43\) (hold|broken)",
                                          name).groups()
            k, n = (int(v) for v in re.fullmatch(r"(\d+) of (\d+)", text).groups())
            members = [r for r in runs if float(r["h_s"]) == h_s and r["noise"] == noise
                       and r["design"] == design
                       and r["satisfies_42_43"] == ("True" if region == "hold" else "False")]
            assert (k, n) == (sum(r["bounded"] == "False" for r in members), len(members))
            total += n
    assert total == len(runs)

    header = paired[0]
    assert header[3:] == ["runs", "both bounded", "only DAC unbounded", "only DAAC unbounded",
                          "both unbounded"]
    values = [[int(v) for v in row[3:]] for row in paired[1:]]
    assert all(v[0] == sum(v[1:]) for v in values)
    assert 2 * sum(v[0] for v in values) == len(runs)
    assert sum(v[2] + v[4] for v in values) == sum(
        r["bounded"] == "False" for r in runs if r["design"] == "DAC")


def test_claim3_table_covers_every_h_and_agrees_with_the_csv(quick):
    h_rows = {(r["choice"], r["design"], float(r["h_s"]), r["noise"]): r
              for r in _csv(quick / "sweep_h.csv")}
    (table,) = _tables(_report(quick)["Claim 3: DAC stays stable at h of about 0.5 s where "
                                      "DAAC does not"])
    header, rows = table[0], table[1:]
    assert [(r[0], float(r[1])) for r in rows] == [
        (c, h) for c in ("scaled", "fixed") for h in report.QUICK_PLAN.grid.h_values]
    for row in rows:
        for name, text in zip(header[3:], row[3:]):
            design, noise = re.fullmatch(r"(\w+), noise (on|off)", name).groups()
            summary = h_rows[(row[0], design, float(row[1]), noise)]
            if text.startswith("ok, "):
                assert float(text[4:].removesuffix(" m")) == pytest.approx(
                    float(summary["rms_pos_m"]), rel=5e-4)
                text = "ok"
            _cell_agrees(text, summary)


def test_claim1_table_gives_the_montecarlo_medians(quick):
    dist = json.loads((quick / "montecarlo.json").read_text())
    (table,) = _tables(_report(quick)["Claim 1: DAC has smaller path errors than DAAC"])
    rows = {r[0]: r[1:] for r in table[1:]}
    for key in ("rms_pos_m", "max_pos_m", "rms_att_rad"):
        dac, daac, ahead = rows[f"Monte Carlo, median {key}"]
        assert float(dac) == pytest.approx(dist["DAC"][key]["p50"], rel=5e-4)
        assert float(daac) == pytest.approx(dist["DAAC"][key]["p50"], rel=5e-4)
        assert ahead == ("DAC" if float(dac) < float(daac) else "DAAC"
                         if float(dac) > float(daac) else "equal")


def test_what_ran_counts_every_run_of_the_files(quick):
    (table,) = _tables(_report(quick)["What ran"])
    runs = {r[0]: int(r[1]) for r in table[1:]}
    sweep_runs = _csv(quick / "sweep_runs.csv")
    assert runs["K_p x K_v grid"] == len(_grid_runs(quick))
    assert runs["h sweep"] + runs["K_p x K_v grid"] == len(sweep_runs)
    dist = json.loads((quick / "montecarlo.json").read_text())
    assert runs["Monte Carlo"] == sum(d["runs"] for d in dist.values())
    studies = _csv(quick / "studies.csv")
    assert runs["studies"] == sum(int(s["runs"]) for s in studies)


def test_no_section_is_a_long_list_and_nothing_points_outside_the_repo(quick):
    text = (quick / "report.md").read_text()
    for heading, lines in _sections(text).items():
        bullets = [line for line in lines if re.match(r"\s*[-*] ", line)]
        assert len(bullets) <= MAX_BULLETS, heading
    assert not offending_lines(text)


# The builders on hand-made rows.

def _summary(design, kp, kv, runs, bounded, t=None, ok=True):
    return {"design": design, "h_s": 0.1, "noise": "on", "kp_mult": kp, "kv_mult": kv,
            "runs": runs, "bounded_runs": bounded, "first_divergence_s": t,
            "satisfies_42_43": ok}


def test_stability_cell_says_ok_the_first_divergence_and_how_many_diverged():
    assert stability_cell(_summary("DAC", 1, 1, 3, 3)) == "ok"
    assert stability_cell(_summary("DAC", 1, 1, 3, 0, 12.345)) == "12.3 s"
    assert stability_cell(_summary("DAC", 1, 1, 3, 1, 0.45)) == "0.45 s (2 of 3)"
    assert stability_cell(None) == "-"


def test_stability_grid_puts_kv_in_rows_kp_in_columns_and_marks_broken_gains():
    summary = [_summary("DAC", 1.0, 0.5, 2, 2), _summary("DAAC", 1.0, 0.5, 2, 1, 7.0),
               _summary("DAC", 2.5, 0.5, 2, 0, 1.5, ok=False),
               _summary("DAAC", 2.5, 0.5, 2, 0, 1.25, ok=False),
               _summary("DAC", 1.0, 1.0, 2, 2), _summary("DAAC", 1.0, 1.0, 2, 2)]
    (table,) = _tables(stability_grid(summary, DESIGNS, (1.0, 2.5), (0.5, 1.0), h_s=0.1,
                                      noise="on").splitlines())
    assert table[0][1:] == ["1", "2.5"]
    assert table[1] == ["0.5", "ok / 7 s (1 of 2)", f"1.5 s / 1.25 s {BROKEN_MARK}"]
    assert table[2] == ["1", "ok / ok", "- / -"]  # no run at K_p = 2.5/h, K_v = M_lower/h
    assert _tables(stability_grid(summary, DESIGNS, (1.0,), (0.5,), h_s=0.1,
                                  noise="off").splitlines())[0][1] == ["0.5", "- / -"]


def _run(design, kp, seed, bounded, ok=True, noise="on"):
    return {"design": design, "h_s": 0.1, "noise": noise, "kp_mult": kp, "kv_mult": 1.0,
            "seed": seed, "bounded": bounded, "satisfies_42_43": ok}


RUNS = [_run("DAC", 1.0, 0, True), _run("DAAC", 1.0, 0, False),
        _run("DAC", 1.0, 1, True), _run("DAAC", 1.0, 1, True),
        _run("DAC", 1.5, 0, False), _run("DAAC", 1.5, 0, True),
        _run("DAC", 2.5, 0, False, ok=False), _run("DAAC", 2.5, 0, False, ok=False),
        _run("DAC", 1.0, 0, True, noise="off"), _run("DAAC", 1.0, 0, False, noise="off"),
        _run("PID", 1.0, 0, False)]


def test_unbounded_counts_per_design_and_region():
    on, off = unbounded_counts(RUNS, DESIGNS, ("h_s", "noise"))
    assert (on["noise"], off["noise"]) == ("on", "off")
    assert {k: on[k] for k in on if k.startswith(("runs", "unbounded", "pairs"))} == {
        "runs_DAC_hold": 3, "runs_DAC_broken": 1, "runs_DAAC_hold": 3, "runs_DAAC_broken": 1,
        "unbounded_DAC_hold": 1, "unbounded_DAC_broken": 1, "unbounded_DAAC_hold": 1,
        "unbounded_DAAC_broken": 1, "pairs_hold": 2, "pairs_broken": 1}
    assert (off["runs_DAAC_hold"], off["unbounded_DAAC_hold"], off["pairs_broken"]) == (1, 1, 0)


def test_paired_outcomes_pair_runs_by_gains_and_seed():
    rows = paired_outcomes(RUNS, DESIGNS, ("h_s", "noise"), ("kp_mult", "kv_mult", "seed"))
    by = {(r["noise"], r["conditions_42_43"]): r for r in rows}
    assert set(by) == {("on", "hold"), ("on", "broken"), ("off", "hold")}
    assert by[("on", "hold")] == {"h_s": 0.1, "noise": "on", "conditions_42_43": "hold",
                                  "runs": 3, "both_bounded": 1, "only_DAC_unbounded": 1,
                                  "only_DAAC_unbounded": 1, "both_unbounded": 0}
    assert (by[("on", "broken")]["both_unbounded"], by[("off", "hold")]["only_DAAC_unbounded"]) \
        == (1, 1)
    with pytest.raises(ValueError, match="DAAC"):
        paired_outcomes(RUNS[:1], DESIGNS, ("h_s",), ("kp_mult", "kv_mult", "seed"))
