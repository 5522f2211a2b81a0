"""Every conversion between ROS messages and the core's numpy arrays, in one place.

Frames (docs/equations.md §1, Conventions): poses in the earth frame `world_ned` (NED, z
down), body velocities and wrenches in `base_link_frd` (FRD). The attitude travels as the unit
quaternion of R_zyx(phi, theta, psi) and comes back as zyx Euler angles; psi therefore comes
back wrapped to (-pi, pi] -- every consumer in the core (pose_error, J) is invariant to that.

Time: every stamp in this system is mission time t_n = n h (s since the start of the run,
i.e. the simulated /clock). A stamp is mapped back to its sample index n with
`sample_index`, and the float t_n is always recomputed as n * h, exactly as
`rov_adaptive_control.sim.closed_loop.simulate` computes it, never taken from the nanoseconds.
"""
import math
import struct

import numpy as np

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Transform, Twist, TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import Float64MultiArray, Header, MultiArrayDimension
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from rov_adaptive_control.model.kinematics import euler_to_quaternion, quaternion_to_euler
from rov_adaptive_control.sim.reference import ReferenceSample

WORLD_FRAME = "world_ned"
BODY_FRAME = "base_link_frd"
# The joint name of the single "joint" (the vehicle) of the reference window.
WINDOW_JOINT = "base_link_frd"
NS_PER_S = 1_000_000_000
# | |q| - 1 | above this is a corrupt attitude (refused); below it q is renormalised.
QUATERNION_NORM_TOLERANCE = 0.01


