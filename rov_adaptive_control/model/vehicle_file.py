"""Vehicle description files (config/vehicles/<name>.yaml): read, checked, made into the model.

`load_vehicle(name_or_path)` reads one file, checks every field and returns a
VehicleDescription: the plant's VehicleParams, the payload events, the thrusters and the
controller's default M_lower. A bad file raises VehicleFileError, a ValueError whose message
has one line per bad field, naming the field, the rule and the value; nothing is built from
it. The format, field by field, is in docs/vehicles.md.

The rules: every key is known (unknown keys are refused, so a misspelt key cannot be
ignored silently); every number is a finite number (not a string: the unit is the key's,
`mass_kg` is in kg); mass > 0; the inertia and M = M_RB + M_A symmetric positive definite
(and after every payload event); the damping dissipative (D_l + D_l^T positive semidefinite
and sum_k |nu_k| nu^T D_q,k nu >= 0, see `_dissipative`); thruster directions unit vectors,
f_min <= 0 <= f_max with f_min < f_max, time constants >= 0. The plant's model
(model/fossen.py) takes M diagonal: the CG at the body origin and no products of inertia
or added-mass couplings; a file that gives them is refused with that rule.
"""
import math
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from rov_adaptive_control.model.thrusters import UNIT_TOLERANCE, Thruster, ThrusterSet
from rov_adaptive_control.model.vehicle import ATTITUDES, MassEvent, VehicleParams

PACKAGE = "rov_adaptive_control"
DEFAULT_VEHICLE = "paper_rov"
# The plant's attitude integration of a vehicle file without an `attitude` key: a unit
# quaternion (no gimbal lock); the paper's ROV says `attitude: euler`.
NEW_VEHICLE_ATTITUDE = "quaternion"
# The DOF names: rows of a wrench (forces X, Y, Z, moments K, M, N) and columns of a
# velocity (u, v, w, p, q, r), Fossen's (SNAME) notation.
FORCES = ("X", "Y", "Z", "K", "M", "N")
VELOCITIES = ("u", "v", "w", "p", "q", "r")
# Directions on which the quadratic damping's cubic form is checked (see _dissipative).
DISSIPATION_DIRECTIONS = 4000
DISSIPATION_SEED = 17
# Relative tolerance of the symmetry and semidefiniteness checks.
TOLERANCE = 1e-9


def vehicle_directories() -> tuple:
    """Where names are looked up, in order: the source tree's config/vehicles, the install
    prefixes' share/rov_adaptive_control/config/vehicles (pip's sys.prefix, colcon's
    install/<package>)."""
    here = Path(__file__).resolve()
    share = Path("share") / PACKAGE / "config" / "vehicles"
    candidates = (here.parents[2] / "config" / "vehicles", Path(sys.prefix) / share,
                  here.parents[5] / share if len(here.parents) > 5 else None)
    return tuple(dict.fromkeys(p for p in candidates if p is not None and p.is_dir()))


def vehicle_names() -> tuple:
    """The names of the vehicle files found in vehicle_directories()."""
    return tuple(sorted({p.stem for d in vehicle_directories() for p in d.glob("*.yaml")}))


def vehicle_path(name_or_path: str) -> Path:
    """The file of a vehicle: a path (has a '/' or ends in .yaml / .yml), or a name looked
    up in vehicle_directories(); ValueError naming the known vehicles otherwise."""
    text = str(name_or_path)
    if "/" in text or text.endswith((".yaml", ".yml")):
        path = Path(text).expanduser()
        if not path.is_file():
            raise ValueError(f"vehicle file {text!r} does not exist")
        return path.resolve()
    for directory in vehicle_directories():
        path = directory / f"{text}.yaml"
        if path.is_file():
            return path.resolve()
    raise ValueError(f"unknown vehicle {text!r}: the known vehicles are "
                     f"{', '.join(vehicle_names()) or 'none'} (or give a path to a .yaml file)")


