#!/usr/bin/env python3
"""Mutation testing of the pure (ROS-free) test suite.

Each mutation of the catalogues (bench/mutants_control.py, bench/mutants_model.py: lists
named MUTATIONS of (id, description, [(relative path, old text, new text), ...])) is applied
to its own scratch copy of the repository's tracked files, and the pure tests run there:

    python -m pytest -x -q -p no:cacheprovider <pure test files>

with cwd = the copy, PYTHONPATH = the copy and ROV_NO_NUMBA=1 (so the numpy paths run and
the copy's packages are imported, not the editable install: checked before any run). A
mutation is caught when the tests fail. An unmutated baseline runs first and must pass.

Every `old` must occur exactly once in its file at the moment its edit is applied (the
edits of one mutation apply in order); otherwise the run stops before testing anything, so
that a catalogue cannot rot silently.

Pure test files: every test/test_*.py that neither imports rclpy nor takes one of the ROS
fixtures (ros_context, spinner, ros_domain); the oracle tests (test_oracle_*.py) run first,
so that the first failure names the oracle that caught the mutation.

    python bench/mutations.py                # baseline + every mutation, 2 at a time
    python bench/mutations.py --list         # the catalogue, with each entry checked
    python bench/mutations.py --only dac_b_bar_sign --only daac_d_sign
    python bench/mutations.py --jobs 4 --json out.json --tests test/test_oracle_dac.py

Exit code: 0 when the baseline passes and every mutation is caught, 1 when a mutation
survives (or its run errs), 2 when the catalogue or the baseline is broken.
"""
import argparse
import ast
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
CATALOGUES = ("mutants_control", "mutants_model")
ROS_FIXTURES = {"ros_context", "spinner", "ros_domain"}
ORACLE_PREFIX = "test_oracle_"
CHECKED_MODULES = ("rov_adaptive_control", "rov_adaptive_control.laws",
                   "rov_adaptive_control.tracking", "rov_plant_sim")


class CatalogueError(Exception):
    pass


# ---------------------------------------------------------------- the catalogues

def load_catalogues(bench_dir: Path = REPO / "bench") -> list:
    """[(catalogue name, id, description, edits)] of every catalogue found; a missing
    catalogue is skipped with a warning."""
    out = []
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
        for entry in module.MUTATIONS:
            try:
                mid, description, edits = entry
                edits = [(str(p), str(old), str(new)) for p, old, new in edits]
            except (TypeError, ValueError) as exc:
                raise CatalogueError(f"{path}: malformed entry {entry!r}: {exc}") from exc
            if not edits:
                raise CatalogueError(f"{path}: mutation {mid!r} has no edits")
            out.append((name, mid, description, edits))
    ids = [m[1] for m in out]
    dupes = sorted({i for i in ids if ids.count(i) > 1})
    if dupes:
        raise CatalogueError(f"duplicate mutation ids: {dupes}")
    return out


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


# ---------------------------------------------------------------- the tests

def _function_args(node) -> set:
    args = node.args.posonlyargs + node.args.args + node.args.kwonlyargs
    return {a.arg for a in args}


def _imports_rclpy(tree) -> bool:
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            if any(a.name.split(".")[0] == "rclpy" for a in node.names):
                return True
        elif isinstance(node, ast.ImportFrom):
            if (node.module or "").split(".")[0] == "rclpy":
                return True
        elif isinstance(node, ast.Call):
            name = getattr(node.func, "attr", getattr(node.func, "id", ""))
            if name == "importorskip" and any(
                    isinstance(a, ast.Constant) and str(a.value).startswith("rclpy")
                    for a in node.args):
                return True
    return False


def _is_fixture(node) -> bool:
    for dec in node.decorator_list:
        target = dec.func if isinstance(dec, ast.Call) else dec
        if getattr(target, "attr", getattr(target, "id", "")) == "fixture":
            return True
    return False


def _used_fixture_names(node) -> set:
    """A function's parameters plus @pytest.mark.usefixtures("...") names."""
    names = _function_args(node)
    for dec in node.decorator_list:
        if isinstance(dec, ast.Call) and getattr(dec.func, "attr", "") == "usefixtures":
            names |= {a.value for a in dec.args if isinstance(a, ast.Constant)}
    return names


def ros_fixtures(trees) -> set:
    """ROS_FIXTURES and every fixture of the given modules that needs one of them (through
    its parameters, transitively) or imports rclpy."""
    fixtures = {}
    for tree in trees:
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _is_fixture(node):
                fixtures[node.name] = (_used_fixture_names(node), _imports_rclpy(node))
    ros = set(ROS_FIXTURES)
    changed = True
    while changed:
        changed = False
        for name, (needs, imports) in fixtures.items():
            if name not in ros and (imports or needs & ros):
                ros.add(name)
                changed = True
    return ros


def uses_ros(path: Path, conftest_trees=()) -> bool:
    """Whether a test file imports rclpy or takes a ROS fixture (directly or through a
    fixture of conftest.py or of the file that needs one). Read, not imported."""
    tree = ast.parse(path.read_text(), filename=str(path))
    if _imports_rclpy(tree):
        return True
    ros = ros_fixtures(list(conftest_trees) + [tree])
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if _used_fixture_names(node) & ros:
                return True
    return False


