"""ros_conversions: the one module between messages and the core's arrays."""
import numpy as np
import pytest

from rov_adaptive_control.ros import conversions as rc
from rov_adaptive_control.sim.reference import make_path

H = 0.05


def test_stamps_map_back_to_sample_indices():
    for n in (0, 1, 3, 1199, 123456):
        stamp = rc.sample_stamp(n, H)
        assert rc.sample_index(stamp, H) == n
        assert rc.stamp_to_seconds(stamp) == pytest.approx(n * H, abs=1e-9)
    with pytest.raises(ValueError, match="not a sample time"):
        rc.sample_index(rc.seconds_to_stamp(0.123), H)
    with pytest.raises(ValueError):
        rc.seconds_to_stamp(-1.0)


def test_the_header_stamp_is_read_from_the_serialized_bytes():
    """The controller refuses a flood's odometry on the stamp of its bytes, before any
    deserialization: the same stamp as the message's, little- or big-endian CDR."""
    import struct

    from rclpy.serialization import serialize_message

    for n in (0, 1, 7, 123_456, 10**9):
        stamp = rc.sample_stamp(n, 0.05)
        for msg in (rc.state_to_odometry(stamp, np.zeros(6), np.zeros(6)),
                    rc.tau_to_wrench(stamp, np.ones(6))):
            raw = serialize_message(msg)
            assert rc.header_stamp_ns(raw) == rc.stamp_to_ns(stamp)
            assert rc.sample_index_ns(rc.header_stamp_ns(raw), 0.05) == n
            big = b"\x00\x00\x00\x00" + struct.pack(">iI", stamp.sec, stamp.nanosec)
            assert rc.header_stamp_ns(big) == rc.stamp_to_ns(stamp)
    for bad in (b"", b"\x00\x01\x00\x00\x01", b"\x07\x01" + bytes(10), b"\x00\x09" + bytes(10)):
        with pytest.raises(ValueError):
            rc.header_stamp_ns(bad)


def test_odometry_round_trip_frames_and_covariance():
    eta = np.array([1.0, -2.0, 5.0, 0.1, -0.2, 3.0])
    nu = np.array([0.5, 0.1, -0.2, 0.01, 0.02, -0.03])
    msg = rc.state_to_odometry(rc.sample_stamp(2, H), eta, nu, [0.1] * 6, [0.2] * 6)
    assert (msg.header.frame_id, msg.child_frame_id) == ("world_ned", "base_link_frd")
    eta_back, nu_back = rc.odometry_to_state(msg)
    np.testing.assert_allclose(eta_back, eta, atol=1e-14)
    np.testing.assert_array_equal(nu_back, nu)
    assert np.allclose(np.diag(np.reshape(msg.pose.covariance, (6, 6))), 0.01)
    # psi comes back wrapped
    eta[5] = 2 * np.pi + 0.5
    back = rc.odometry_to_state(rc.state_to_odometry(rc.sample_stamp(0, H), eta, nu))[0]
    assert back[5] == pytest.approx(0.5, abs=1e-12)
    msg.child_frame_id = "base_link"
    with pytest.raises(ValueError, match="base_link_frd"):
        rc.odometry_to_state(msg)


def test_wrench_round_trip_is_exact_and_checks_frame():
    tau = np.array([1e3, -2.5, 3.0, 1e-3, -42.0, 7.0])
    msg = rc.tau_to_wrench(rc.sample_stamp(4, H), tau)
    np.testing.assert_array_equal(rc.wrench_to_tau(msg), tau)
    msg.header.frame_id = "world_ned"
    with pytest.raises(ValueError):
        rc.wrench_to_tau(msg)


def test_window_round_trip_gives_the_core_samples():
    path = make_path("paper_mission")
    samples = [path.sample((7 + k) * H) for k in range(4)]
    msg = rc.references_to_window(rc.sample_stamp(7, H), samples, H, 7)
    refs = rc.window_to_references(msg, H)
    assert sorted(refs) == [7, 8, 9, 10]
    for sample in samples:
        back = refs[int(round(sample.t_s / H))]
        assert back.t_s == sample.t_s
        np.testing.assert_array_equal(back.eta_r_dot, sample.eta_r_dot)
        np.testing.assert_allclose(back.eta_r, sample.eta_r, atol=1e-14)
        np.testing.assert_allclose(back.v_r, sample.v_r, atol=1e-12)


