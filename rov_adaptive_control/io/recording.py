"""rosbag2-compatible MCAP recordings: generic topic taps, writing and reading back.

Shared by the `mcap_recorder` node (recorder_node.py), the Foxglove bridge (foxglove_bridge.py)
and `rov-sim plot` (plot_cli.py). Every file format is written by a library: MCAP records by
`mcap.writer.Writer`, YAML by PyYAML; messages stay the CDR bytes the middleware delivered
(rclpy raw subscriptions), so a recording holds exactly what was published.

rosbag2 conventions followed (rosbag2_storage_mcap, bag format version 9, ROS 2 Jazzy):
  * header profile "ros2"; one schema per type, named "pkg/msg/Type", encoding "ros2msg", data =
    the .msg text followed by every dependency, each after a line of 80 '=' and "MSG: pkg/Type"
    (as rosbag2's message definition cache builds it, from share/<pkg>/msg/*.msg);
  * one channel per topic, message encoding "cdr", channel metadata offered_qos_profiles (the
    publishers' QoS, YAML, version-9 spelling) and topic_type_hash (RIHS01_...);
  * log_time = reception time (recorder clock, ns), publish_time = the DDS source timestamp,
    sequence = the publication sequence number;
  * a metadata record "rosbag2" with serialized_metadata (the bag information: topics, counts,
    start, duration, ros_distro), which `ros2 bag info` reads.
"""
import importlib
import os
import sys
import threading
from dataclasses import dataclass, field
from pathlib import Path

import yaml

ROS_DISTRO = "jazzy"
BAG_VERSION = 9
DEFINITION_SEPARATOR = "=" * 80
# rosidl primitive type names (anything else in a .msg field is a message type)
PRIMITIVES = frozenset(("bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
                        "uint16", "int32", "uint32", "int64", "uint64", "string", "wstring"))
# The topics of this system: every /rov topic, the mission clock and the diagnostics.
DEFAULT_PREFIXES = ("/rov/",)
DEFAULT_TOPICS = ("/clock", "/diagnostics")


# --- message definitions ------------------------------------------------------------------

def share_directory(package: str) -> Path:
    """share/<package> through the ament index; without AMENT_PREFIX_PATH (the PyPI wheels'
    layout, whose index lives in sys.prefix) the interpreter prefix is the one install."""
    if os.environ.get("AMENT_PREFIX_PATH"):
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(package))
    path = Path(sys.prefix) / "share" / package
    if not (Path(sys.prefix) / "share" / "ament_index" / "resource_index" / "packages"
            / package).is_file():
        raise LookupError(f"package {package!r} is not in the ament index of {sys.prefix}")
    return path


def _split_type(type_name: str) -> tuple:
    """("pkg", "Type") of "pkg/msg/Type" or "pkg/Type"; ValueError otherwise."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ValueError(f"not a message type name: {type_name!r}")


def _msg_dependencies(package: str, name: str, text: str) -> list:
    """Sorted "pkg/Type" names of the message-typed fields, by rosidl's own .msg parser."""
    from rosidl_adapter.parser import parse_message_string

    spec = parse_message_string(package, name, text)
    deps = {f"{f.type.pkg_name or package}/{f.type.type}" for f in spec.fields
            if not f.type.is_primitive_type() and f.type.type not in PRIMITIVES}
    return sorted(deps)


def message_definition(type_name: str) -> str:
    """The full ros2msg text of a message type (e.g. "geometry_msgs/msg/WrenchStamped"):
    its .msg file, then each dependency, depth first in sorted order, each once, after the
    separator "====...\\nMSG: pkg/Type" -- the layout rosbag2 records and Foxglove and
    mcap-ros2-support parse."""
    seen = set()

    def text_of(dep: str) -> str:
        package, name = _split_type(dep)
        text = (share_directory(package) / "msg" / f"{name}.msg").read_text()
        out = text
        for child in _msg_dependencies(package, name, text):
            if child not in seen:
                seen.add(child)
                out += f"\n{DEFINITION_SEPARATOR}\nMSG: {child}\n" + text_of(child)
        return out

    return text_of(type_name)


def message_class(type_name: str):
    """The Python class of "pkg/msg/Type" (for a raw subscription of that type)."""
    package, name = _split_type(type_name)
    return getattr(importlib.import_module(f"{package}.msg"), name)


# --- QoS -----------------------------------------------------------------------------------

