#!/usr/bin/env python3
"""Mutation testing of the pure (ROS-free) test suite: the score of record of issue 13.

What it measures: whether the pure tests catch each hand-picked semantic mutation of the
equations (a flipped sign, a dropped term, a wrong index or time step, a rule inverted) and
of the safety rules. A mutation is caught when the tests fail on a copy of the repository
that holds it; every mutation must be caught.

The catalogues (bench/mutants_control.py, mutants_model.py, mutants_supervisor.py,
mutants_products.py) are lists named MUTATIONS of entries

    (id, description, [(relative path, old text, new text), ...])
    (id, description, [...], {"numba": True, "must_fail": "test/unit/...::test_name"})

Each mutation is applied to its own scratch copy of the repository's tracked files (the
work tree's contents), and the pure suite runs there:

    python -m pytest -x -q -p no:cacheprovider -m "not ros" <test/unit/test_oracle_*.py> \\
        <the other test/unit/test_*.py>

with cwd = the copy and PYTHONPATH = the copy, so that the copy's package is what the
tests import, not the editable install (checked before any run, in a plain interpreter and
inside pytest, for CHECKED_MODULES and the module of every file a catalogue edits). The
oracle tests run first, so that the first failure names the oracle that caught the
mutation; a catalogue may put its own tests first too (FIRST_TESTS, e.g. the supervisor's).

Without numba: the runs set ROV_NO_NUMBA=1. Every equation is one kernel
(rov_adaptive_control.compilation: numba.njit of the function, or the function itself), so
the Python run executes the very source numba compiles: a mutation of a kernel is a
mutation of the compiled path too. That the compiled kernels give the bits of their Python
source is itself tested (test/unit/test_law_kernels.py, the model and plant tests, run
with numba). The one code that runs only compiled is the numba loop form of each product
of rov_adaptive_control/products.py (numba.extending.overload): a mutation with
"numba": True runs with numba enabled (ROV_NO_NUMBA and NUMBA_DISABLE_JIT removed,
checked: compilation.ENABLED in the copy) and its own NUMBA_CACHE_DIR inside the copy
(nothing compiled is reused or left behind; numba's cache directory is keyed on the kernel
sources anyway). "must_fail" names a test (node id or its prefix) that must be among the
failures: such a run goes on past the first failure (no -x).

An unmutated baseline runs first and must pass (and a numba baseline as well when any
numba mutation is selected). Every `old` must occur exactly once in its file at the moment
its edit is applied (the edits of one mutation apply in order); otherwise the run stops
before testing anything, so that a catalogue cannot rot silently.

    python bench/mutations.py --jobs 2 --json bench/mutations.json   # the score of record
    python bench/mutations.py --list         # the catalogue, with each entry checked
    python bench/mutations.py --only dac_b_bar_sign --only daac_d_sign
    python bench/mutations.py --catalogue mutants_supervisor --jobs 2
    python bench/mutations.py --tests test/unit/test_oracle_dac.py --only dac_b_bar_sign

Exit code: 0 when the baseline passes and every mutation is caught, 1 when a mutation
survives (or its run errs), 2 when the catalogue or the baseline is broken.
"""
import argparse
import fnmatch
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
PACKAGE = "rov_adaptive_control"
CATALOGUES = ("mutants_control", "mutants_model", "mutants_supervisor", "mutants_products")
OPTIONS = {"numba": bool, "must_fail": str}
UNIT_TESTS = "test/unit/"
ORACLE_PREFIX = "test_oracle_"
PURE = "not ros"
# The modules that must come from the copy, besides those of the files the catalogues edit.
CHECKED_MODULES = (
    PACKAGE, f"{PACKAGE}.compilation", f"{PACKAGE}.products",
    f"{PACKAGE}.model.kinematics", f"{PACKAGE}.model.fossen", f"{PACKAGE}.model.regressor",
    f"{PACKAGE}.model.vehicle", f"{PACKAGE}.sim.integrators", f"{PACKAGE}.sim.plant",
    f"{PACKAGE}.sim.reference.base", f"{PACKAGE}.control.tracking", f"{PACKAGE}.control.dac",
    f"{PACKAGE}.control.daac", f"{PACKAGE}.control.adaptation",
    f"{PACKAGE}.control.supervisor", f"{PACKAGE}.control.safety_limits")
MAX_FAILURES_KEPT = 10


class CatalogueError(Exception):
    pass


# ---------------------------------------------------------------- the catalogues