def test_windows_built_from_shared_points_equal_fresh_ones():
    path = make_path("paper_mission")
    cache = {}
    for n0 in (5, 6, 7, 9):
        samples = [path.sample((n0 + k) * H) for k in range(10)]
        stamp = rc.sample_stamp(n0, H)
        shared = rc.references_to_window(stamp, samples, H, n0, cache)
        fresh = rc.references_to_window(stamp, samples, H, n0)
        assert shared == fresh          # field by field (CDR padding bytes are not defined)
    assert sorted(cache) == list(range(5, 19))


def test_window_cache_reuses_unchanged_points_and_converts_changed_ones():
    path = make_path("paper_mission")
    window = lambda n0: rc.references_to_window(  # noqa: E731
        rc.sample_stamp(n0, H), [path.sample((n0 + k) * H) for k in range(5)], H, n0)
    cache = {}
    first = rc.window_to_references(window(20), H, cache)
    assert sorted(cache) == [20, 21, 22, 23, 24]
    second = rc.window_to_references(window(21), H, cache)
    for n in (21, 22, 23, 24):
        assert second[n] is first[n]                     # the earlier conversion, reused
    uncached = rc.window_to_references(window(21), H)
    for n in uncached:
        np.testing.assert_array_equal(second[n].eta_r, uncached[n].eta_r)
        np.testing.assert_array_equal(second[n].v_r, uncached[n].v_r)
    # a re-planned reference: point 22 moves 1 m north; it is converted, not reused
    replanned = window(21)
    replanned.points[1].transforms[0].translation.x += 1.0
    third = rc.window_to_references(replanned, H, cache)
    assert third[22].eta_r[0] == pytest.approx(uncached[22].eta_r[0] + 1.0, abs=1e-12)
    assert cache[22][1] is third[22]
    # a corrupt point that the cache holds (NaN never equals itself) refuses the window
    # and leaves the cache as it was
    corrupt = window(21)
    corrupt.points[2].velocities[0].angular.z = float("nan")
    with pytest.raises(rc.InputError, match="non-finite"):
        rc.window_to_references(corrupt, H, cache)
    assert cache[23][1] is first[23]
    corrupt.points[2].velocities[0].angular.z = 0.0
    corrupt.points[3].transforms[0].rotation.w = 2.0
    with pytest.raises(rc.InputError, match="quaternion"):
        rc.window_to_references(corrupt, H, cache)


def test_status_key_values_read_back_exactly():
    values = np.array([0.1, 1 / 3, -2e-17])
    st = rc.status("x", 0, "", rc.vector_items("v", values, ["a", "b", "c"]) + [("k", 1)])
    parsed = rc.status_values(st)
    np.testing.assert_array_equal(rc.status_vector(parsed, "v", 3), values)
    assert parsed["k"] == "1"


def _odometry_variants():
    """Odometry messages whose frame ids shift the doubles' alignment, with noise
    covariances, and the bad ones the rules refuse."""
    rng = np.random.default_rng(7)
    out = []
    for k in range(6):
        eta = rng.normal(size=6) * [10, 10, 5, 0.3, 0.3, 3]
        nu = rng.normal(size=6)
        out.append(rc.state_to_odometry(rc.sample_stamp(k, H), eta, nu, rng.random(6),
                                        rng.random(6)))
    for frame, child in (("world_ned", "base_link"), ("w", "base_link_frd"),
                         ("world_ned_", "base_link_frd"), ("", "")):
        msg = rc.state_to_odometry(rc.sample_stamp(3, H), np.zeros(6), np.zeros(6))
        msg.header.frame_id, msg.child_frame_id = frame, child
        out.append(msg)
    for field in ("pose", "twist"):
        msg = rc.state_to_odometry(rc.sample_stamp(4, H), np.zeros(6), np.zeros(6))
        covariance = np.array(getattr(msg, field).covariance)
        covariance[35] = np.nan
        getattr(msg, field).covariance = covariance
        out.append(msg)
    msg = rc.state_to_odometry(rc.sample_stamp(5, H), np.zeros(6), np.zeros(6))
    msg.pose.pose.orientation.w = 0.5       # far from a unit quaternion
    out.append(msg)
    msg = rc.state_to_odometry(rc.sample_stamp(5, H), np.zeros(6), np.zeros(6))
    msg.pose.pose.orientation.w = 1.005     # close: renormalised
    out.append(msg)
    msg = rc.state_to_odometry(rc.sample_stamp(6, H), np.zeros(6), np.zeros(6))
    msg.twist.twist.angular.z = np.inf
    out.append(msg)
    return out