class VehicleFileError(ValueError):
    """A vehicle file that breaks the rules: errors is [(field, what is wrong)], one per
    bad field; the message has them one per line."""

    def __init__(self, source: str, errors: list):
        self.source, self.errors = source, list(errors)
        lines = "\n".join(f"  {name}: {what}" for name, what in self.errors)
        super().__init__(f"vehicle file {source}: {len(self.errors)} error(s)\n{lines}")


@dataclass(frozen=True)
class PayloadEvent:
    """A payload picked up or set down: M_b and M_a diagonals step by delta_M_b, delta_M_a
    (6,) (kg and kg m^2, signed) at t_s, or at the path's mass-event time number
    path_event (0-based) when t_s is None."""
    name: str
    delta_M_b: tuple
    delta_M_a: tuple
    t_s: float = None
    path_event: int = None


@dataclass(frozen=True, eq=False)
class VehicleDescription:
    """A checked vehicle file.

    vehicle : the plant's VehicleParams. payload_events : PayloadEvent, in file order.
    thrusters : ThrusterSet, or None (the wrench acts as commanded). M_lower : (6,) the
    controller's default lower bound of M's diagonal, kg and kg m^2. K_p : (6,) the
    controller's default diagonal of K_p, 1/s, or None (the law's I/h).
    """
    name: str
    source: str
    vehicle: VehicleParams
    payload_events: tuple
    thrusters: ThrusterSet
    M_lower: tuple
    K_p: tuple = None

    def mass_events(self, path_event_times_s) -> tuple:
        """The MassEvents of the payload events, path events at path_event_times_s (s);
        an event tied to a path event the path does not have does not happen."""
        times = tuple(path_event_times_s)
        events = []
        for e in self.payload_events:
            if e.t_s is not None:
                events.append(MassEvent(e.name, e.t_s, e.delta_M_b, e.delta_M_a))
            elif e.path_event < len(times):
                events.append(MassEvent(e.name, times[e.path_event], e.delta_M_b, e.delta_M_a))
        return tuple(events)

    def wrench_bound(self):
        """tau_max (6,) the thrusters can give (ThrusterSet.wrench_bound), None without."""
        return None if self.thrusters is None else self.thrusters.wrench_bound()


def load_vehicle(name_or_path: str = DEFAULT_VEHICLE) -> VehicleDescription:
    """The checked description of a vehicle, by name (config/vehicles/<name>.yaml) or path;
    VehicleFileError (a ValueError) naming every bad field, ValueError for an unknown name."""
    path = vehicle_path(name_or_path)
    return _load(str(path), path.stat().st_mtime_ns)


@lru_cache(maxsize=32)
def _load(path: str, _mtime_ns: int) -> VehicleDescription:
    import yaml  # PyYAML: only where a file is read
    try:
        document = yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as exc:
        raise VehicleFileError(path, [("(file)", f"is not valid YAML: {exc}")]) from None
    return parse_vehicle(document, path)


def parse_vehicle(document, source: str = "<document>") -> VehicleDescription:
    """The VehicleDescription of a parsed file (a dict); VehicleFileError otherwise."""
    checker = _Checker()
    description = checker.vehicle(document, source)
    if checker.errors:
        raise VehicleFileError(source, checker.errors)
    return description