class InputError(ValueError):
    """A message refused on the way in; kind names the rule for counting: "stamp",
    "non_finite", "quaternion", "frame", "range" or "structure"."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind


def _finite(*values) -> bool:
    return all(math.isfinite(v) for v in values)


# --- time ---------------------------------------------------------------------------------

def seconds_to_stamp(t_s: float) -> Time:
    """builtin_interfaces/Time of t_s >= 0 s, rounded to the nearest nanosecond."""
    if not math.isfinite(t_s) or t_s < 0.0:
        raise ValueError(f"stamp time must be finite and >= 0, got {t_s!r}")
    total_ns = int(round(t_s * NS_PER_S))
    return Time(sec=total_ns // NS_PER_S, nanosec=total_ns % NS_PER_S)


def stamp_to_ns(stamp: Time) -> int:
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def stamp_to_seconds(stamp: Time) -> float:
    """Float seconds of a stamp (for display; use sample_index to find a sample)."""
    return stamp_to_ns(stamp) / NS_PER_S


def sample_stamp(n: int, h_s: float) -> Time:
    """The stamp of sample n: t_n = n h."""
    return seconds_to_stamp(n * h_s)


def sample_index(stamp: Time, h_s: float, tolerance_s: float = 1e-6) -> int:
    """n with |stamp - n h| <= tolerance_s; ValueError when the stamp is off the sample grid
    (e.g. a publisher running at another h)."""
    return sample_index_ns(stamp_to_ns(stamp), h_s, tolerance_s)


def header_stamp_ns(raw: bytes) -> int:
    """The header stamp, ns, of a serialized (CDR) message whose first field is a
    std_msgs/Header (Odometry, WrenchStamped...), read without deserializing it: after the
    4-byte encapsulation (its second byte: 1 little-endian, 0 big-endian) come stamp.sec
    (int32) and stamp.nanosec (uint32). InputError ("structure") for anything else."""
    sec, nanosec = struct.unpack_from(_cdr_byte_order(raw) + "iI", raw, 4)
    return sec * NS_PER_S + nanosec


def _cdr_byte_order(raw: bytes) -> str:
    """struct's byte order of a CDR message (XCDR1: encapsulation 0 0 big-endian, 0 1
    little-endian); InputError ("structure") for anything else or fewer than 12 bytes."""
    if len(raw) < 12 or raw[0] != 0 or raw[1] not in (0, 1):
        raise InputError("structure", f"not a CDR message with a header ({len(raw)} bytes)")
    return "<" if raw[1] else ">"


def _cdr_string(raw: bytes, offset: int, order: str) -> tuple:
    """(text, offset after it) of the CDR string at payload offset `offset` (from the end of
    the 4-byte encapsulation): a uint32 length (with the NUL), aligned to 4, then the bytes."""
    offset += -offset % 4
    (length,) = struct.unpack_from(order + "I", raw, 4 + offset)
    start = 4 + offset + 4
    if length < 1 or start + length > len(raw) or raw[start + length - 1] != 0:
        raise InputError("structure", "a string of the message runs past its bytes")
    return raw[start:start + length - 1].decode(), offset + 4 + length


# nav_msgs/Odometry after its two frame ids: pose (position 3, orientation x y z w), its
# covariance 36, twist (linear 3, angular 3), its covariance 36, all float64.
_ODOMETRY_DOUBLES = 3 + 4 + 36 + 6 + 36


class _Quaternion:
    """x, y, z, w of a quaternion read from bytes (what quaternion_msg_to_wxyz reads)."""
    __slots__ = ("x", "y", "z", "w")

    def __init__(self, x, y, z, w):
        self.x, self.y, self.z, self.w = x, y, z, w


def odometry_bytes_to_state(raw: bytes) -> tuple:
    """odometry_to_state of a serialized (CDR) nav_msgs/Odometry, read from its bytes
    without building the message (deserialize_message makes some twenty Python objects per
    sample): the same (eta, nu), bit for bit, and the same refusals; InputError
    ("structure") for bytes that are not an Odometry."""
    order = _cdr_byte_order(raw)
    try:
        frame_id, offset = _cdr_string(raw, 8, order)
        child_frame_id, offset = _cdr_string(raw, offset, order)
        offset += -offset % 8
        v = struct.unpack_from(f"{order}{_ODOMETRY_DOUBLES}d", raw, 4 + offset)
    except (struct.error, UnicodeDecodeError) as exc:
        raise InputError("structure", f"not an Odometry: {exc}") from None
    return _odometry_state(frame_id, child_frame_id, v[0:3], _Quaternion(*v[3:7]), v[7:43],
                           v[43:49], v[49:85])


def sample_index_ns(t_ns: int, h_s: float, tolerance_s: float = 1e-6) -> int:
    """sample_index of a stamp given in ns."""
    t_s = t_ns / NS_PER_S
    n = int(round(t_s / h_s))
    if n < 0 or abs(t_s - n * h_s) > tolerance_s:
        raise InputError("stamp", f"stamp {t_s!r} s is not a sample time n h of h = {h_s!r} s "
                         f"(off by {t_s - n * h_s:.3g} s)")
    return n


# --- pose and velocity ------------------------------------------------------------------------

def quaternion_msg_to_wxyz(q) -> np.ndarray:
    """[w, x, y, z] of a geometry_msgs/Quaternion, renormalised when | |q| - 1 | <= 0.01;
    InputError for a non-finite, zero or far-from-unit quaternion (a corrupt attitude, not
    rounding, so it is never silently "fixed")."""
    w, x, y, z = q.w, q.x, q.y, q.z
    if not _finite(w, x, y, z):
        raise InputError("non_finite", f"quaternion holds non-finite values {[w, x, y, z]}")
    # Python floats: four components are too few for numpy's per-call cost to pay.
    norm = math.sqrt(w * w + x * x + y * y + z * z) \
        if max(abs(w), abs(x), abs(y), abs(z)) < 1e150 else math.inf
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise InputError("quaternion", f"quaternion norm {norm!r} is not within "
                         f"{QUATERNION_NORM_TOLERANCE} of 1: {[w, x, y, z]}")
    return np.array([w / norm, x / norm, y / norm, z / norm])


def set_quaternion_msg(q, phi: float, theta: float, psi: float) -> None:
    w, x, y, z = euler_to_quaternion(phi, theta, psi)
    q.w, q.x, q.y, q.z = float(w), float(x), float(y), float(z)


def eta_to_pose(pose, eta) -> None:
    """Fill geometry_msgs/Pose from eta (6,): NED position, m; zyx Euler angles, rad."""
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in eta[:3])
    set_quaternion_msg(pose.orientation, eta[3], eta[4], eta[5])


def pose_to_eta(pose) -> np.ndarray:
    """eta (6,) of a geometry_msgs/Pose (psi wrapped to (-pi, pi])."""
    p = pose.position
    return _eta((p.x, p.y, p.z), pose.orientation)


def _eta(position, orientation) -> np.ndarray:
    """eta (6,) of a position (3,) and a quaternion with attributes w, x, y, z."""
    eta = np.empty(6)
    eta[:3] = position
    eta[3:] = quaternion_to_euler(quaternion_msg_to_wxyz(orientation))
    return eta


def vector6_to_twist(twist: Twist, v) -> None:
    twist.linear.x, twist.linear.y, twist.linear.z = (float(x) for x in v[:3])
    twist.angular.x, twist.angular.y, twist.angular.z = (float(x) for x in v[3:])


def twist_to_vector6(twist: Twist) -> np.ndarray:
    return np.array([twist.linear.x, twist.linear.y, twist.linear.z,
                     twist.angular.x, twist.angular.y, twist.angular.z], dtype=float)


def _diag_covariance(sigmas) -> list:
    cov = np.zeros((6, 6))
    np.fill_diagonal(cov, np.square(np.asarray(sigmas, dtype=float)))
    return cov.ravel().tolist()


def state_to_odometry(stamp: Time, eta, nu, sigma_eta=None, sigma_nu=None) -> Odometry:
    """nav_msgs/Odometry: pose = eta in world_ned, twist = nu (body FRD, child frame
    base_link_frd); covariance diagonals = the noise variances (zero when None).

    The pose covariance is over (x, y, z, rot x, rot y, rot z) as the message defines it; we
    put the Euler-angle variances there (small-angle equivalent)."""
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = WORLD_FRAME
    msg.child_frame_id = BODY_FRAME
    eta_to_pose(msg.pose.pose, eta)
    vector6_to_twist(msg.twist.twist, nu)
    msg.pose.covariance = _diag_covariance(np.zeros(6) if sigma_eta is None else sigma_eta)
    msg.twist.covariance = _diag_covariance(np.zeros(6) if sigma_nu is None else sigma_nu)
    return msg


def odometry_to_bytes(stamp: Time, eta, nu, sigma_eta=None, sigma_nu=None) -> bytes:
    """state_to_odometry serialized (little-endian CDR, what rclpy's publish takes as bytes)
    without building the message: deserialized, the very same message. The plant publishes
    two odometries per sample and the reference one; building and converting the message
    was most of their CPU time per sample after the publish itself."""
    w, x, y, z = euler_to_quaternion(eta[3], eta[4], eta[5])
    out = _header_bytes(stamp, WORLD_FRAME)
    _put_string(out, BODY_FRAME)
    _put(out, 8, "<7d", float(eta[0]), float(eta[1]), float(eta[2]),
         float(x), float(y), float(z), float(w))
    out += struct.pack("<36d", *_diag_covariance(np.zeros(6) if sigma_eta is None else sigma_eta))
    out += struct.pack("<6d", *(float(v) for v in nu))
    out += struct.pack("<36d", *_diag_covariance(np.zeros(6) if sigma_nu is None else sigma_nu))
    return bytes(out)


def clock_to_bytes(stamp: Time) -> bytes:
    """rosgraph_msgs/Clock(clock=stamp) serialized (little-endian CDR)."""
    return b"\x00\x01\x00\x00" + struct.pack("<iI", stamp.sec, stamp.nanosec)


def _header_bytes(stamp: Time, frame_id: str) -> bytearray:
    """The encapsulation (little-endian CDR) and a std_msgs/Header: a message's start."""
    out = bytearray(b"\x00\x01\x00\x00")
    out += struct.pack("<iI", stamp.sec, stamp.nanosec)
    _put_string(out, frame_id)
    return out


def odometry_to_state(msg: Odometry) -> tuple:
    """(eta (6,), nu (6,)) of an Odometry in world_ned / base_link_frd; InputError (a
    ValueError) for another frame, a non-finite value in ANY field (covariances included: a
    NaN there means a broken estimator upstream) or a bad quaternion."""
    p, t = msg.pose.pose.position, msg.twist.twist
    return _odometry_state(msg.header.frame_id, msg.child_frame_id, (p.x, p.y, p.z),
                           msg.pose.pose.orientation, msg.pose.covariance,
                           (t.linear.x, t.linear.y, t.linear.z,
                            t.angular.x, t.angular.y, t.angular.z), msg.twist.covariance)


def _odometry_state(frame_id: str, child_frame_id: str, position, orientation,
                    pose_covariance, twist6, twist_covariance) -> tuple:
    """(eta, nu) of an odometry's fields (a message's or its bytes'): its rules."""
    if frame_id != WORLD_FRAME or child_frame_id != BODY_FRAME:
        raise InputError("frame", f"odometry must be {WORLD_FRAME} -> {BODY_FRAME}, got "
                         f"{frame_id!r} -> {child_frame_id!r}")
    nu = np.array(twist6, dtype=float)
    if not (_finite(*position) and np.isfinite(nu).all()
            and np.isfinite(pose_covariance).all() and np.isfinite(twist_covariance).all()):
        raise InputError("non_finite", "odometry holds non-finite values")
    return _eta(position, orientation), nu


# --- wrench -----------------------------------------------------------------------------------

def tau_to_wrench(stamp: Time, tau) -> WrenchStamped:
    """geometry_msgs/WrenchStamped in base_link_frd: force N, torque N m."""
    return fill_wrench(WrenchStamped(), stamp, tau)


def wrench_to_tau(msg: WrenchStamped) -> np.ndarray:
    """tau (6,) of a WrenchStamped in base_link_frd; ValueError for another frame/non-finite."""
    if msg.header.frame_id != BODY_FRAME:
        raise ValueError(f"wrench must be in {BODY_FRAME}, got {msg.header.frame_id!r}")
    w = msg.wrench
    tau = np.array([w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z],
                   dtype=float)
    if not np.all(np.isfinite(tau)):
        raise ValueError(f"wrench holds non-finite values: {tau.tolist()}")
    return tau


def sample_wrench(msg: WrenchStamped, h_s: float) -> tuple:
    """(n, tau (6,)) of a WrenchStamped on the sample grid n h_s; ValueError otherwise (frame,
    non-finite, off the grid)."""
    return sample_index(msg.header.stamp, h_s), wrench_to_tau(msg)


def wrench_to_bytes(stamp: Time, tau) -> bytes:
    """tau_to_wrench serialized (little-endian CDR) without building the message."""
    out = _header_bytes(stamp, BODY_FRAME)
    _put(out, 8, "<6d", *(float(v) for v in tau))
    return bytes(out)


def fill_wrench(msg: WrenchStamped, stamp: Time, tau) -> WrenchStamped:
    """msg (a WrenchStamped kept for reuse) set to tau (6,) in base_link_frd at stamp."""
    msg.header.stamp = stamp
    msg.header.frame_id = BODY_FRAME
    w = msg.wrench
    w.force.x, w.force.y, w.force.z = (float(v) for v in tau[:3])
    w.torque.x, w.torque.y, w.torque.z = (float(v) for v in tau[3:])
    return msg


# --- the controller's internals ---------------------------------------------------------------

def forces_to_joint_state(stamp: Time, names, f) -> JointState:
    """sensor_msgs/JointState of thruster forces: name = the thrusters' names, effort = f (n,)
    in N (positive along each thruster's direction), position and velocity empty."""
    return JointState(header=Header(stamp=stamp, frame_id=BODY_FRAME), name=list(names),
                      effort=[float(v) for v in f])


def joint_state_to_forces(msg: JointState, names) -> np.ndarray:
    """f (n,) N, in the order of `names`, of a JointState of thruster forces; ValueError unless
    it names exactly these thrusters (any order) with finite efforts."""
    if sorted(msg.name) != sorted(names) or len(msg.effort) != len(msg.name):
        raise ValueError(f"thruster command must give an effort for each of {list(names)}, "
                         f"got names {list(msg.name)} and {len(msg.effort)} efforts")
    by_name = dict(zip(msg.name, msg.effort))
    f = np.array([by_name[name] for name in names], dtype=float)
    if not np.all(np.isfinite(f)):
        raise ValueError(f"thruster forces must be finite, got {f.tolist()}")
    return f


def fill_twist(msg: TwistStamped, stamp: Time, frame_id: str, v) -> TwistStamped:
    """msg (a TwistStamped kept for reuse) set to a 6-vector v: linear = v[:3], angular =
    v[3:] (eta~: x, y, z m and phi, theta, psi rad in world_ned; nu~: u, v, w m/s and p, q, r
    rad/s in base_link_frd)."""
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    vector6_to_twist(msg.twist, v)
    return msg


def labelled_array(labels) -> Float64MultiArray:
    """A Float64MultiArray for a vector with these entry labels: one dimension of
    len(labels) whose label is the entry labels joined by commas (data[i] is labels[i])."""
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=",".join(labels), size=len(labels),
                                          stride=len(labels))]
    msg.layout.data_offset = 0
    return msg


