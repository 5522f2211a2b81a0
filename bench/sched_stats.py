"""What the kernel says about a run's processes and about the machine, read at intervals.

Per process, summed over its threads (/proc/PID/task/TID/): CPU time and run-queue wait
(schedstat: the time a thread ran, and the time it was runnable but waited for a CPU, ns) and
the voluntary and involuntary context switches (status); per thread name as well (the
executor is the process's main thread, Fast DDS's threads are named dds.*). For the machine:
the hypervisor's steal time (/proc/stat, the 8th number of the "cpu" line: time a virtual CPU
wanted to run and the host ran something else), per CPU too.

`reading(pids)` takes one snapshot; `window_figures` turns the first and last of a run into
CPU per sample and totals; `attribute` sets each of a run's worst latencies (their send time)
beside the snapshots around it: steal, run-queue wait and involuntary switches in that
interval, so that a worst latency can be told apart as the hypervisor's or the processes'.
No ROS here (bench/dds_bench.py loads it; test/unit/test_sched_stats.py tests it).
"""
import os
import re
import time

CLK_TCK = os.sysconf("SC_CLK_TCK")
STEAL_FIELD = 8                         # "cpu user nice system idle iowait irq softirq steal"


def steal_ns(stat_text: str) -> dict:
    """{"cpu": all CPUs, "cpu0": ..., ...}: steal time, ns, from /proc/stat's text."""
    out = {}
    for line in stat_text.splitlines():
        fields = line.split()
        if fields and re.fullmatch(r"cpu\d*", fields[0]) and len(fields) > STEAL_FIELD:
            out[fields[0]] = int(fields[STEAL_FIELD]) * 1_000_000_000 // CLK_TCK
    return out


def parse_schedstat(text: str) -> tuple:
    """(run_ns, wait_ns, timeslices) of a schedstat file's text."""
    run_ns, wait_ns, slices = (int(x) for x in text.split()[:3])
    return run_ns, wait_ns, slices


def parse_switches(status_text: str) -> tuple:
    """(voluntary, involuntary) context switches of a status file's text."""
    found = dict(re.findall(r"^(voluntary|nonvoluntary)_ctxt_switches:\s+(\d+)", status_text,
                            re.M))
    return int(found.get("voluntary", 0)), int(found.get("nonvoluntary", 0))


def _read(path: str) -> str:
    with open(path) as handle:
        return handle.read()


def thread_stats(pid: int) -> dict:
    """{tid: {"name", "run_ns", "wait_ns", "voluntary", "involuntary"}} of the live threads
    of pid; {} once it is gone. The main thread (tid == pid) is named "main"."""
    out = {}
    try:
        tids = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return out
    for tid_text in tids:
        base = f"/proc/{pid}/task/{tid_text}"
        try:
            run_ns, wait_ns, _ = parse_schedstat(_read(base + "/schedstat"))
            voluntary, involuntary = parse_switches(_read(base + "/status"))
            name = "main" if int(tid_text) == pid else _read(base + "/comm").strip()
        except (OSError, ValueError):
            continue                    # the thread ended meanwhile
        out[int(tid_text)] = dict(name=name, run_ns=run_ns, wait_ns=wait_ns,
                                  voluntary=voluntary, involuntary=involuntary)
    return out


def reading(pids: dict, **extra) -> dict:
    """One snapshot: {"wall_ns" (system clock), "steal_ns" (steal_ns of /proc/stat),
    "procs": {name: thread_stats(pid)}, **extra}."""
    return dict(wall_ns=time.time_ns(), steal_ns=steal_ns(_read("/proc/stat")),
                procs={name: thread_stats(pid) for name, pid in pids.items()}, **extra)


def thread_group(name: str) -> str:
    """A thread's name without its trailing number: dds.udp.7411 -> dds.udp."""
    return re.sub(r"[\d.]*\d$", "", name) or name


