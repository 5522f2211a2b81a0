"""rov_adaptive_control.compilation: the numba switch and the cache keyed on the kernels' sources.

numba's own cache checks only the modification time of the file that defines a kernel, so a
kernel that inlines another file's kernel (rk4_sample inlines fossen.state_derivative) would
keep its stale machine code after an edit of that file. The package therefore hands numba a
cache directory named for a digest of every kernel source (compilation.KERNEL_SOURCES): these
tests edit a byte of a copy of the package and check that the digest, and with it the
directory, changes; and that NUMBA_CACHE_DIR and XDG_CACHE_HOME are honoured as documented.

Each test loads compilation.py of a copy under tmp_path as a module of its own (its
PACKAGE_DIR is the copy); numba is never imported by these loads (sys.modules["numba"] is
None while they run, so `import numba` raises ImportError as if it were not installed), and
the environment and sys.modules are restored after each test.
"""
import importlib.util
import itertools
import os
import shutil
import sys
from pathlib import Path

import pytest

import rov_adaptive_control
from rov_adaptive_control import compilation

PACKAGE_DIR = Path(rov_adaptive_control.__file__).resolve().parent
_names = itertools.count()

# One file of each entry of KERNEL_SOURCES (a nested directory too), by path in the package.
KERNEL_FILES = ("compilation.py", "products.py", "finite.py", "model/kinematics.py", "model/fossen.py",
                "control/dac.py", "control/tracking.py", "sim/integrators.py",
                "sim/reference/base.py")
# Files outside KERNEL_SOURCES: their kernels-free code does not key the cache.
OTHER_FILES = ("ros/executor.py", "io/plots.py", "cli/sim.py", "experiments/report.py",
               "parameters/declaration.py")