def array_labels(msg: Float64MultiArray) -> list:
    """The entry labels of a labelled_array message."""
    return msg.layout.dim[0].label.split(",") if msg.layout.dim else []


# --- reference --------------------------------------------------------------------------------

def reference_to_odometry(stamp: Time, sample: ReferenceSample) -> Odometry:
    """/rov/reference: pose = eta_r (world_ned), twist = v_r (body frame of the reference)."""
    return state_to_odometry(stamp, sample.eta_r, sample.v_r)


def odometry_to_reference(msg, h_s: float) -> tuple:
    """(n, ReferenceSample) of a /rov/reference Odometry (a message, or its CDR bytes);
    eta_r_dot = J(eta_r) v_r."""
    from rov_adaptive_control.model.kinematics import J

    n, eta_r, v_r = stamped_odometry(msg, h_s)
    return n, ReferenceSample(n * h_s, eta_r, J(eta_r) @ v_r, v_r)


def stamped_odometry(msg, h_s: float) -> tuple:
    """(n, eta (6,), nu (6,)) of an Odometry on the sample grid: a message
    (odometry_to_state), or its CDR bytes (odometry_bytes_to_state: not deserialized)."""
    if isinstance(msg, bytes):
        return (sample_index_ns(header_stamp_ns(msg), h_s), *odometry_bytes_to_state(msg))
    return (sample_index(msg.header.stamp, h_s), *odometry_to_state(msg))