def tracked_files(repo: Path) -> list:
    out = subprocess.run(["git", "ls-files", "-z"], cwd=repo, check=True,
                         capture_output=True).stdout.decode()
    return [f for f in out.split("\0") if f]


def pure_test_files(repo: Path, tracked: list) -> list:
    files = [f for f in tracked
             if f.startswith("test/") and Path(f).name.startswith("test_")
             and f.endswith(".py") and "/" not in f[len("test/"):]]
    conftests = [ast.parse((repo / f).read_text()) for f in tracked
                 if f.startswith("test/") and Path(f).name == "conftest.py"
                 and (repo / f).is_file()]
    pure = [f for f in files if not uses_ros(repo / f, conftests)]
    return sorted(pure, key=lambda f: (not Path(f).name.startswith(ORACLE_PREFIX), f))


def make_copy(repo: Path, files: list, dest: Path) -> None:
    for rel in files:
        src = repo / rel
        if not src.is_file():  # tracked but deleted in the work tree
            continue
        target = dest / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, target)


def run_env(copy: Path) -> dict:
    env = dict(os.environ)
    env["ROV_NO_NUMBA"] = "1"
    env["PYTHONPATH"] = str(copy)
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


def check_imports_from(copy: Path) -> None:
    """The copy's packages, not the editable install, are what the tests import: checked in
    a plain interpreter and inside pytest (same cwd, env and rootdir as the real runs)."""
    code = ("import importlib, json\n"
            f"mods = {list(CHECKED_MODULES)!r}\n"
            "print(json.dumps({m: importlib.import_module(m).__file__ for m in mods}))\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=copy, env=run_env(copy),
                          capture_output=True, text=True, check=True)
    files = json.loads(proc.stdout.strip().splitlines()[-1])
    outside = {m: f for m, f in files.items()
               if not Path(f).resolve().is_relative_to(copy.resolve())}
    if outside:
        raise RuntimeError(f"modules imported from outside the copy {copy}: {outside}")
    probe = copy / "test" / "test_zz_mutation_runner_import_probe.py"
    probe.write_text(
        "import importlib\nfrom pathlib import Path\n\n\n"
        "def test_imports_come_from_the_copy():\n"
        f"    root = Path({str(copy.resolve())!r})\n"
        f"    for name in {list(CHECKED_MODULES)!r}:\n"
        "        f = Path(importlib.import_module(name).__file__).resolve()\n"
        "        assert f.is_relative_to(root), (name, str(f))\n")
    try:
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                               str(probe.relative_to(copy))], cwd=copy, env=run_env(copy),
                              capture_output=True, text=True)
    finally:
        probe.unlink()
    if proc.returncode != 0:
        raise RuntimeError(f"inside pytest, modules come from outside the copy {copy}:\n"
                           f"{proc.stdout[-2000:]}{proc.stderr[-2000:]}")


def run_tests(copy: Path, tests: list, timeout_s: float, stop_first: bool = True) -> dict:
    cmd = [sys.executable, "-m", "pytest", *(["-x"] if stop_first else []), "-q", "-p",
           "no:cacheprovider", "-rfE", "--no-header", *tests]
    start = time.monotonic()
    try:
        proc = subprocess.run(cmd, cwd=copy, env=run_env(copy), capture_output=True,
                              text=True, timeout=timeout_s)
        rc, output = proc.returncode, proc.stdout + proc.stderr
    except subprocess.TimeoutExpired as exc:
        rc = "timeout"
        output = (exc.stdout or b"").decode(errors="replace") if isinstance(
            exc.stdout, bytes) else (exc.stdout or "")
    failures = [line.split(" ", 1)[1].split(" - ", 1)[0].strip()
                for line in output.splitlines() if line.startswith(("FAILED ", "ERROR "))]
    return {"returncode": rc, "first_failure": failures[0] if failures else None,
            "failures": failures, "seconds": time.monotonic() - start,
            "tail": "\n".join(output.splitlines()[-15:])}


# ---------------------------------------------------------------- one mutation

def run_mutation(pristine: Path, work_root: Path, mutation, tests, timeout_s,
                 stop_first: bool = True) -> dict:
    catalogue, mid, description, edits = mutation
    copy = Path(tempfile.mkdtemp(prefix=f"{mid}_", dir=work_root))
    try:
        shutil.copytree(pristine, copy, dirs_exist_ok=True)
        problems = apply_edits(copy, edits, write=True)
        if problems:  # validated before; only a race with the work tree gets here
            raise CatalogueError(f"{mid}: " + "; ".join(problems))
        result = run_tests(copy, tests, timeout_s, stop_first)
    finally:
        shutil.rmtree(copy, ignore_errors=True)
    rc = result["returncode"]
    if rc == 0:
        status = "survived"
    elif rc in (1, 2) and result["first_failure"]:
        status = "caught"
    else:
        status = "error"  # timeout, usage error, no tests: not a catch
    first = result["first_failure"] or ""
    by_oracle = Path(first.split("::")[0]).name.startswith(ORACLE_PREFIX) if first else False
    return {"catalogue": catalogue, "id": mid, "description": description,
            "caught": status == "caught", "status": status, "first_failure": first,
            "caught_by_oracle": by_oracle, "failures": result["failures"], "returncode": rc,
            "seconds": round(result["seconds"], 2),
            "tail": result["tail"] if status != "caught" else ""}