def load_catalogues(bench_dir: Path = REPO / "bench") -> tuple:
    """([(catalogue, id, description, edits, options)], {catalogue: FIRST_TESTS}) of every
    catalogue found; a missing catalogue is skipped with a warning."""
    out, first_tests = [], {}
    for name in CATALOGUES:
        path = bench_dir / f"{name}.py"
        if not path.exists():
            warnings.warn(f"catalogue {path} not found: skipped", stacklevel=1)
            continue
        spec = importlib.util.spec_from_file_location(f"_mutation_catalogue_{name}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        if not hasattr(module, "MUTATIONS"):
            raise CatalogueError(f"{path} has no list named MUTATIONS")
        first_tests[name] = tuple(getattr(module, "FIRST_TESTS", ()))
        for entry in module.MUTATIONS:
            try:
                mid, description, edits, *rest = entry
                edits = [(str(p), str(old), str(new)) for p, old, new in edits]
                if len(rest) > 1:
                    raise ValueError("more than one options dict")
                options = dict(rest[0]) if rest else {}
            except (TypeError, ValueError) as exc:
                raise CatalogueError(f"{path}: malformed entry {entry!r}: {exc}") from exc
            if not edits:
                raise CatalogueError(f"{path}: mutation {mid!r} has no edits")
            for key, value in options.items():
                if key not in OPTIONS or not isinstance(value, OPTIONS[key]):
                    raise CatalogueError(f"{path}: mutation {mid!r}: bad option {key}={value!r}"
                                         f" (known: {sorted(OPTIONS)})")
            out.append((name, mid, description, edits, options))
    ids = [m[1] for m in out]
    dupes = sorted({i for i in ids if ids.count(i) > 1})
    if dupes:
        raise CatalogueError(f"duplicate mutation ids: {dupes}")
    return out, first_tests


def apply_edits(root: Path, edits, write: bool) -> list:
    """Apply edits in order to the files under root (in memory unless write). Returns the
    problems found (an `old` missing or not unique, an edit that changes nothing)."""
    texts, problems = {}, []
    for rel, old, new in edits:
        path = root / rel
        if rel not in texts:
            if not path.is_file():
                problems.append(f"{rel}: no such file")
                continue
            texts[rel] = path.read_text()
        count = texts[rel].count(old)
        if count != 1:
            problems.append(f"{rel}: old text occurs {count} times (must be once): {old!r}")
            continue
        if old == new:
            problems.append(f"{rel}: edit changes nothing: {old!r}")
            continue
        texts[rel] = texts[rel].replace(old, new)
    if write and not problems:
        for rel, text in texts.items():
            (root / rel).write_text(text)
    return problems


def edited_modules(catalogue) -> list:
    """The importable module of every package file the catalogue edits."""
    modules = set()
    for *_, edits, _ in catalogue:
        for rel, _, _ in edits:
            path = Path(rel)
            if path.parts[0] == PACKAGE and path.suffix == ".py":
                parts = path.with_suffix("").parts
                modules.add(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return sorted(modules)


# ---------------------------------------------------------------- the tests

def tracked_files(repo: Path) -> list:
    out = subprocess.run(["git", "ls-files", "-z"], cwd=repo, check=True,
                         capture_output=True).stdout.decode()
    return [f for f in out.split("\0") if f]


def pure_test_files(tracked: list, first=()) -> list:
    """test/unit/test_*.py: those matching a `first` pattern (in its order), then the
    oracle tests, then the others, each group sorted by name."""
    files = sorted(f for f in tracked if f.startswith(UNIT_TESTS) and f.endswith(".py")
                   and Path(f).name.startswith("test_") and "/" not in f[len(UNIT_TESTS):])
    ordered = []
    for pattern in list(first) + [UNIT_TESTS + ORACLE_PREFIX + "*.py", "*"]:
        ordered += [f for f in files if f not in ordered and fnmatch.fnmatch(f, pattern)]
    return ordered


def make_copy(repo: Path, files: list, dest: Path) -> None:
    for rel in files:
        src = repo / rel
        if not src.is_file():  # tracked but deleted in the work tree
            continue
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, target)


def run_env(copy: Path, numba: bool) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(copy)
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    if numba:
        env.pop("ROV_NO_NUMBA", None)
        env.pop("NUMBA_DISABLE_JIT", None)
        env["NUMBA_CACHE_DIR"] = str(copy / ".numba_cache")
    else:
        env["ROV_NO_NUMBA"] = "1"
    return env


def check_imports_from(copy: Path, modules: list, numba: bool) -> None:
    """The copy's packages, not the editable install, are what the tests import, and numba
    is on or off as asked: checked in a plain interpreter and inside pytest (same cwd, env
    and rootdir as the real runs)."""
    code = ("import importlib, json\n"
            f"mods = {list(modules)!r}\n"
            "files = {m: importlib.import_module(m).__file__ for m in mods}\n"
            f"from {PACKAGE} import compilation\n"
            "print(json.dumps([files, compilation.ENABLED]))\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=copy, env=run_env(copy, numba),
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"the copy {copy} does not import:\n{proc.stderr[-3000:]}")
    files, enabled = json.loads(proc.stdout.strip().splitlines()[-1])
    outside = {m: f for m, f in files.items()
               if not Path(f).resolve().is_relative_to(copy.resolve())}
    if outside:
        raise RuntimeError(f"modules imported from outside the copy {copy}: {outside}")
    if enabled != numba:
        raise RuntimeError(f"numba is {'on' if enabled else 'off'} in the copy {copy}, "
                           f"asked {'on' if numba else 'off'}")
    probe = copy / UNIT_TESTS / "test_zz_mutation_runner_import_probe.py"
    probe.write_text(
        "import importlib\nfrom pathlib import Path\n\n\n"
        "def test_imports_come_from_the_copy():\n"
        f"    root = Path({str(copy.resolve())!r})\n"
        f"    for name in {list(modules)!r}:\n"
        "        f = Path(importlib.import_module(name).__file__).resolve()\n"
        "        assert f.is_relative_to(root), (name, str(f))\n"
        f"    from {PACKAGE} import compilation\n"
        f"    assert compilation.ENABLED is {numba!r}\n")
    try:
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                               str(probe.relative_to(copy))], cwd=copy,
                              env=run_env(copy, numba), capture_output=True, text=True)
    finally:
        probe.unlink()
    if proc.returncode != 0:
        raise RuntimeError(f"inside pytest, modules come from outside the copy {copy} or "
                           f"numba is not as asked:\n{proc.stdout[-2000:]}{proc.stderr[-2000:]}")