def references_to_window(stamp: Time, samples, h_s: float, t0_index: int,
                         cache=None) -> MultiDOFJointTrajectory:
    """/rov/reference/window: one joint (the vehicle); point k is sample t0_index + k.

    transforms[0] = eta_r (translation NED m, rotation quaternion of the zyx angles);
    velocities[0] = eta_r_dot in the EARTH frame: linear = (x', y', z') m/s, angular =
    Euler-angle rates (phi', theta', psi') rad/s -- exactly the eta_r_dot the law needs, so no
    frame transformation (and no rounding) happens on the way. time_from_start = (k) h.
    cache : optional {n: (Transform, Twist)} of sample n, filled here and shared by the
    windows that overlap (the caller drops old entries; nobody may modify them).
    """
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = stamp
    msg.header.frame_id = WORLD_FRAME
    msg.joint_names = [WINDOW_JOINT]
    cache = {} if cache is None else cache
    points = []
    for k, sample in enumerate(samples):
        tf, vel = _window_point(sample, t0_index + k, cache)
        point = MultiDOFJointTrajectoryPoint(transforms=[tf], velocities=[vel])
        point.time_from_start.sec, point.time_from_start.nanosec = _time_from_start(k, h_s)
        points.append(point)
    msg.points = points
    return msg