def print_table(rows) -> None:
    w_id = max([len("id")] + [len(r["id"]) for r in rows])
    w_d = min(60, max([len("description")] + [len(r["description"]) for r in rows]))
    print(f"{'id':<{w_id}}  {'description':<{w_d}}  caught  first failing test")
    print(f"{'-' * w_id}  {'-' * w_d}  ------  {'-' * 40}")
    for r in rows:
        desc = r["description"] if len(r["description"]) <= w_d else r["description"][:w_d - 3] + "..."
        caught = "yes" if r["caught"] else ("no" if r["status"] == "survived" else r["status"])
        print(f"{r['id']:<{w_id}}  {desc:<{w_d}}  {caught:<6}  {r['first_failure'] or '-'}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true", help="list the catalogue and exit")
    parser.add_argument("--only", action="append", metavar="ID",
                        help="run only this mutation (repeatable)")
    parser.add_argument("--jobs", type=int, default=2, help="parallel runs (default 2)")
    parser.add_argument("--json", metavar="PATH", help="write the results as JSON")
    parser.add_argument("--tests", nargs="+", metavar="FILE",
                        help="test files to run instead of every pure test file")
    parser.add_argument("--timeout", type=float, default=900.0,
                        help="seconds per pytest run (default 900)")
    parser.add_argument("--catalogue", action="append", choices=CATALOGUES,
                        help="run only this catalogue's mutations (repeatable)")
    parser.add_argument("--all-failures", action="store_true",
                        help="run without -x and record every failing test (slower)")
    parser.add_argument("--no-baseline", action="store_true",
                        help="skip the unmutated baseline run")
    args = parser.parse_args(argv)

    try:
        catalogue = load_catalogues()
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
        for cat, mid, description, edits in catalogue:
            mark = "BROKEN: " + "; ".join(problems[mid]) if problems[mid] else ""
            files = ", ".join(sorted({e[0] for e in edits}))
            print(f"{mid:<36} [{cat}] {description}  ({files}) {mark}")
        return 2 if any(problems.values()) else 0
    broken = {k: v for k, v in problems.items() if v}
    if broken:
        for mid, msgs in broken.items():
            for msg in msgs:
                print(f"catalogue error: {mid}: {msg}", file=sys.stderr)
        return 2

    tracked = tracked_files(REPO)
    if args.tests:
        tests = [os.path.relpath(Path(t).resolve(), REPO) for t in args.tests]
        extra = [t for t in tests if t not in tracked]
    else:
        tests = pure_test_files(REPO, tracked)
        extra = []
    if not tests:
        print("no test files to run", file=sys.stderr)
        return 2

    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="rov_mutations_") as tmp:
        work_root = Path(tmp)
        pristine = work_root / "pristine"
        make_copy(REPO, tracked + extra, pristine)
        check_imports_from(pristine)
        print(f"{len(catalogue)} mutations, {len(tests)} test files, {args.jobs} jobs; "
              f"copies under {work_root}", flush=True)

        baseline = None
        if not args.no_baseline:
            copy = work_root / "baseline"
            shutil.copytree(pristine, copy)
            check_imports_from(copy)
            baseline = run_tests(copy, tests, args.timeout)
            print(f"baseline: {'pass' if baseline['returncode'] == 0 else 'FAIL'} "
                  f"({baseline['seconds']:.1f} s)", flush=True)
            if baseline["returncode"] != 0:
                print(baseline["tail"], file=sys.stderr)
                return 2

        def one(mutation):
            row = run_mutation(pristine, work_root, mutation, tests, args.timeout,
                               not args.all_failures)
            print(f"  {row['id']}: {row['status']} ({row['seconds']:.1f} s) "
                  f"{row['first_failure']}", flush=True)
            return row

        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            rows = list(pool.map(one, catalogue))

    elapsed = time.monotonic() - started
    print()
    print_table(rows)
    survivors = [r for r in rows if not r["caught"]]
    not_oracle = [r for r in rows if r["caught"] and not r["caught_by_oracle"]]
    print(f"\n{len(rows) - len(survivors)}/{len(rows)} caught, "
          f"{len(not_oracle)} of them first by a non-oracle test; {elapsed:.0f} s in all")
    for r in survivors:
        print(f"\n{r['id']} ({r['status']}):\n{r['tail']}")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "tests": tests, "jobs": args.jobs, "seconds": round(elapsed, 1),
            "baseline_seconds": None if baseline is None else round(baseline["seconds"], 2),
            "mutations": rows}, indent=2) + "\n")
    return 1 if survivors else 0


if __name__ == "__main__":
    sys.exit(main())
