"""What a parameter is: one ParameterDeclaration per parameter, a NodeParameters per node.

A declaration holds everything every front end needs: the name, the type, the default, the
unit, the range, the description, whether it is live, and the per-value rule (type, length,
finite, range, one of, and an optional extra check). `validate` is that rule: it returns the
value as the node uses it or raises ValueError naming the parameter and the value. Where the
core owns a value's rule (the supervisor's limits), the declaration takes default and range
from the core and `validate` hands the value to the core's check (`validator`), so that the
value is checked in one place.

Rules that tie several values together belong to the core when the core has them (the DAC
sampling conditions (42)-(43), symmetry and positive definiteness of the gains, h sigma < 1);
a NodeParameters carries the few that only exist at a node's interface (`relations`).

No ROS here: ros/parameters.py turns a declaration into a ParameterDescriptor,
parameters/flags.py into an argparse option, parameters/param_files.py into YAML.
"""
import math
from dataclasses import dataclass
from typing import Callable, Optional

# The ROS 2 parameter types used (rcl_interfaces/ParameterType names, lower case).
BOOL = "bool"
INTEGER = "integer"
DOUBLE = "double"
STRING = "string"
DOUBLE_ARRAY = "double_array"
STRING_ARRAY = "string_array"
KINDS = (BOOL, INTEGER, DOUBLE, STRING, DOUBLE_ARRAY, STRING_ARRAY)
ARRAY_KINDS = (DOUBLE_ARRAY, STRING_ARRAY)
_KIND_TEXT = {BOOL: "true or false", INTEGER: "an integer", DOUBLE: "a number",
              STRING: "a string", DOUBLE_ARRAY: "a list of numbers",
              STRING_ARRAY: "a list of strings"}

UNSET = "unset"


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def value_text(value) -> str:
    """A value as YAML and `-p name:=value` read it back: floats with repr (exact), true /
    false, lists in brackets, strings plain unless YAML would read them as something else."""
    if value is None:
        return UNSET
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(value_text(v) for v in value) + "]"
    if isinstance(value, str):
        return value if _plain_yaml_string(value) else "'" + value.replace("'", "''") + "'"
    return str(value)


def _plain_yaml_string(text: str) -> bool:
    """Whether YAML reads `text` unquoted back as the same string."""
    if not text or text.lower() in ("true", "false", "yes", "no", "on", "off", "null", "~"):
        return False
    if text[0] not in "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ_/":
        return False
    return all(c.isalnum() or c in "_/.-" for c in text)