def window_to_bytes(stamp: Time, samples, h_s: float, t0_index: int, cache=None) -> bytes:
    """references_to_window serialized (little-endian CDR, what rclpy's publish takes as
    bytes) without building the message: deserialized, the very same message. A window's
    ten points made some hundred Python objects per sample and their conversion was most
    of the reference node's CPU time; cache as references_to_window's."""
    cache = {} if cache is None else cache
    out = _header_bytes(stamp, WORLD_FRAME)
    _put(out, 4, "<I", 1)
    _put_string(out, WINDOW_JOINT)
    _put(out, 4, "<I", len(samples))
    for k, sample in enumerate(samples):
        tf, vel = _window_point(sample, t0_index + k, cache)
        t, q, v, w = tf.translation, tf.rotation, vel.linear, vel.angular
        _put(out, 4, "<I", 1)           # one transform
        _put(out, 8, "<7d", t.x, t.y, t.z, q.x, q.y, q.z, q.w)
        _put(out, 4, "<I", 1)           # one velocity
        _put(out, 8, "<6d", v.x, v.y, v.z, w.x, w.y, w.z)
        _put(out, 4, "<I", 0)           # no accelerations
        _put(out, 4, "<iI", *_time_from_start(k, h_s))
    return bytes(out)


def _put(out: bytearray, alignment: int, fmt: str, *values) -> None:
    """Append values packed by fmt at the next offset (from the end of the encapsulation)
    that is a multiple of alignment, the gap zero-filled."""
    out += bytes(-(len(out) - 4) % alignment)
    out += struct.pack(fmt, *values)