def run_tests(copy: Path, tests: list, timeout_s: float, numba: bool, stop_first: bool = True,
              deselect=()) -> dict:
    cmd = [sys.executable, "-m", "pytest", *(["-x"] if stop_first else []), "-q", "-p",
           "no:cacheprovider", "-rfE", "--no-header", "-m", PURE,
           *(f"--deselect={d}" for d in deselect), *tests]
    start = time.monotonic()
    try:
        proc = subprocess.run(cmd, cwd=copy, env=run_env(copy, numba), capture_output=True,
                              text=True, timeout=timeout_s)
        rc, output = proc.returncode, proc.stdout + proc.stderr
    except subprocess.TimeoutExpired as exc:
        rc = "timeout"
        output = (exc.stdout or b"").decode(errors="replace") if isinstance(
            exc.stdout, bytes) else (exc.stdout or "")
    failures = [line.split(" ", 1)[1].split(" - ", 1)[0].strip()
                for line in output.splitlines() if line.startswith(("FAILED ", "ERROR "))]
    summary = next((line.strip("= ") for line in reversed(output.splitlines())
                    if line.startswith("=") or " passed" in line or " failed" in line), "")
    return {"returncode": rc, "first_failure": failures[0] if failures else None,
            "failures": failures, "seconds": time.monotonic() - start, "summary": summary,
            "tail": "\n".join(output.splitlines()[-15:])}


# ---------------------------------------------------------------- one mutation

def run_mutation(pristine: Path, work_root: Path, mutation, tests, timeout_s,
                 stop_first: bool = True, deselect=()) -> dict:
    catalogue, mid, description, edits, options = mutation
    numba = options.get("numba", False)
    must_fail = options.get("must_fail")
    copy = Path(tempfile.mkdtemp(prefix=f"{mid}_", dir=work_root))
    try:
        shutil.copytree(pristine, copy, dirs_exist_ok=True)
        problems = apply_edits(copy, edits, write=True)
        if problems:  # validated before; only a race with the work tree gets here
            raise CatalogueError(f"{mid}: " + "; ".join(problems))
        result = run_tests(copy, tests, timeout_s, numba,
                           stop_first and must_fail is None, deselect)
    finally:
        shutil.rmtree(copy, ignore_errors=True)
    rc = result["returncode"]
    required_hit = None
    if must_fail is not None:
        required_hit = next((f for f in result["failures"] if f.startswith(must_fail)), None)
    if rc == 0:
        status = "survived"
    elif rc in (1, 2) and result["first_failure"]:
        status = "caught" if must_fail is None or required_hit else "missed_required"
    else:
        status = "error"  # timeout, usage error, no tests: not a catch
    first = result["first_failure"] or ""
    by_oracle = Path(first.split("::")[0]).name.startswith(ORACLE_PREFIX) if first else False
    return {"catalogue": catalogue, "id": mid, "description": description,
            "numba": numba, "must_fail": must_fail, "required_failure": required_hit,
            "caught": status == "caught", "status": status, "first_failure": first,
            "caught_by_oracle": by_oracle, "n_failures": len(result["failures"]),
            "failures": result["failures"][:MAX_FAILURES_KEPT], "returncode": rc,
            "seconds": round(result["seconds"], 2),
            "tail": result["tail"] if status != "caught" else ""}