@dataclass(frozen=True)
class ParameterDeclaration:
    """One parameter of a node.

    kind : one of KINDS. default : the declared default; None = declared by type only
    ("unset", the node then chooses, as K_p = I/h). unit : SI unit of the value (of each
    element for arrays), "" for counts, names and flags. bounds : (lo, hi), inclusive, of the
    value or of each element. lengths : allowed lengths of an array (empty: any). choices :
    allowed values of a string. live : a set while the node runs takes effect (else the
    parameter is read-only: structure, read once at start). locked_by : name of a bool
    parameter of the same node that, true at start, makes this one read-only as well.
    rule : text of a rule that involves other values and is enforced by the core or by the
    node's relations (shown in the descriptor and the README). check : an extra per-value
    rule, value -> "" or what is wrong with it; check_text says it in words.
    validator : the core's check of a value the core owns (the supervisor's limits,
    control/safety_limits.py:limit_value), value -> the value as the core keeps it, or
    ValueError naming the parameter and the value. It is then the value's only check: the
    declaration's own type, length, finite and range checks are not run, and kind, bounds and
    lengths only describe the core's rule (descriptor, README, --help, YAML).
    """
    name: str
    kind: str
    default: object
    description: str
    unit: str = ""
    bounds: Optional[tuple] = None
    lengths: tuple = ()
    choices: tuple = ()
    live: bool = False
    locked_by: str = ""
    rule: str = ""
    check: Optional[Callable] = None
    check_text: str = ""
    validator: Optional[Callable] = None

    @property
    def read_only(self) -> bool:
        """Read-only whatever the other parameters say (locked_by may add to it)."""
        return not self.live

    @property
    def is_array(self) -> bool:
        return self.kind in ARRAY_KINDS

    def described(self) -> str:
        """The description with the unit, as ros2 param describe and --help show it."""
        return f"{self.description} [{self.unit}]" if self.unit else self.description

    def bounds_text(self) -> str:
        if self.bounds is None:
            return ""
        lo, hi = self.bounds
        fmt = (lambda v: str(int(v))) if self.kind == INTEGER else (lambda v: f"{v:.12g}")
        return f"[{fmt(lo)}, {fmt(hi)}]" + (" each" if self.is_array else "")

    def constraints(self) -> str:
        """Every rule besides type and range in words: lengths, one of, check, rule."""
        parts = []
        if self.lengths:
            parts.append(" or ".join(map(str, self.lengths)) + " elements")
        if self.choices:
            parts.append("one of: " + ", ".join(self.choices))
        if self.check_text:
            parts.append(self.check_text)
        if self.locked_by:
            parts.append(f"read-only when {self.locked_by} is true")
        if self.rule:
            parts.append(self.rule)
        return "; ".join(parts)

    def validate(self, value):
        """The value as the node uses it (float for a double, a list for an array), or
        ValueError naming the parameter, the value and the rule it breaks."""
        if value is None:
            if self.default is None:
                return None
            raise ValueError(f"{self.name} must be set ({_KIND_TEXT[self.kind]}), got None")
        if self.validator is not None:
            value = self.validator(value)
            return list(value) if self.is_array else value
        value = self._typed(value)
        if self.is_array:
            if self.lengths and len(value) not in self.lengths:
                raise ValueError(f"{self.name} must have {' or '.join(map(str, self.lengths))} "
                                 f"elements, got {len(value)}: {value!r}")
            for i, element in enumerate(value):
                self._check_element(f"{self.name}[{i}]", element)
        else:
            self._check_element(self.name, value)
        if self.check is not None:
            wrong = self.check(value)
            if wrong:
                raise ValueError(f"{self.name} = {value!r}: {wrong}")
        return value

    def _typed(self, value):
        kind = self.kind
        if kind == BOOL and isinstance(value, bool):
            return value
        if kind == INTEGER and isinstance(value, int) and not isinstance(value, bool):
            return int(value)
        if kind == DOUBLE and _is_number(value):
            return float(value)
        if kind == STRING and isinstance(value, str):
            return value
        if kind in ARRAY_KINDS and not isinstance(value, (str, bytes, dict)):
            try:
                elements = list(value)
            except TypeError:
                elements = None
            if elements is not None:
                if kind == DOUBLE_ARRAY and all(_is_number(v) for v in elements):
                    return [float(v) for v in elements]
                if kind == STRING_ARRAY and all(isinstance(v, str) for v in elements):
                    return elements
        raise ValueError(f"{self.name} must be {_KIND_TEXT[kind]}, got {value!r}")

    def _check_element(self, label: str, value) -> None:
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"{label} must be finite, got {value!r}")
        if self.bounds is not None:
            lo, hi = self.bounds
            if not lo <= value <= hi:
                unit = f" {self.unit}" if self.unit else ""
                raise ValueError(f"{label} = {value!r} is outside [{lo:g}, {hi:g}]{unit}")
        if self.choices and value not in self.choices:
            raise ValueError(f"{self.name} must be one of {self.choices}, got {value!r}")


@dataclass(frozen=True)
class NodeParameters:
    """The declarations of one node, in declaration order.

    relations : functions of the node's values (a dict by name) that raise ValueError naming
    the parameters when a combination is invalid; only the rules no core object checks (the
    core checks its own when the node builds it).
    """
    node: str
    parameters: tuple
    relations: tuple = ()

    def __post_init__(self):
        names = [p.name for p in self.parameters]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.node}: a parameter is declared twice in {names}")

    def __iter__(self):
        return iter(self.parameters)

    def __contains__(self, name: str) -> bool:
        return any(p.name == name for p in self.parameters)

    def __getitem__(self, name: str) -> ParameterDeclaration:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(f"{self.node} declares no parameter {name!r}")

    def names(self) -> tuple:
        return tuple(p.name for p in self.parameters)

    def defaults(self) -> dict:
        return {p.name: p.default for p in self.parameters}

    def locked_by(self, switch: str) -> tuple:
        """Names of the parameters that `switch` makes read-only."""
        return tuple(p.name for p in self.parameters if p.locked_by == switch)

    def validate(self, values: dict) -> dict:
        """Every value (the default where `values` has none) by its declaration, then the
        relations; the validated values by name."""
        out = {p.name: p.validate(values.get(p.name, p.default)) for p in self.parameters}
        self.check_relations(out)
        return out

    def validate_changes(self, changes: dict, current: dict) -> dict:
        """A set of `changes` (name -> value, names of this node only) on top of the
        `current` values: each change by its declaration, then the relations on the merged
        values; the merged values. ValueError naming the parameter otherwise."""
        merged = dict(current)
        for name, value in changes.items():
            merged[name] = self[name].validate(value)
        self.check_relations(merged)
        return merged

    def check_relations(self, values: dict) -> None:
        for relation in self.relations:
            relation(values)