def _put_string(out: bytearray, text: str) -> None:
    data = text.encode() + b"\x00"
    _put(out, 4, "<I", len(data))
    out += data


def _window_point(sample, n: int, cache) -> tuple:
    """(Transform, Twist) of window point n: eta_r, eta_r_dot of sample; from cache when
    there, else made and cached."""
    parts = cache.get(n)
    if parts is None:
        tf = Transform()
        tf.translation.x, tf.translation.y, tf.translation.z = \
            (float(v) for v in sample.eta_r[:3])
        set_quaternion_msg(tf.rotation, *sample.eta_r[3:])
        vel = Twist()
        vector6_to_twist(vel, sample.eta_r_dot)
        parts = cache[n] = (tf, vel)
    return parts


def _time_from_start(k: int, h_s: float) -> tuple:
    """(sec, nanosec) of k h."""
    dt_ns = int(round(k * h_s * NS_PER_S))
    return dt_ns // NS_PER_S, dt_ns % NS_PER_S


def window_to_references(msg: MultiDOFJointTrajectory, h_s: float, cache=None) -> dict:
    """{n: ReferenceSample} of a reference window; t_s = n h; v_r recomputed by the core's
    ReferenceSample contract (J(eta_r)^-1 eta_r_dot).

    cache : optional {n: (raw values, ReferenceSample)}, updated in place once the whole
    window is accepted (the caller drops old entries). Consecutive windows overlap in all but
    one point and the conversion is the costly part: a point whose raw values equal the
    cached ones reuses that sample (values that passed the checks before pass them again);
    a changed point, a re-planned reference, is checked and converted anew."""
    def points():
        for point in msg.points:
            if not (point.transforms and point.velocities):
                yield None, None
                continue
            tf = point.transforms[0]
            t, q, v = tf.translation, tf.rotation, point.velocities[0]
            yield (int(point.time_from_start.sec) * NS_PER_S
                   + int(point.time_from_start.nanosec),
                   (t.x, t.y, t.z, q.w, q.x, q.y, q.z, v.linear.x, v.linear.y, v.linear.z,
                    v.angular.x, v.angular.y, v.angular.z))

    return _window_references(msg.header.frame_id, stamp_to_ns(msg.header.stamp), points(),
                              h_s, cache)