def _outcome(convert, arg):
    try:
        eta, nu = convert(arg)
    except ValueError as exc:
        return ("refused", exc.kind, str(exc))
    return ("state", eta.tobytes(), nu.tobytes())


def test_the_odometry_state_read_from_its_bytes_is_the_messages_bit_for_bit():
    """The controller reads odometry's state from the serialized bytes (no message built):
    the same eta, nu to the bit, and the same refusal (kind and text), for every message,
    whatever the frame ids' lengths do to the alignment of the doubles behind them."""
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message, serialize_message

    outcomes = []
    for msg in _odometry_variants():
        raw = serialize_message(msg)
        expected = _outcome(rc.odometry_to_state, deserialize_message(raw, Odometry))
        assert _outcome(rc.odometry_bytes_to_state, raw) == expected
        outcomes.append(expected[:2] if expected[0] == "refused" else expected[0])
    assert outcomes.count("state") == 7
    assert [o for o in outcomes if o != "state"] == [("refused", "frame")] * 4 + [
        ("refused", "non_finite")] * 2 + [("refused", "quaternion"), ("refused", "non_finite")]


def test_bytes_that_are_no_odometry_are_refused_as_structure():
    from rclpy.serialization import serialize_message

    raw = serialize_message(rc.state_to_odometry(rc.sample_stamp(1, H), np.zeros(6),
                                                 np.zeros(6)))
    wrench = serialize_message(rc.tau_to_wrench(rc.sample_stamp(1, H), np.ones(6)))
    for bad in (raw[:-8], raw[:20], wrench, raw[:12] + b"\xff\xff\xff\x7f" + raw[16:],
                b"\x00\x07" + raw[2:]):
        with pytest.raises(ValueError) as info:
            rc.odometry_bytes_to_state(bad)
        assert info.value.kind == "structure"


def _window_variants():
    """Reference windows: plain ones (several lengths, frame ids and joint names that shift
    the alignment), one with accelerations and two transforms, and the bad ones."""
    from geometry_msgs.msg import Transform, Twist

    path = make_path("paper_mission")
    plain = lambda n0, k=10: rc.references_to_window(  # noqa: E731
        rc.sample_stamp(n0, H), [path.sample((n0 + i) * H) for i in range(k)], H, n0)
    out = [plain(0), plain(33, 3), plain(120, 17)]
    for frame, joints in (("world_ned", ["a", "bcdefgh"]), ("world_ned", []), ("map", None)):
        msg = plain(5, 4)
        msg.header.frame_id = frame
        if joints is not None:
            msg.joint_names = joints
        out.append(msg)
    extra = plain(40, 4)
    extra.points[1].accelerations = [Twist()]
    extra.points[2].transforms = list(extra.points[2].transforms) + [Transform()]
    out.append(extra)
    for edit in ("nan", "quaternion", "no velocity", "off grid"):
        msg = plain(50, 5)
        if edit == "nan":
            msg.points[3].velocities[0].linear.y = float("nan")
        elif edit == "quaternion":
            msg.points[1].transforms[0].rotation.w = 3.0
        elif edit == "no velocity":
            msg.points[2].velocities = []
        else:
            msg.header.stamp.nanosec += 100_000
        out.append(msg)
    return out


def _references_outcome(convert, arg, cache):
    try:
        refs = convert(arg, H, cache)
    except ValueError as exc:
        return ("refused", exc.kind, str(exc))
    return ("references", [(n, r.t_s, r.eta_r.tobytes(), r.eta_r_dot.tobytes(),
                            r.v_r.tobytes()) for n, r in sorted(refs.items())])


