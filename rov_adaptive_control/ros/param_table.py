"""The README's parameter table, generated from what the nodes actually declare.

    python -m rov_adaptive_control.ros.param_table > table.md

Each node class is instantiated in a private rclpy Context while Node.declare_parameter is
wrapped, so that the table shows the declared defaults (not values a node writes back, such as
the controller's K_p = I/h) with their descriptors. Parameters rclpy declares on every node
(use_sim_time, start_type_description_service) are left out. Columns:
| Node | Parameter | Default | Unit / range |; a read-only parameter is written "name (RO)".
"""
import contextlib
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

HEADER = "| Node | Parameter | Default | Unit / range |"
RO_MARK = " (RO)"
UNSET = "unset"


@dataclass(frozen=True)
class DeclaredParameter:
    """One parameter as declared: node name, parameter name, the default passed to
    declare_parameter (None when declared by type only, i.e. unset) and its descriptor."""
    node: str
    name: str
    default: object
    descriptor: object

    @property
    def read_only(self) -> bool:
        return bool(self.descriptor.read_only)


def format_value(value) -> str:
    """A default as the table writes it: YAML-like, floats with repr (exact)."""
    if value is None:
        return UNSET
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return str(value)


def _range_text(descriptor) -> str:
    if descriptor.integer_range:
        r = descriptor.integer_range[0]
        return f"[{r.from_value}, {r.to_value}]"
    if descriptor.floating_point_range:
        r = descriptor.floating_point_range[0]
        return f"[{r.from_value:.12g}, {r.to_value:.12g}]"
    return ""


def unit_range_text(descriptor) -> str:
    """Description (unit), range, constraints; pipes escaped for markdown."""
    parts = [descriptor.description, _range_text(descriptor), descriptor.additional_constraints]
    return "; ".join(p for p in parts if p).replace("|", "\\|")


@contextlib.contextmanager
def _recording_declarations(calls: list):
    """Wrap rclpy Node.declare_parameter so that every call appends (node, name, default,
    descriptor) to calls; restored on exit."""
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    original = Node.declare_parameter

    def declare_parameter(self, name, value=None, descriptor=None, ignore_override=False):
        default = None if isinstance(value, Parameter.Type) else value
        calls.append((self.get_name(), name, default, descriptor))
        return original(self, name, value, descriptor, ignore_override)

    Node.declare_parameter = declare_parameter
    try:
        yield
    finally:
        Node.declare_parameter = original


def node_classes(scratch_dir: Path) -> list:
    """(node class, parameter overrides) of every node of the package. The overrides only
    keep the instances harmless (the recorder's file in scratch_dir, no fixed TCP port)."""
    from rclpy.parameter import Parameter

    from rov_adaptive_control.ros.nodes.controller import ControllerNode
    from rov_adaptive_control.ros.nodes.foxglove_bridge import FoxgloveBridgeNode
    from rov_adaptive_control.ros.nodes.recorder import RecorderNode
    from rov_adaptive_control.ros.nodes.reference import ReferenceNode
    from rov_adaptive_control.ros.nodes.plant import PlantNode

    scratch = Path(scratch_dir) / "scratch.mcap"
    return [(PlantNode, []), (ReferenceNode, []), (ControllerNode, []),
            (RecorderNode, [Parameter("output", value=str(scratch))]),
            (FoxgloveBridgeNode, [Parameter("port", value=0)])]


def declared_parameters(context) -> list:
    """[DeclaredParameter] of every node, in declaration order, built in `context` (an
    initialised rclpy Context)."""
    from rclpy.node import Node

    builtin = []
    with _recording_declarations(builtin):
        Node("param_table_probe", context=context).destroy_node()
    builtin_names = {name for _node, name, *_ in builtin}
    out = []
    with tempfile.TemporaryDirectory(prefix="param_table_") as scratch_dir:
        for cls, overrides in node_classes(Path(scratch_dir)):
            calls = []
            with _recording_declarations(calls):
                node = cls(context=context, parameter_overrides=overrides)
            node.destroy_node()
            out += [DeclaredParameter(n, name, default, descriptor)
                    for n, name, default, descriptor in calls if name not in builtin_names]
    return out


def table_rows(params) -> list:
    """Markdown rows (no header) of DeclaredParameters."""
    return [f"| {p.node} | {p.name}{RO_MARK if p.read_only else ''} | "
            f"{format_value(p.default)} | {unit_range_text(p.descriptor)} |" for p in params]


def markdown_table(params) -> str:
    return "\n".join([HEADER, "|---|---|---|---|", *table_rows(params)]) + "\n"


def main() -> int:
    import os

    import rclpy

    # The nodes only exist for a moment; keep their DDS traffic on this machine.
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        sys.stdout.write(markdown_table(declared_parameters(context)))
    finally:
        rclpy.try_shutdown(context=context)
    return 0


if __name__ == "__main__":
    sys.exit(main())