def compact_row(row) -> dict:
    """row without the fields that say nothing here: the failure list when it is the first
    failure alone, the numba fields of a Python run, the exit code and tail of a catch."""
    out = dict(row)
    if out["n_failures"] <= 1 and out["must_fail"] is None:
        del out["failures"]
    if not out["numba"]:
        for key in ("numba", "must_fail", "required_failure"):
            del out[key]
    if out["caught"]:
        del out["tail"], out["returncode"]
    return out


def write_json(path: Path, head: dict, rows) -> None:
    """head's fields, then "mutations": one compact row per line (the file stays small)."""
    lines = [json.dumps(head, indent=1)[:-2] + ',\n "mutations": [']
    lines += [" " + json.dumps(compact_row(r)) + ("," if i < len(rows) - 1 else "")
              for i, r in enumerate(rows)]
    path.write_text("\n".join(lines) + "\n ]\n}\n")


def print_table(rows) -> None:
    w_id = max([len("id")] + [len(r["id"]) for r in rows])
    for catalogue in dict.fromkeys(r["catalogue"] for r in rows):
        group = [r for r in rows if r["catalogue"] == catalogue]
        caught = sum(r["caught"] for r in group)
        print(f"\n{catalogue}: {caught}/{len(group)} caught")
        print(f"{'id':<{w_id}}  caught  first failing test")
        print(f"{'-' * w_id}  ------  {'-' * 40}")
        for r in group:
            mark = "yes" if r["caught"] else ("no" if r["status"] == "survived" else r["status"])
            first = r["first_failure"] or "-"
            if r["must_fail"]:
                first += f"  [numba; required: {r['required_failure'] or 'NOT FAILED'}]"
            print(f"{r['id']:<{w_id}}  {mark:<6}  {first}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python bench/mutations.py", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--list", action="store_true", help="list the catalogue and exit")
    parser.add_argument("--only", action="append", metavar="ID",
                        help="run only this mutation (repeatable)")
    parser.add_argument("--jobs", type=int, default=2, help="parallel runs (default 2)")
    parser.add_argument("--json", metavar="PATH", help="write the results as JSON")
    parser.add_argument("--tests", nargs="+", metavar="FILE",
                        help="test files to run instead of every test/unit/test_*.py")
    parser.add_argument("--deselect", action="append", default=[], metavar="NODEID",
                        help="pass --deselect NODEID to pytest (repeatable; recorded in the "
                             "JSON): e.g. a test the unmutated tree fails for reasons no "
                             "mutation touches")
    parser.add_argument("--timeout", type=float, default=900.0,
                        help="seconds per pytest run (default 900)")
    parser.add_argument("--catalogue", action="append", choices=CATALOGUES,
                        help="run only this catalogue's mutations (repeatable)")
    parser.add_argument("--all-failures", action="store_true",
                        help="run without -x and record every failing test (slower)")
    parser.add_argument("--no-baseline", action="store_true",
                        help="skip the unmutated baseline runs")
    args = parser.parse_args(argv)

    try:
        catalogue, first_tests = load_catalogues()
    except CatalogueError as exc:
        print(f"catalogue error: {exc}", file=sys.stderr)
        return 2
    if args.catalogue:
        catalogue = [m for m in catalogue if m[0] in args.catalogue]
    if args.only:
        known = {m[1] for m in catalogue}
        unknown = [i for i in args.only if i not in known]
        if unknown:
            print(f"unknown mutation ids: {unknown}", file=sys.stderr)
            return 2
        catalogue = [m for m in catalogue if m[1] in args.only]

    problems = {m[1]: apply_edits(REPO, m[3], write=False) for m in catalogue}
    if args.list:
        for cat, mid, description, edits, options in catalogue:
            mark = "BROKEN: " + "; ".join(problems[mid]) if problems[mid] else ""
            files = ", ".join(sorted({e[0] for e in edits}))
            flags = " [numba]" if options.get("numba") else ""
            print(f"{mid:<36} [{cat}]{flags} {description}  ({files}) {mark}")
        print(f"{len(catalogue)} mutations")
        return 2 if any(problems.values()) else 0
    broken = {k: v for k, v in problems.items() if v}
    if broken:
        for mid, msgs in broken.items():
            for msg in msgs:
                print(f"catalogue error: {mid}: {msg}", file=sys.stderr)
        return 2

    tracked = tracked_files(REPO)
    if args.tests:
        fixed = [os.path.relpath(Path(t).resolve(), REPO) for t in args.tests]
        extra = [t for t in fixed if t not in tracked]
        tests_of = {name: fixed for name in CATALOGUES}
    else:
        extra = []
        tests_of = {name: pure_test_files(tracked, first_tests.get(name, ()))
                    for name in CATALOGUES}
    if not all(tests_of.values()):
        print("no test files to run", file=sys.stderr)
        return 2
    modules = sorted(set(CHECKED_MODULES) | set(edited_modules(catalogue)))
    modes = sorted({m[4].get("numba", False) for m in catalogue})

    started = time.monotonic()
    baselines = {}
    with tempfile.TemporaryDirectory(prefix="rov_mutations_") as tmp:
        work_root = Path(tmp)
        pristine = work_root / "pristine"
        make_copy(REPO, tracked + extra, pristine)
        check_imports_from(pristine, modules, False)
        n_tests = len(tests_of[CATALOGUES[0]])
        print(f"{len(catalogue)} mutations, {n_tests} test files, {args.jobs} jobs; "
              f"copies under {work_root}", flush=True)

        if not args.no_baseline:
            def baseline_run(numba):
                copy = work_root / f"baseline{'_numba' if numba else ''}"
                shutil.copytree(pristine, copy)
                check_imports_from(copy, modules, numba)
                return numba, run_tests(copy, tests_of[CATALOGUES[0]], args.timeout, numba,
                                        deselect=args.deselect)

            with ThreadPoolExecutor(max_workers=max(1, min(args.jobs, len(modes)))) as pool:
                results = list(pool.map(baseline_run, modes))
            for numba, baseline in results:
                label = "baseline (numba)" if numba else "baseline (ROV_NO_NUMBA=1)"
                print(f"{label}: {'pass' if baseline['returncode'] == 0 else 'FAIL'} "
                      f"({baseline['seconds']:.1f} s; {baseline['summary']})", flush=True)
                baselines["numba" if numba else "python"] = {
                    "seconds": round(baseline["seconds"], 2), "summary": baseline["summary"]}
            failed = [b for _, b in results if b["returncode"] != 0]
            if failed:
                for baseline in failed:
                    print(baseline["tail"], file=sys.stderr)
                return 2

        def one(mutation):
            row = run_mutation(pristine, work_root, mutation, tests_of[mutation[0]],
                               args.timeout, not args.all_failures, args.deselect)
            print(f"  {row['id']}: {row['status']} ({row['seconds']:.1f} s) "
                  f"{row['first_failure']}", flush=True)
            return row

        # The numba runs (slowest: they compile every kernel) start first.
        order = sorted(catalogue, key=lambda m: not m[4].get("numba", False))
        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            done = {row["id"]: row for row in pool.map(one, order)}
        rows = [done[m[1]] for m in catalogue]

    elapsed = time.monotonic() - started
    print_table(rows)
    survivors = [r for r in rows if not r["caught"]]
    not_oracle = [r for r in rows if r["caught"] and not r["caught_by_oracle"]]
    print(f"\n{len(rows) - len(survivors)}/{len(rows)} caught, "
          f"{len(not_oracle)} of them first by a non-oracle test; {elapsed:.0f} s in all")
    for r in survivors:
        print(f"\n{r['id']} ({r['status']}):\n{r['tail']}")
    if args.json:
        write_json(Path(args.json), {
            "command": " ".join(["python bench/mutations.py"]
                                + (sys.argv[1:] if argv is None else list(argv))),
            "tests": tests_of, "deselect": args.deselect, "jobs": args.jobs,
            "seconds": round(elapsed, 1), "baselines": baselines,
            "caught": len(rows) - len(survivors), "total": len(rows)}, rows)
    return 1 if survivors else 0


if __name__ == "__main__":
    sys.exit(main())