def window_bytes_to_references(raw: bytes, h_s: float, cache=None) -> dict:
    """window_to_references of a serialized (CDR) MultiDOFJointTrajectory, read from its
    bytes without building the message (its ten points would be some hundred Python
    objects per sample): the same samples, bit for bit, and the same refusals; InputError
    ("structure") for bytes that are not such a window."""
    order = _cdr_byte_order(raw)
    try:
        (sec, nanosec) = struct.unpack_from(order + "iI", raw, 4)
        frame_id, offset = _cdr_string(raw, 8, order)
        offset += -offset % 4
        (joints,) = struct.unpack_from(order + "I", raw, 4 + offset)
        offset += 4
        if joints > len(raw):
            raise InputError("structure", f"a window of {joints} joints in {len(raw)} bytes")
        for _ in range(joints):
            _, offset = _cdr_string(raw, offset, order)
        offset += -offset % 4
        (count,) = struct.unpack_from(order + "I", raw, 4 + offset)
        offset += 4
        if count > len(raw):
            raise InputError("structure", f"a window of {count} points in {len(raw)} bytes")
        points = []
        for _ in range(count):
            values = []
            for doubles in (7, 6, 6):   # transforms, velocities, accelerations
                offset += -offset % 4
                (n_items,) = struct.unpack_from(order + "I", raw, 4 + offset)
                offset += 4
                if n_items:
                    offset += -offset % 8
                    if offset + 8 * doubles * n_items > len(raw):
                        raise InputError("structure", "a window point runs past its bytes")
                    values.append(struct.unpack_from(f"{order}{doubles}d", raw, 4 + offset))
                    offset += 8 * doubles * n_items
                else:
                    values.append(None)
            offset += -offset % 4
            k_sec, k_nanosec = struct.unpack_from(order + "iI", raw, 4 + offset)
            offset += 8
            tf, v = values[0], values[1]
            points.append((None, None) if tf is None or v is None else
                          (k_sec * NS_PER_S + k_nanosec,
                           (tf[0], tf[1], tf[2], tf[6], tf[3], tf[4], tf[5], *v)))
    except (struct.error, UnicodeDecodeError) as exc:
        raise InputError("structure", f"not a reference window: {exc}") from None
    return _window_references(frame_id, sec * NS_PER_S + nanosec, points, h_s, cache)


def _window_references(frame_id: str, stamp_ns: int, points, h_s: float, cache) -> dict:
    """window_to_references of a window's fields: points yields (time_from_start ns, raw
    values: translation x y z, rotation w x y z, velocity linear x y z, angular x y z) per
    point, (None, None) for a point without transform or velocity."""
    from rov_adaptive_control.model.kinematics import J_inv

    if frame_id != WORLD_FRAME:
        raise InputError("frame", f"reference window must be in {WORLD_FRAME}, got "
                         f"{frame_id!r}")
    n0 = sample_index_ns(stamp_ns, h_s)
    h_ns = h_s * NS_PER_S
    cache = {} if cache is None else cache
    decoded = []
    for k_ns, raw in points:
        if raw is None:
            raise InputError("structure", "reference window point without transform or "
                             "velocity")
        k = int(round(k_ns / h_ns))
        n = n0 + k
        held = cache.get(n)
        if held is not None and held[0] == raw:
            decoded.append((n, held))
            continue
        if not _finite(*raw[:3], *raw[7:]):
            raise InputError("non_finite", f"reference window point {k} holds non-finite "
                             "values")
        eta_r = _eta(raw[:3], _Quaternion(raw[4], raw[5], raw[6], raw[3]))
        eta_r_dot = np.array(raw[7:])
        decoded.append((n, (raw, ReferenceSample(n * h_s, eta_r, eta_r_dot,
                                                 J_inv(eta_r) @ eta_r_dot))))
    cache.update(decoded)
    return {n: sample for n, (_raw, sample) in decoded}


