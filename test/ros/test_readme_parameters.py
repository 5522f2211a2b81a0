"""The README's parameter table (header `| Node | Parameter | Default | Unit / range |`, one
row per parameter, "name (RO)" for read-only ones) lists exactly the parameters the nodes
declare, with their read-only flags and defaults. Regenerate the table with
`python -m rov_adaptive_control.ros.param_table`."""
import re
from pathlib import Path

from rov_adaptive_control.ros.param_table import HEADER, RO_MARK, declared_parameters, format_value

README = Path(__file__).resolve().parents[2] / "README.md"


def readme_table() -> dict:
    """{(node, parameter): (read_only, default cell)} of the README's table, read now (the
    README is edited by hand)."""
    lines = README.read_text().splitlines()
    assert HEADER in lines, f"{README} has no table with the header {HEADER}"
    rows = {}
    for line in lines[lines.index(HEADER) + 2:]:
        if not line.startswith("|"):
            break
        # split on pipes not escaped as \| (descriptions mention |tau_i|)
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        assert len(cells) == 4, f"README parameter row without 4 cells: {line!r}"
        node, param, default, _unit = cells
        read_only = param.endswith(RO_MARK.strip())
        name = param[:-len(RO_MARK)] if read_only else param
        assert (node, name) not in rows, f"README lists {node} {name} twice"
        rows[(node, name)] = (read_only, default)
    return rows


def test_readme_parameter_table_matches_the_declarations(ros_context):
    declared = {(p.node, p.name): (p.read_only, format_value(p.default))
                for p in declared_parameters(ros_context)}
    documented = readme_table()
    assert sorted(set(declared) - set(documented)) == [], "declared but not in the README"
    assert sorted(set(documented) - set(declared)) == [], "in the README but not declared"
    wrong = {key: {"README": documented[key], "declared": declared[key]}
             for key in declared if documented[key] != declared[key]}
    assert wrong == {}, "(read-only, default) differ"