def _delta(first: dict, last: dict, key: str) -> dict:
    """{tid: last - first} of one counter for every thread in `last` (a thread new since
    `first` counts from zero; one gone by `last` is left out)."""
    return {tid: t[key] - first.get(tid, {}).get(key, 0) for tid, t in last.items()}


def process_delta(first: dict, last: dict) -> dict:
    """Totals of one process between two thread_stats: run_ns, wait_ns, voluntary,
    involuntary, and run_ns by thread group."""
    out = {key: sum(_delta(first, last, key).values())
           for key in ("run_ns", "wait_ns", "voluntary", "involuntary")}
    groups = {}
    for tid, run in _delta(first, last, "run_ns").items():
        group = thread_group(last[tid]["name"])
        groups[group] = groups.get(group, 0) + run
    out["run_ns_by_thread"] = groups
    return out


def window_figures(first: dict, last: dict, h_s: float) -> dict:
    """CPU of each process between two readings taken while the real-time loop ran: per
    sample (the window's wall time / h samples, us; by thread group too), as cores (CPU time
    / wall time), the run-queue wait, ms, and the involuntary and voluntary switches per
    second; the machine's steal time, ms, and as cores."""
    wall_ns = last["wall_ns"] - first["wall_ns"]
    samples = wall_ns * 1e-9 / h_s
    procs = {}
    for name, threads in last["procs"].items():
        d = process_delta(first["procs"].get(name, {}), threads)
        procs[name] = {
            "cpu_us_per_sample": round(d["run_ns"] / samples / 1e3, 1),
            "cores": round(d["run_ns"] / wall_ns, 3),
            "cpu_us_per_sample_by_thread": {
                group: round(ns / samples / 1e3, 1)
                for group, ns in sorted(d["run_ns_by_thread"].items(), key=lambda kv: -kv[1])
                if ns > 0},
            "run_queue_wait_ms": round(d["wait_ns"] * 1e-6, 1),
            "involuntary_switches_per_s": round(d["involuntary"] / (wall_ns * 1e-9), 1),
            "voluntary_switches_per_s": round(d["voluntary"] / (wall_ns * 1e-9), 1)}
    steal = {cpu: last["steal_ns"].get(cpu, 0) - ns for cpu, ns in first["steal_ns"].items()}
    return {"window_s": round(wall_ns * 1e-9, 2), "samples": round(samples),
            "processes": procs, "steal_ms": round(steal.get("cpu", 0) * 1e-6, 1),
            "steal_cores": round(steal.get("cpu", 0) / wall_ns, 4),
            "steal_ms_by_cpu": {cpu: round(ns * 1e-6, 1) for cpu, ns in steal.items()
                                if cpu != "cpu"}}


def attribute(worst: list, readings: list) -> list:
    """Each worst latency [(latency_ms, n, sent_ns)] beside the two readings around its
    interval [sent_ns, sent_ns + latency]: {"latency_ms", "sample", "interval_s" (between
    the readings), "steal_ms", and per process "run_queue_wait_ms", "involuntary"}; None for
    the readings when none surround it."""
    out = []
    for latency_ms, n, sent_ns in worst:
        end_ns = sent_ns + int(latency_ms * 1e6)
        before = [r for r in readings if r["wall_ns"] <= sent_ns]
        after = [r for r in readings if r["wall_ns"] >= end_ns]
        entry = {"latency_ms": latency_ms, "sample": n}
        if before and after:
            a, b = before[-1], after[0]
            entry["interval_s"] = round((b["wall_ns"] - a["wall_ns"]) * 1e-9, 3)
            entry["steal_ms"] = round((b["steal_ns"]["cpu"] - a["steal_ns"]["cpu"]) * 1e-6, 1)
            entry["processes"] = {}
            for name, threads in b["procs"].items():
                d = process_delta(a["procs"].get(name, {}), threads)
                entry["processes"][name] = {"run_queue_wait_ms": round(d["wait_ns"] * 1e-6, 2),
                                            "involuntary": d["involuntary"]}
        else:
            entry["interval_s"] = None
        out.append(entry)
    return out