@pytest.fixture
def package(tmp_path) -> Path:
    """A copy of the package's sources (no byte code) under tmp_path."""
    copy = tmp_path / "rov_adaptive_control"
    shutil.copytree(PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return copy


def load_compilation(package_dir: Path, monkeypatch):
    """compilation.py of package_dir, executed as a new module (numba blocked)."""
    monkeypatch.setitem(sys.modules, "numba", None)
    name = f"_compilation_copy_{next(_names)}"
    spec = importlib.util.spec_from_file_location(name, package_dir / "compilation.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def unset(monkeypatch, name: str, how) -> None:
    """Leave the variable name out of the environment (how None) or set it empty (how ""),
    which the module counts as unset."""
    if how is None:
        monkeypatch.delenv(name, raising=False)
    else:
        monkeypatch.setenv(name, how)


def flip_a_byte(path: Path) -> None:
    """Change one byte of path (the last one, a newline, becomes a space)."""
    data = bytearray(path.read_bytes())
    data[-1] = ord(" ") if data[-1] != ord(" ") else ord("\n")
    path.write_bytes(bytes(data))


def test_the_kernel_sources_are_the_layers_that_hold_kernels():
    assert set(compilation.KERNEL_SOURCES) == {"compilation.py", "products.py", "finite.py",
                                               "model", "control", "sim"}
    for entry in compilation.KERNEL_SOURCES:
        assert (PACKAGE_DIR / entry).exists(), entry
    for name in KERNEL_FILES + OTHER_FILES:
        assert (PACKAGE_DIR / name).is_file(), name


def test_the_digest_depends_on_the_sources_not_on_where_they_are(package, monkeypatch):
    digest = compilation.kernel_sources_digest()
    assert len(digest) == 16 and int(digest, 16) >= 0
    assert compilation.kernel_sources_digest() == digest
    assert load_compilation(package, monkeypatch).kernel_sources_digest() == digest


@pytest.mark.parametrize("name", KERNEL_FILES)
def test_an_edit_of_any_kernel_source_changes_the_digest(package, monkeypatch, name):
    copy = load_compilation(package, monkeypatch)
    before = copy.kernel_sources_digest()
    original = (package / name).read_bytes()
    flip_a_byte(package / name)
    edited = copy.kernel_sources_digest()
    assert edited != before
    (package / name).write_bytes(original)
    assert copy.kernel_sources_digest() == before  # the bytes key it, not the file's mtime


@pytest.mark.parametrize("name", OTHER_FILES)
def test_an_edit_outside_the_kernel_sources_keeps_the_digest(package, monkeypatch, name):
    copy = load_compilation(package, monkeypatch)
    before = copy.kernel_sources_digest()
    flip_a_byte(package / name)
    assert copy.kernel_sources_digest() == before


def test_a_new_or_a_renamed_kernel_module_changes_the_digest(package, monkeypatch):
    copy = load_compilation(package, monkeypatch)
    before = copy.kernel_sources_digest()
    (package / "control" / "extra.py").write_text("")  # an empty file adds its name
    with_new = copy.kernel_sources_digest()
    assert with_new != before
    (package / "control" / "extra.py").rename(package / "control" / "other.py")
    assert copy.kernel_sources_digest() not in (before, with_new)
    (package / "control" / "other.py").unlink()
    assert copy.kernel_sources_digest() == before


def test_an_edited_copy_is_cached_apart_from_the_original(package, monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    copy = load_compilation(package, monkeypatch)
    before = copy.cache_dir()
    flip_a_byte(package / "model" / "fossen.py")
    after = copy.cache_dir()
    assert after != before and after.parent == before.parent
    assert after.name == f"numba-{copy.kernel_sources_digest()}"


def test_cache_dir_is_under_xdg_cache_home(package, monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    copy = load_compilation(package, monkeypatch)
    assert copy.cache_dir() == (tmp_path / "xdg" / "rov_adaptive_control"
                                / f"numba-{copy.kernel_sources_digest()}")


@pytest.mark.parametrize("xdg", [None, ""])
def test_cache_dir_defaults_to_dot_cache_in_home(package, monkeypatch, tmp_path, xdg):
    unset(monkeypatch, "XDG_CACHE_HOME", xdg)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    copy = load_compilation(package, monkeypatch)
    assert copy.cache_dir() == (tmp_path / "home" / ".cache" / "rov_adaptive_control"
                                / f"numba-{copy.kernel_sources_digest()}")


@pytest.mark.parametrize("user_value", [None, ""])
def test_numba_gets_the_keyed_directory_unless_the_user_chose_one(package, monkeypatch,
                                                                   tmp_path, user_value):
    monkeypatch.delenv("ROV_NO_NUMBA", raising=False)
    unset(monkeypatch, "NUMBA_CACHE_DIR", user_value)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    copy = load_compilation(package, monkeypatch)
    assert os.environ["NUMBA_CACHE_DIR"] == str(copy.cache_dir())
    assert Path(os.environ["NUMBA_CACHE_DIR"]).parent == tmp_path / "xdg" / "rov_adaptive_control"


def test_a_numba_cache_dir_set_by_the_user_is_kept(package, monkeypatch, tmp_path):
    monkeypatch.delenv("ROV_NO_NUMBA", raising=False)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    load_compilation(package, monkeypatch)
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "mine")


def test_rov_no_numba_leaves_numba_and_its_cache_alone(package, monkeypatch):
    monkeypatch.setenv("ROV_NO_NUMBA", "1")
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    copy = load_compilation(package, monkeypatch)
    assert "NUMBA_CACHE_DIR" not in os.environ
    assert copy.numba is None and not copy.ENABLED


def test_without_numba_a_kernel_is_the_function_itself(package, monkeypatch):
    monkeypatch.delenv("ROV_NO_NUMBA", raising=False)
    copy = load_compilation(package, monkeypatch)  # `import numba` fails: not installed
    assert copy.numba is None and not copy.ENABLED

    def f(x):
        return 2.0 * x

    assert copy.kernel(f) is f
