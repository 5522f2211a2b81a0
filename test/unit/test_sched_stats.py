"""bench/sched_stats.py: the kernel's counters of a run's processes and the steal time, read
from /proc and set beside a run's worst latencies."""
import importlib.util
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("sched_stats", REPO / "bench" / "sched_stats.py")
SCHED = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(SCHED)

STAT = """cpu  4248923 197401 350892 1690417 5860 0 4360 19540 0 0
cpu0 2037172 85630 168749 954246 1164 0 1260 9723 0 0
cpu1 2211751 111770 182142 736170 4695 0 3100 9817 0 0
intr 1 2 3
"""


def test_steal_is_the_eighth_number_of_each_cpu_line_in_ns():
    tick_ns = 1_000_000_000 // SCHED.CLK_TCK
    assert SCHED.steal_ns(STAT) == {"cpu": 19540 * tick_ns, "cpu0": 9723 * tick_ns,
                                    "cpu1": 9817 * tick_ns}


def test_schedstat_and_switches_are_parsed():
    assert SCHED.parse_schedstat("64054284 21533742 207\n") == (64054284, 21533742, 207)
    status = "Name:\tbash\nvoluntary_ctxt_switches:\t176\nnonvoluntary_ctxt_switches:\t31\n"
    assert SCHED.parse_switches(status) == (176, 31)


def test_a_live_reading_of_this_process_names_its_main_thread():
    r = SCHED.reading({"me": os.getpid(), "gone": 2 ** 22 + 12345}, sample=3)
    assert r["sample"] == 3 and r["procs"]["gone"] == {}
    main = r["procs"]["me"][os.getpid()]
    assert main["name"] == "main" and main["run_ns"] > 0 and main["wait_ns"] >= 0
    assert r["steal_ns"]["cpu"] >= 0


def _thread(name, run_ns, wait_ns=0, involuntary=0):
    return dict(name=name, run_ns=run_ns, wait_ns=wait_ns, voluntary=0,
                involuntary=involuntary)


def _reading(wall_s, steal_ms, threads):
    return dict(wall_ns=int(wall_s * 1e9), steal_ns={"cpu": int(steal_ms * 1e6),
                                                     "cpu0": int(steal_ms * 1e6)},
                procs={"plant_sim": threads})


def test_window_figures_per_sample_by_thread_and_a_thread_that_started_meanwhile():
    first = _reading(10.0, 5.0, {1: _thread("main", 1_000_000), 2: _thread("dds.udp.7411", 0)})
    last = _reading(12.0, 25.0, {1: _thread("main", 201_000_000, wait_ns=3_000_000,
                                            involuntary=8),
                                 2: _thread("dds.udp.7411", 40_000_000),
                                 3: _thread("dds.udp.7413", 10_000_000)})
    f = SCHED.window_figures(first, last, h_s=0.004)
    assert f["window_s"] == 2.0 and f["samples"] == 500
    plant = f["processes"]["plant_sim"]
    assert plant["cpu_us_per_sample"] == pytest.approx(250_000_000 / 500 / 1e3)
    assert plant["cpu_us_per_sample_by_thread"] == {"main": 400.0, "dds.udp": 100.0}
    assert plant["cores"] == pytest.approx(0.125)
    assert plant["run_queue_wait_ms"] == 3.0 and plant["involuntary_switches_per_s"] == 4.0
    assert f["steal_ms"] == 20.0 and f["steal_ms_by_cpu"] == {"cpu0": 20.0}


def test_a_worst_latency_is_set_beside_the_readings_around_it():
    readings = [_reading(t, steal, {1: _thread("main", 0, wait_ns=int(wait * 1e6))})
                for t, steal, wait in ((10.0, 0.0, 0.0), (10.5, 1.0, 0.2), (11.0, 31.0, 0.3),
                                       (11.5, 31.0, 0.4))]
    worst = [(33.1, 260, int(10.7e9)), (2.0, 10, int(9.0e9))]
    a, b = SCHED.attribute(worst, readings)
    assert a["latency_ms"] == 33.1 and a["sample"] == 260 and a["interval_s"] == 0.5
    assert a["steal_ms"] == 30.0
    assert a["processes"]["plant_sim"] == {"run_queue_wait_ms": 0.1, "involuntary": 0}
    assert b["interval_s"] is None     # before the first reading
