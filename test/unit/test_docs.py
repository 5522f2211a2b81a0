"""The docs stay true to the code and to the tree.

- Every code reference `package.module:attribute` (a dotted attribute for class members,
  `module:Class.method`) in docs/equations.md and docs/architecture.md resolves: the module
  imports and each attribute exists. A renamed or removed function fails here.
- Every relative link `[text](target)` in README.md and the Markdown files under docs/ points
  at an existing file (a fragment `#...` is ignored; http(s) and mailto links are not checked).
"""
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
REFERENCING_DOCS = ("docs/equations.md", "docs/architecture.md")
REFERENCE = re.compile(r"\b(rov_adaptive_control(?:\.[A-Za-z_]\w*)*)"
                       r":([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)")
LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")


def code_references(text: str) -> list:
    """(module, attribute path) of every reference in a Markdown text, in order."""
    return [(m.group(1), m.group(2)) for m in REFERENCE.finditer(text)]


def relative_links(text: str) -> list:
    """Link targets that name a file of the repository (no scheme, no pure fragment)."""
    targets = []
    for match in LINK.finditer(text):
        target = match.group(1)
        if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue
        targets.append(target.split("#", 1)[0])
    return targets


def resolve(module: str, attribute: str):
    """The object `module:attribute` names; AssertionError saying which step failed."""
    try:
        obj = importlib.import_module(module)
    except ImportError as exc:
        raise AssertionError(f"{module}:{attribute}: module {module} does not import: {exc}")
    walked = module
    for part in attribute.split("."):
        if not hasattr(obj, part):
            raise AssertionError(f"{module}:{attribute}: {walked} has no attribute {part!r}")
        obj = getattr(obj, part)
        walked += f".{part}"
    return obj


def _references():
    found = []
    for doc in REFERENCING_DOCS:
        path = ROOT / doc
        if path.exists():
            found += [(doc, m, a) for m, a in dict.fromkeys(code_references(path.read_text()))]
    return found


def _link_docs():
    return ["README.md"] + sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md"))


def test_the_referencing_docs_exist_and_hold_references():
    for doc in REFERENCING_DOCS:
        assert (ROOT / doc).is_file(), doc
    assert len(_references()) >= 60


def _reference_params():
    """One case per reference; those into the ROS layer import rclpy, so they carry the
    `ros` marker and stay out of the pure suite."""
    return [pytest.param(d, m, a, id=f"{d.split('/')[-1]}:{m.split('.', 1)[-1]}:{a}",
                         marks=[pytest.mark.ros] if m.startswith("rov_adaptive_control.ros")
                         else [])
            for d, m, a in _references()]


@pytest.mark.parametrize("doc, module, attribute", _reference_params())
def test_code_reference_resolves(doc, module, attribute):
    resolve(module, attribute)


@pytest.mark.parametrize("doc", _link_docs())
def test_relative_links_point_at_files(doc):
    path = ROOT / doc
    missing = [t for t in relative_links(path.read_text())
               if not (path.parent / t).resolve().exists()]
    assert not missing, f"{doc}: links to missing files: {missing}"


def test_the_extractors_and_the_resolver_can_fail():
    text = ("see `rov_adaptive_control.model.kinematics:J` and "
            "rov_adaptive_control.control.laws:DAC.step; [a](docs/x.md#s) ![f](fig.png) "
            "[web](https://example.org) [here](#top) `package.module:attribute`")
    assert code_references(text) == [("rov_adaptive_control.model.kinematics", "J"),
                                     ("rov_adaptive_control.control.laws", "DAC.step")]
    assert relative_links(text) == ["docs/x.md", "fig.png"]
    assert callable(resolve("rov_adaptive_control.control.laws", "DAC.step"))
    with pytest.raises(AssertionError, match="has no attribute 'no_such_method'"):
        resolve("rov_adaptive_control.control.laws", "DAC.no_such_method")
    with pytest.raises(AssertionError, match="does not import"):
        resolve("rov_adaptive_control.no_such_module", "f")