def polyline_to_path(stamp: Time, polyline) -> Path:
    """nav_msgs/Path in world_ned of an (N, 6) array of poses."""
    msg = Path()
    msg.header.stamp = stamp
    msg.header.frame_id = WORLD_FRAME
    for eta in polyline:
        pose = PoseStamped()
        pose.header = msg.header
        eta_to_pose(pose.pose, eta)
        msg.poses.append(pose)
    return msg


def path_to_poses(msg: Path) -> np.ndarray:
    """(N, 6) poses eta (NED, m and rad) of a nav_msgs/Path in world_ned, for a waypoint
    path; InputError for another frame, no poses, a non-finite value or a bad quaternion
    (each pose's own frame_id, when set, must be world_ned too)."""
    if msg.header.frame_id != WORLD_FRAME:
        raise InputError("frame", f"a path must be in {WORLD_FRAME}, got "
                         f"{msg.header.frame_id!r}")
    if not msg.poses:
        raise InputError("structure", "a path needs at least one pose")
    rows = []
    for i, pose in enumerate(msg.poses):
        if pose.header.frame_id not in ("", WORLD_FRAME):
            raise InputError("frame", f"pose {i} of the path is in {pose.header.frame_id!r}, "
                             f"not {WORLD_FRAME}")
        p = pose.pose.position
        if not _finite(p.x, p.y, p.z):
            raise InputError("non_finite", f"pose {i} of the path holds non-finite values")
        rows.append(pose_to_eta(pose.pose))
    return np.array(rows)


# --- labelled key/values ------------------------------------------------------------------

def fmt(value) -> str:
    """A float as the shortest string that reads back to the same float."""
    return repr(float(value))


def vector_items(prefix: str, values, labels=None) -> list:
    """KeyValues prefix[label] for each component."""
    labels = labels or [str(i) for i in range(len(values))]
    return [KeyValue(key=f"{prefix}[{label}]", value=fmt(v)) for label, v in zip(labels, values)]


def status(name: str, level, message: str, items, hardware_id: str = "rov") -> DiagnosticStatus:
    """diagnostic_msgs/DiagnosticStatus with key/values from (key, value) pairs or KeyValues."""
    values = [kv if isinstance(kv, KeyValue) else KeyValue(key=str(kv[0]), value=str(kv[1]))
              for kv in items]
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=values)


def status_values(msg: DiagnosticStatus) -> dict:
    """{key: value string} of a DiagnosticStatus."""
    return {kv.key: kv.value for kv in msg.values}


def status_vector(values: dict, prefix: str, n: int) -> np.ndarray:
    """The float vector prefix[0..n-1] of status_values(...), by position."""
    keys = [k for k in values if k.startswith(prefix + "[")]
    if len(keys) != n:
        raise KeyError(f"{prefix}: expected {n} entries, found {len(keys)}")
    return np.array([float(values[k]) for k in keys])


DOF_LABELS = ("x", "y", "z", "phi", "theta", "psi")
NU_LABELS = ("u", "v", "w", "p", "q", "r")
TAU_LABELS = ("X", "Y", "Z", "K", "M", "N")