def test_the_window_read_from_its_bytes_is_the_messages_bit_for_bit():
    """The controller reads reference windows from their serialized bytes (no message
    built): the same samples to the bit, the same refusals (kind and text) and the same
    cache, for every window, with and without the cache of the windows before."""
    from rclpy.serialization import deserialize_message, serialize_message
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    kinds = []
    cache_msg, cache_raw = {}, {}
    for msg in _window_variants():
        raw = serialize_message(msg)
        back = deserialize_message(raw, MultiDOFJointTrajectory)
        for caches in ((None, None), (cache_msg, cache_raw)):
            expected = _references_outcome(rc.window_to_references, back, caches[0])
            assert _references_outcome(rc.window_bytes_to_references, raw,
                                       caches[1]) == expected
        kinds.append(expected[0] if expected[0] == "references" else expected[1])
        assert sorted(cache_raw) == sorted(cache_msg)
        assert all(cache_raw[n][0] == cache_msg[n][0] for n in cache_msg)
    assert kinds == ["references"] * 5 + ["frame", "references", "non_finite",
                                          "quaternion", "structure", "stamp"]


def test_bytes_that_are_no_window_are_refused_as_structure():
    from rclpy.serialization import serialize_message

    path = make_path("paper_mission")
    raw = serialize_message(rc.references_to_window(
        rc.sample_stamp(3, H), [path.sample((3 + i) * H) for i in range(3)], H, 3))
    odometry = serialize_message(rc.state_to_odometry(rc.sample_stamp(3, H), np.zeros(6),
                                                      np.zeros(6)))
    count_at = 4 + 8 + 4 + len("world_ned") + 1
    count_at += -count_at % 4
    huge_joints = raw[:count_at] + b"\xff\xff\xff\x0f" + raw[count_at + 4:]
    for bad in (raw[:-10], raw[:30], odometry, huge_joints, b"\x00\x07" + raw[2:]):
        with pytest.raises(ValueError) as info:
            rc.window_bytes_to_references(bad, H)
        assert info.value.kind == "structure"


@pytest.mark.parametrize("n0, k", [(0, 3), (7, 10), (123_457, 17)])
def test_the_window_bytes_are_the_serialized_window(n0, k):
    """The reference node publishes its windows as bytes made without the message:
    deserialized, they are the message references_to_window makes, field by field, and
    as long as rclpy's serialization of it; the point cache is shared as before."""
    from rclpy.serialization import deserialize_message, serialize_message
    from trajectory_msgs.msg import MultiDOFJointTrajectory

    path = make_path("paper_mission")
    samples = [path.sample((n0 + i) * H) for i in range(k)]
    stamp = rc.sample_stamp(n0, H)
    cache = {}
    raw = rc.window_to_bytes(stamp, samples, H, n0, cache)
    msg = rc.references_to_window(stamp, samples, H, n0)
    assert deserialize_message(raw, MultiDOFJointTrajectory) == msg
    assert len(raw) == len(serialize_message(msg))
    assert sorted(cache) == list(range(n0, n0 + k))
    assert rc.window_bytes_to_references(raw, H).keys() == \
        rc.window_to_references(msg, H).keys()


def test_the_plants_and_references_bytes_are_their_serialized_messages():
    """The plant's odometry, ground truth, /clock and applied wrench and the reference's
    /rov/reference go out as bytes made without the message: deserialized, the very same
    messages, and as long as rclpy's serialization of them."""
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message, serialize_message
    from rosgraph_msgs.msg import Clock

    rng = np.random.default_rng(11)
    for n in (0, 1, 77, 123_457):
        stamp = rc.sample_stamp(n, H)
        eta = rng.normal(size=6) * [10, 10, 5, 0.3, 0.3, 3]
        nu = rng.normal(size=6)
        for sigmas in ((None, None), (rng.random(6), rng.random(6))):
            msg = rc.state_to_odometry(stamp, eta, nu, *sigmas)
            raw = rc.odometry_to_bytes(stamp, eta, nu, *sigmas)
            assert deserialize_message(raw, Odometry) == msg
            assert len(raw) == len(serialize_message(msg))
            back = rc.odometry_bytes_to_state(raw)
            expected = rc.odometry_to_state(msg)
            assert back[0].tobytes() == expected[0].tobytes()
            assert back[1].tobytes() == expected[1].tobytes()
        raw = rc.clock_to_bytes(stamp)
        assert deserialize_message(raw, Clock) == Clock(clock=stamp)
        assert raw == serialize_message(Clock(clock=stamp))
        tau = rng.normal(size=6) * 100
        raw = rc.wrench_to_bytes(stamp, tau)
        assert deserialize_message(raw, WrenchStamped) == rc.tau_to_wrench(stamp, tau)
        assert len(raw) == len(serialize_message(rc.tau_to_wrench(stamp, tau)))