class _Checker:
    """Reads the fields, collecting one error per bad field (errors) instead of stopping at
    the first, and returns what it could read (None for a bad field)."""

    def __init__(self):
        self.errors = []

    def fail(self, name: str, what: str):
        self.errors.append((name, what))
        return None

    def keys(self, node, name: str, required: tuple, optional: tuple = ()) -> dict:
        if not isinstance(node, dict):
            self.fail(name or "(file)", f"must be a mapping of keys, got {node!r}")
            return None
        prefix = f"{name}." if name else ""
        for key in node:
            if key not in required + optional:
                self.fail(f"{prefix}{key}", "unknown key (known: "
                          f"{', '.join(required + optional)})")
        for key in required:
            if key not in node:
                self.fail(f"{prefix}{key}", "is required")
        return node

    def number(self, node, key: str, name: str, rule=None, rule_text: str = ""):
        value = node.get(key) if isinstance(node, dict) else None
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return self.fail(name, f"must be a number (the unit is the key's), got {value!r}")
        if not math.isfinite(value):
            return self.fail(name, f"must be finite, got {value!r}")
        if rule is not None and not rule(value):
            return self.fail(name, f"must be {rule_text}, got {value!r}")
        return float(value)

    def vector(self, value, name: str, n: int, rule=None, rule_text: str = ""):
        if not isinstance(value, (list, tuple)) or len(value) != n:
            return self.fail(name, f"must be a list of {n} numbers, got {value!r}")
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return self.fail(name, f"must be {n} numbers (the unit is the key's), got {value!r}")
        arr = np.array(value, dtype=float)
        if not np.all(np.isfinite(arr)):
            return self.fail(name, f"must be finite, got {value!r}")
        if rule is not None and not rule(arr):
            return self.fail(name, f"must be {rule_text}, got {value!r}")
        return arr

    def matrix(self, value, name: str, n: int):
        """A list of n numbers (a diagonal) or n lists of n numbers, as an (n, n) array."""
        if isinstance(value, (list, tuple)) and value and all(
                isinstance(row, (list, tuple)) for row in value):
            if len(value) != n:
                return self.fail(name, f"must be {n} numbers (the diagonal) or {n} rows of "
                                 f"{n}, got {len(value)} rows")
            rows = [self.vector(row, f"{name}[{i}]", n) for i, row in enumerate(value)]
            return None if any(r is None for r in rows) else np.array(rows)
        diagonal = self.vector(value, name, n)
        return None if diagonal is None else np.diag(diagonal)

    # -- the sections --------------------------------------------------------------------

    def vehicle(self, document, source: str):
        top = self.keys(document, "", ("name", "rigid_body", "hydrostatics", "added_mass",
                                       "linear_damping", "quadratic_damping", "controller"),
                        ("description", "gravity_mps2", "payload_events", "thrusters",
                         "attitude"))
        if top is None:
            return None
        name = top.get("name")
        if "name" in top and (not isinstance(name, str) or not name):
            self.fail("name", f"must be a non-empty string, got {name!r}")
        description = top.get("description")
        if description is not None and not isinstance(description, str):
            self.fail("description", f"must be a string, got {description!r}")
        g = self.number(top, "gravity_mps2", "gravity_mps2", lambda v: v > 0.0, "> 0")
        g = 9.81 if "gravity_mps2" not in top else g
        attitude = top.get("attitude", NEW_VEHICLE_ATTITUDE)
        if attitude not in ATTITUDES:
            self.fail("attitude", f"must be one of {', '.join(ATTITUDES)}, got {attitude!r}")
        mass, inertia = self.rigid_body(top.get("rigid_body"))
        M_a = self.added_mass(top.get("added_mass"))
        buoyancy = self.hydrostatics(top.get("hydrostatics"), g)
        D_l, l_couplings = self.damping(top.get("linear_damping"), "linear_damping",
                                        quadratic=False) or (None, None)
        D_q, q_couplings = self.damping(top.get("quadratic_damping"), "quadratic_damping",
                                        quadratic=True) or (None, None)
        M_b = None if mass is None or inertia is None else \
            np.concatenate([[mass] * 3, np.diagonal(inertia)])
        if M_b is not None and M_a is not None:
            self.positive_definite(np.diag(M_b) + M_a, "added_mass",
                                   "M = M_RB + M_A symmetric positive definite")
        if D_l is not None and D_q is not None:
            self.dissipative(D_l, D_q)
        events = self.payload_events(top.get("payload_events", []), M_b, M_a)
        thrusters = self.thrusters(top.get("thrusters"))
        M_lower, K_p = self.controller(top.get("controller"))
        if self.errors or None in (g, buoyancy):
            return None
        vehicle = VehicleParams(
            M_b=_floats(M_b), M_a=_floats(np.diagonal(M_a)), D_l_diag=_floats(np.diagonal(D_l)),
            D_l_couplings=l_couplings, D_q_diag=_floats(D_q[k, k, k] for k in range(6)),
            D_q_couplings=q_couplings, BG_z_m=buoyancy["BG_z_m"],
            buoyancy_ratio=buoyancy["ratio"], g_mps2=g, B_N=buoyancy["B_N"],
            r_b_m=buoyancy["r_b_m"], default_attitude=attitude)
        try:
            vehicle.validate()
        except ValueError as exc:
            self.fail("(vehicle)", str(exc))
            return None
        return VehicleDescription(name, source, vehicle, events, thrusters, M_lower, K_p)

    def rigid_body(self, node):
        node = self.keys(node, "rigid_body", ("mass_kg", "inertia_kgm2"),
                         ("centre_of_gravity_m",))
        if node is None:
            return None, None
        mass = self.number(node, "mass_kg", "rigid_body.mass_kg", lambda v: v > 0.0, "> 0")
        inertia = None
        if "inertia_kgm2" in node:
            inertia = self.matrix(node["inertia_kgm2"], "rigid_body.inertia_kgm2", 3)
        if inertia is not None:
            if not self.positive_definite(inertia, "rigid_body.inertia_kgm2",
                                          "symmetric positive definite"):
                inertia = None
            elif np.any(inertia != np.diag(np.diagonal(inertia))):
                inertia = self.fail("rigid_body.inertia_kgm2", "must be diagonal (principal "
                                    "axes): the plant's M is diagonal (model/fossen.py), "
                                    f"got {inertia.tolist()}")
        if "centre_of_gravity_m" in node:
            r_g = self.vector(node["centre_of_gravity_m"], "rigid_body.centre_of_gravity_m", 3)
            if r_g is not None and np.any(r_g != 0.0):
                self.fail("rigid_body.centre_of_gravity_m", "must be [0, 0, 0]: the body "
                          "origin is the CG (the plant's M_RB is diagonal, model/fossen.py); "
                          f"give the other positions from the CG, got {r_g.tolist()}")
        return mass, inertia

    def hydrostatics(self, node, g):
        forms = ("buoyancy_ratio", "buoyancy_N", "displaced_volume_m3")
        node = self.keys(node, "hydrostatics", ("centre_of_buoyancy_m",),
                         forms + ("water_density_kgpm3",))
        if node is None:
            return None
        given = [f for f in forms if f in node]
        if len(given) != 1:
            return self.fail("hydrostatics", "must give exactly one of buoyancy_ratio, "
                             f"buoyancy_N, displaced_volume_m3, got {given or 'none'}")
        r_b = self.vector(node.get("centre_of_buoyancy_m"), "hydrostatics.centre_of_buoyancy_m",
                          3) if "centre_of_buoyancy_m" in node else None
        out = {"ratio": 1.0, "B_N": None, "BG_z_m": 0.0, "r_b_m": None}
        if r_b is not None:
            if r_b[0] == 0.0 and r_b[1] == 0.0 and r_b[2] <= 0.0:
                out["BG_z_m"] = float(-r_b[2])      # the case study's form: CB above the CG
            else:
                out["r_b_m"] = tuple(float(v) for v in r_b)
        positive = (lambda v: v > 0.0, "> 0")
        if given == ["buoyancy_ratio"]:
            out["ratio"] = self.number(node, "buoyancy_ratio", "hydrostatics.buoyancy_ratio",
                                       *positive)
        elif given == ["buoyancy_N"]:
            out["B_N"] = self.number(node, "buoyancy_N", "hydrostatics.buoyancy_N", *positive)
        else:
            volume = self.number(node, "displaced_volume_m3", "hydrostatics.displaced_volume_m3",
                                 *positive)
            if "water_density_kgpm3" not in node:
                return self.fail("hydrostatics.water_density_kgpm3",
                                 "is required with displaced_volume_m3")
            rho = self.number(node, "water_density_kgpm3", "hydrostatics.water_density_kgpm3",
                              *positive)
            out["B_N"] = None if None in (volume, rho, g) else rho * g * volume
        if "water_density_kgpm3" in node and given != ["displaced_volume_m3"]:
            self.fail("hydrostatics.water_density_kgpm3", "only goes with displaced_volume_m3")
        if r_b is None or None in (out["ratio"],) or (given != ["buoyancy_ratio"]
                                                       and out["B_N"] is None):
            return None
        return out

    def added_mass(self, value):
        if value is None:
            return None
        M_a = self.matrix(value, "added_mass", 6)
        if M_a is None:
            return None
        if not self.symmetric(M_a, "added_mass"):
            return None
        if np.any(M_a != np.diag(np.diagonal(M_a))):
            return self.fail("added_mass", "must be diagonal: the plant's M_A is diagonal "
                             "(model/fossen.py, C_A of Fossen eq. 6.43 for a diagonal M_A); "
                             "off-diagonal entries are not supported")
        if np.any(np.diagonal(M_a) < 0.0):
            return self.fail("added_mass", "diagonal must be >= 0 (tables list -X_udot, ...: "
                             f"give the magnitudes), got {np.diagonal(M_a).tolist()}")
        return M_a

    def damping(self, node, name: str, quadratic: bool):
        node = self.keys(node, name, ("diagonal",), ("couplings",))
        if node is None:
            return None
        diagonal = self.vector(node.get("diagonal"), f"{name}.diagonal", 6,
                               lambda a: np.all(a >= 0.0), ">= 0 (damping opposes motion: "
                               "tables list -X_u, ...: give the magnitudes)")
        if diagonal is None:
            return None
        D = np.zeros((6, 6, 6)) if quadratic else np.diag(diagonal)
        if quadratic:
            for k in range(6):
                D[k, k, k] = diagonal[k]
        couplings = node.get("couplings", [])
        if not isinstance(couplings, list):
            self.fail(f"{name}.couplings", f"must be a list, got {couplings!r}")
            return None
        seen = []
        ok = True
        for i, entry in enumerate(couplings):
            label = f"{name}.couplings[{i}]"
            fields_ = ("speed", "row", "col", "value") if quadratic else ("row", "col", "value")
            entry = self.keys(entry, label, fields_)
            if entry is None or any(f not in entry for f in fields_):
                ok = False
                continue
            row, col = entry["row"], entry["col"]
            speed = entry.get("speed", None)
            if row not in FORCES or col not in VELOCITIES or (
                    quadratic and speed not in VELOCITIES):
                ok = self.fail(label, f"row must be one of {FORCES}, col (and speed) one of "
                               f"{VELOCITIES}, got {entry!r}") is not None
                continue
            r, c = FORCES.index(row), VELOCITIES.index(col)
            k = VELOCITIES.index(speed) if quadratic else None
            value = self.number(entry, "value", f"{label}.value")
            if value is None:
                ok = False
                continue
            on_diagonal = (r == c == k) if quadratic else (r == c)
            if on_diagonal or ((k, r, c) if quadratic else (r, c)) in seen:
                ok = self.fail(label, "must be off the diagonal (the diagonal is given in "
                               "`diagonal`) and given once, got "
                               f"{entry!r}") is not None
                continue
            seen.append((k, r, c) if quadratic else (r, c))
            if quadratic:
                D[k, r, c] = value
            else:
                D[r, c] = value
        return (D, tuple(key + (float(D[key]),) for key in seen)) if ok else None

    def dissipative(self, D_l, D_q) -> bool:
        what = _dissipative(D_l, D_q)
        if what:
            self.fail("linear_damping" if what.startswith("D_l") else "quadratic_damping",
                      f"must be dissipative: {what}")
        return not what

    def symmetric(self, A, name: str) -> bool:
        if np.max(np.abs(A - A.T)) > TOLERANCE * max(1.0, np.max(np.abs(A))):
            self.fail(name, f"must be symmetric, got {A.tolist()}")
            return False
        return True

    def positive_definite(self, A, name: str, rule: str) -> bool:
        if not self.symmetric(A, name):
            return False
        try:
            np.linalg.cholesky(A)
        except np.linalg.LinAlgError:
            self.fail(name, f"makes a matrix that is not {rule}: eigenvalues "
                      f"{np.linalg.eigvalsh(A).tolist()}")
            return False
        return True

    def payload_events(self, node, M_b, M_a) -> tuple:
        if not isinstance(node, list):
            self.fail("payload_events", f"must be a list, got {node!r}")
            return ()
        events = []
        names = set()
        for i, entry in enumerate(node):
            label = f"payload_events[{i}]"
            entry = self.keys(entry, label, ("name", "delta_mass_kg", "delta_inertia_kgm2",
                                             "delta_added_mass"), ("t_s", "at_path_event"))
            if entry is None:
                continue
            name = entry.get("name")
            if not isinstance(name, str) or not name or name in names:
                self.fail(f"{label}.name", f"must be a non-empty string, unique, got {name!r}")
            names.add(name)
            when = [k for k in ("t_s", "at_path_event") if k in entry]
            t_s = path_event = None
            if len(when) != 1:
                self.fail(label, f"must give exactly one of t_s, at_path_event, got {when}")
            elif when == ["t_s"]:
                t_s = self.number(entry, "t_s", f"{label}.t_s", lambda v: v >= 0.0, ">= 0")
            else:
                path_event = entry["at_path_event"]
                if isinstance(path_event, bool) or not isinstance(path_event, int) \
                        or path_event < 0:
                    path_event = self.fail(f"{label}.at_path_event", "must be an integer >= 0 "
                                           f"(the path's mass-event number), got {path_event!r}")
            dm = self.number(entry, "delta_mass_kg", f"{label}.delta_mass_kg")
            dI = self.vector(entry.get("delta_inertia_kgm2"), f"{label}.delta_inertia_kgm2", 3) \
                if "delta_inertia_kgm2" in entry else None
            dA = self.vector(entry.get("delta_added_mass"), f"{label}.delta_added_mass", 6) \
                if "delta_added_mass" in entry else None
            if None in (dm, name) or dI is None or dA is None or (t_s is None
                                                                  and path_event is None):
                continue
            delta_M_b = tuple(float(v) for v in np.concatenate([[dm] * 3, dI]))
            events.append(PayloadEvent(name, delta_M_b, tuple(float(v) for v in dA), t_s,
                                       path_event))
        # M stays positive definite after each event, in the order they can happen (file
        # order: path events come in their order, timed events where the file puts them).
        if M_b is not None and M_a is not None:
            b, a = M_b.copy(), np.diagonal(M_a).copy()
            for i, e in enumerate(events):
                b, a = b + np.asarray(e.delta_M_b), a + np.asarray(e.delta_M_a)
                if np.any(b <= 0.0) or np.any(a < 0.0):
                    self.fail(f"payload_events[{i}]", "must leave M_b > 0 and M_a >= 0 "
                              f"(M positive definite), leaves M_b {b.tolist()}, M_a "
                              f"{a.tolist()}")
        return tuple(events)

    def thrusters(self, node):
        if node is None:
            return None
        if not isinstance(node, list) or not node:
            return self.fail("thrusters", f"must be a non-empty list, got {node!r}")
        out, names = [], set()
        for i, entry in enumerate(node):
            label = f"thrusters[{i}]"
            entry = self.keys(entry, label, ("name", "position_m", "direction", "f_min_N",
                                             "f_max_N"), ("time_constant_s",))
            if entry is None:
                continue
            name = entry.get("name")
            if not isinstance(name, str) or not name or name in names:
                self.fail(f"{label}.name", f"must be a non-empty string, unique, got {name!r}")
                name = None
            names.add(name)
            position = self.vector(entry.get("position_m"), f"{label}.position_m", 3)
            direction = self.vector(entry.get("direction"), f"{label}.direction", 3,
                                    lambda d: abs(np.linalg.norm(d) - 1.0) <= UNIT_TOLERANCE,
                                    f"a unit vector (norm 1 +- {UNIT_TOLERANCE:g})")
            f_min = self.number(entry, "f_min_N", f"{label}.f_min_N", lambda v: v <= 0.0,
                                "<= 0 (the largest reverse thrust, negative)")
            f_max = self.number(entry, "f_max_N", f"{label}.f_max_N", lambda v: v >= 0.0,
                                ">= 0 (the largest forward thrust)")
            if f_min is not None and f_max is not None and not f_min < f_max:
                self.fail(label, f"must have f_min_N < f_max_N, got {f_min!r}, {f_max!r}")
                f_min = None
            tau = self.number(entry, "time_constant_s", f"{label}.time_constant_s",
                              lambda v: v >= 0.0, ">= 0") if "time_constant_s" in entry else 0.0
            if not any(v is None for v in (name, position, direction, f_min, f_max, tau)):
                out.append(Thruster(name, tuple(float(v) for v in position),
                                    tuple(float(v) for v in direction), f_min, f_max, tau))
        return ThrusterSet(tuple(out)) if len(out) == len(node) else None

    def controller(self, node):
        """(M_lower (6,), K_p (6,) or None): the controller's defaults (docs/vehicles.md)."""
        node = self.keys(node, "controller", ("M_lower",), ("K_p",))
        if node is None:
            return None, None
        M_lower = self.vector(node.get("M_lower"), "controller.M_lower", 6,
                              lambda a: np.all(a > 0.0), "> 0 (positive definite)")
        K_p = self.vector(node["K_p"], "controller.K_p", 6, lambda a: np.all(a >= 0.0),
                          ">= 0 (1/s)") if "K_p" in node else None
        return (None if M_lower is None else _floats(M_lower),
                None if K_p is None else _floats(K_p))