def _duration_dict(duration) -> dict:
    ns = int(duration.nanoseconds)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def qos_to_dict(qos) -> dict:
    """One rclpy QoSProfile in rosbag2's version-9 YAML layout (policies by name)."""
    return {
        "history": qos.history.name.lower(),
        "depth": int(qos.depth),
        "reliability": qos.reliability.name.lower(),
        "durability": qos.durability.name.lower(),
        "deadline": _duration_dict(qos.deadline),
        "lifespan": _duration_dict(qos.lifespan),
        "liveliness": qos.liveliness.name.lower(),
        "liveliness_lease_duration": _duration_dict(qos.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(qos.avoid_ros_namespace_conventions),
    }


def request_qos(publisher_qos: list, depth: int):
    """The QoS a recorder asks for (rosbag2's rule): reliable only if every publisher is,
    transient-local only if every publisher is (then their kept history arrives too)."""
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

    reliable = bool(publisher_qos) and all(
        q.reliability == ReliabilityPolicy.RELIABLE for q in publisher_qos)
    latched = bool(publisher_qos) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in publisher_qos)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


def type_hash_string(type_hash) -> str:
    """RIHS01_<hex> of an rclpy TypeHash; "" when the middleware gave none."""
    if type_hash is None or type_hash.version != 1:
        return ""
    return "RIHS01_" + bytes(type_hash.value).hex()


# --- topic selection ---------------------------------------------------------------------

@dataclass(frozen=True)
class TopicSelection:
    """Which topics a tap takes: those starting with one of `prefixes` and those named in
    `topics` (exact names). Hidden topics (a '/_' segment) and services are never taken."""
    prefixes: tuple = DEFAULT_PREFIXES
    topics: tuple = DEFAULT_TOPICS

    def validate(self) -> None:
        for name in ("prefixes", "topics"):
            for value in getattr(self, name):
                if not (isinstance(value, str) and value.startswith("/")):
                    raise ValueError(f"TopicSelection.{name}: {value!r} must be an absolute "
                                     "topic name (start with '/')")

    def takes(self, topic: str) -> bool:
        if "/_" in topic:
            return False
        return topic in self.topics or any(topic.startswith(p) for p in self.prefixes)


def validate_tap_settings(owner: str, depth: int, discovery_period_s: float) -> None:
    """The queue depth and discovery period every tap (recorder, bridge) shares."""
    if not 1 <= depth <= 100000:
        raise ValueError(f"{owner}.depth must be in [1, 100000], got {depth!r}")
    if not 1e-3 <= discovery_period_s <= 60.0:
        raise ValueError(f"{owner}.discovery_period_s must be in [0.001, 60] s, got "
                         f"{discovery_period_s!r}")


@dataclass(frozen=True)
class TappedTopic:
    """A topic a tap subscribed to: name, type "pkg/msg/Type", the ros2msg definition, the
    publishers' QoS (rosbag2 YAML) and the type hash."""
    topic: str
    type_name: str
    definition: str
    offered_qos_yaml: str
    type_hash: str = ""


class TopicTap:
    """Discovers the selected topics in the ROS graph of `node` and subscribes to each with a
    raw (CDR bytes) subscription as its first publisher appears.

    on_topic(TappedTopic) is called once per topic before its first message;
    on_message(TappedTopic, data: bytes, receive_ns: int, source_ns: int, sequence: int) for
    every message. Both run in the node's executor thread. A topic with more than one type is
    taken with the first type seen (as rosbag2 does) and the rest is logged.
    """

    def __init__(self, node, selection: TopicSelection, depth: int, period_s: float,
                 on_topic, on_message):
        selection.validate()
        self.node = node
        self.selection = selection
        self.depth = depth
        self.on_topic = on_topic
        self.on_message = on_message
        self.topics = {}                 # topic -> TappedTopic
        self.subscriptions = []
        self._lock = threading.Lock()
        self.timer = node.create_timer(period_s, self.discover)
        self.discover()

    def discover(self) -> None:
        """Subscribe to every selected topic that has a publisher and no tap yet."""
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.topics or not self.selection.takes(topic):
                continue
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            type_name = types[0]
            if len(types) > 1:
                self.node.get_logger().warn(f"{topic} has types {types}; taking {type_name}")
            try:
                definition = message_definition(type_name)
                msg_type = message_class(type_name)
            except (LookupError, OSError, ValueError, ImportError, AttributeError) as exc:
                self.node.get_logger().error(f"{topic}: no definition of {type_name}: {exc}")
                self.topics[topic] = None    # do not retry every period
                continue
            profiles = [i.qos_profile for i in infos]
            tapped = TappedTopic(topic, type_name, definition,
                                 yaml.safe_dump([qos_to_dict(q) for q in profiles],
                                                default_flow_style=False, sort_keys=False),
                                 type_hash_string(infos[0].topic_type_hash))
            self.topics[topic] = tapped
            self.on_topic(tapped)
            self.subscriptions.append(self.node.create_subscription(
                msg_type, topic, self._callback(tapped), request_qos(profiles, self.depth),
                raw=True))
            self.node.get_logger().info(f"tapping {topic} [{type_name}]")

    def _callback(self, tapped: TappedTopic):
        clock = self.node.get_clock()

        def on_raw(data: bytes, info) -> None:
            self.on_message(tapped, data, clock.now().nanoseconds,
                            int(info.get("source_timestamp", 0)),
                            int(info.get("publication_sequence_number", 0) or 0))
        return on_raw


# --- writing -------------------------------------------------------------------------------

@dataclass
class _TopicStats:
    channel_id: int
    tapped: TappedTopic
    count: int = 0


@dataclass
class McapBag:
    """A rosbag2-compatible MCAP file being written (zstd chunks, indexed).

    add_topic(TappedTopic) before its first write(...); close() writes the summary and the
    rosbag2 metadata. Thread-safe (one lock)."""
    path: Path
    _writer: object = field(default=None, init=False, repr=False)
    _stream: object = field(default=None, init=False, repr=False)
    _topics: dict = field(default_factory=dict, init=False)
    _schemas: dict = field(default_factory=dict, init=False)
    _first_ns: int = field(default=None, init=False)
    _last_ns: int = field(default=0, init=False)
    _lock: object = field(default_factory=threading.Lock, init=False, repr=False)

    def __post_init__(self):
        from mcap.writer import CompressionType, Writer

        self.path = Path(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = self.path.open("wb")
        self._writer = Writer(self._stream, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="rov_adaptive_control recorder")

    @property
    def closed(self) -> bool:
        return self._writer is None

    def add_topic(self, tapped: TappedTopic) -> None:
        with self._lock:
            if self.closed or tapped.topic in self._topics:
                return
            schema_id = self._schemas.get(tapped.type_name)
            if schema_id is None:
                schema_id = self._schemas[tapped.type_name] = self._writer.register_schema(
                    name=tapped.type_name, encoding="ros2msg",
                    data=tapped.definition.encode())
            channel_id = self._writer.register_channel(
                topic=tapped.topic, message_encoding="cdr", schema_id=schema_id,
                metadata={"offered_qos_profiles": tapped.offered_qos_yaml,
                          "topic_type_hash": tapped.type_hash})
            self._topics[tapped.topic] = _TopicStats(channel_id, tapped)

    def write(self, topic: str, data: bytes, log_ns: int, publish_ns: int,
              sequence: int = 0) -> None:
        """One CDR message; log_ns / publish_ns in ns since the Unix epoch."""
        with self._lock:
            if self.closed:
                return
            stats = self._topics[topic]
            self._writer.add_message(channel_id=stats.channel_id, log_time=log_ns,
                                     data=bytes(data), publish_time=publish_ns,
                                     sequence=sequence & 0xFFFFFFFF)
            stats.count += 1
            self._first_ns = log_ns if self._first_ns is None else min(self._first_ns, log_ns)
            self._last_ns = max(self._last_ns, log_ns)

    def counts(self) -> dict:
        """{topic: messages written}."""
        with self._lock:
            return {t: s.count for t, s in self._topics.items()}

    def bag_information(self) -> dict:
        """rosbag2_bagfile_information of this file (BagMetadata, version 9)."""
        start = self._first_ns or 0
        duration = max(0, self._last_ns - start)
        total = sum(s.count for s in self._topics.values())
        return {
            "version": BAG_VERSION,
            "storage_identifier": "mcap",
            "relative_file_paths": [self.path.name],
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total,
            "topics_with_message_count": [
                {"topic_metadata": {"name": s.tapped.topic, "type": s.tapped.type_name,
                                    "serialization_format": "cdr",
                                    # version 9: a YAML list here, a string in channels
                                    "offered_qos_profiles": yaml.safe_load(
                                        s.tapped.offered_qos_yaml),
                                    "type_description_hash": s.tapped.type_hash},
                 "message_count": s.count} for s in self._topics.values()],
            "compression_format": "",
            "compression_mode": "",
            "files": [{"path": self.path.name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": total}],
            "custom_data": {},
            "ros_distro": ROS_DISTRO,
        }

    def close(self) -> None:
        """Write the rosbag2 metadata and the summary; later writes are ignored."""
        with self._lock:
            if self.closed:
                return
            self._writer.add_metadata("rosbag2", {
                "serialized_metadata": yaml.safe_dump(self.bag_information(),
                                                      default_flow_style=False,
                                                      sort_keys=False),
                "ROS_DISTRO": ROS_DISTRO})
            self._writer.finish()
            self._stream.close()
            self._writer = None


# --- reading -------------------------------------------------------------------------------

def read_messages(path, topics=None):
    """Decoded messages of a recording in log-time order: yields (topic, type name, message,
    log_ns), the message decoded by mcap-ros2-support from the file's own schema (attribute
    access like the ROS message: msg.header.stamp.sec, msg.wrench.force.x)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(
                topics=None if topics is None else list(topics), log_time_order=True):
            yield channel.topic, schema.name, decoded, message.log_time