def _floats(values) -> tuple:
    return tuple(float(v) for v in values)


def _dissipative(D_l, D_q) -> str:
    """"" if D(|nu|) = D_l + sum_k |nu_k| D_q,k is dissipative, else what is not.

    nu^T D(|nu|) nu = nu^T D_l nu + c(nu) with c(nu) = sum_k |nu_k| nu^T D_q,k nu, cubic and
    homogeneous: nu^T D(|nu|) nu >= 0 at every nu (every speed) exactly when D_l + D_l^T
    is positive semidefinite (checked by its eigenvalues) and c >= 0 on the unit sphere.
    c is checked at the 12 axis directions +-e_i, the 60 (+-e_i +-e_j)/sqrt(2) and
    DISSIPATION_DIRECTIONS seeded random directions: a numerical check (a coupling of a
    block is bounded by the diagonals it leans on), exact for a diagonal D_q.
    """
    sym = 0.5 * (D_l + D_l.T)
    eigen = np.linalg.eigvalsh(sym)
    if eigen[0] < -TOLERANCE * max(1.0, np.max(np.abs(eigen))):
        return f"D_l + D_l^T must be positive semidefinite, eigenvalues/2 {eigen.tolist()}"
    eye = np.eye(6)
    directions = [s * e for e in eye for s in (1.0, -1.0)]
    for i in range(6):
        for j in range(i + 1, 6):
            directions += [(a * eye[i] + b * eye[j]) / math.sqrt(2.0)
                           for a in (1.0, -1.0) for b in (1.0, -1.0)]
    random = np.random.default_rng(DISSIPATION_SEED).standard_normal((DISSIPATION_DIRECTIONS, 6))
    nu = np.vstack([np.array(directions), random / np.linalg.norm(random, axis=1)[:, None]])
    c = np.einsum("nk,nr,krc,nc->n", np.abs(nu), nu, D_q, nu)
    scale = max(1.0, float(np.max(np.abs(D_q))))
    worst = int(np.argmin(c))
    if c[worst] < -TOLERANCE * scale:
        return (f"sum_k |nu_k| nu^T D_q,k nu = {c[worst]:.6g} < 0 at nu = "
                f"{np.round(nu[worst], 4).tolist()}: the couplings outweigh the diagonal")
    return ""
