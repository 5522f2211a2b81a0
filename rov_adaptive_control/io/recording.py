"""rosbag2-compatible MCAP recordings: message definitions, topic selection, writing and
reading back. ROS-free: the graph side (raw subscriptions, their QoS) is
`rov_adaptive_control.ros.topic_tap`.

Shared by the `mcap_recorder` node (ros/nodes/recorder.py), the Foxglove bridge
(ros/nodes/foxglove_bridge.py) and `rov-sim plot` (cli/plot.py). Every file format is written
by a library: MCAP records by `mcap.writer.Writer`, YAML by PyYAML; messages stay the CDR bytes
the middleware delivered (rclpy raw subscriptions), so a recording holds exactly what was
published.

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

Crash safety: a chunk is closed and flushed to the file once it holds FLUSH_PERIOD_S of
messages (by their log times), and the recorder node flushes on a timer too, so a killed
recorder (kill -9, power loss of the process) loses at most the last FLUSH_PERIOD_S of what
it received. Such a file has every chunk but no summary and no footer: the mcap library's
standard reader cannot open it until `recover` (`rov-sim recover FILE.mcap`) rewrites it
from its records, with the summary and the rosbag2 metadata.
"""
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
# The topics of this system: every rov/ topic, the mission clock and the diagnostics,
# relative: in the tap's namespace (TopicSelection.in_namespace).
DEFAULT_PREFIXES = ("rov/",)
DEFAULT_TOPICS = ("clock", "diagnostics")
# Close and flush a chunk once it holds this much time of messages (log time), s.
FLUSH_PERIOD_S = 0.25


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


# --- topic selection ---------------------------------------------------------------------

def name_in_namespace(name: str, namespace: str) -> str:
    """A topic name (or a prefix ending in '/') resolved in namespace as ROS resolves a
    relative name: an absolute name stays, "rov/wrench" in "/vehicle2" is
    "/vehicle2/rov/wrench", in "/" it is "/rov/wrench". "~" names are not taken."""
    if name.startswith("/"):
        return name
    return namespace.rstrip("/") + "/" + name


@dataclass(frozen=True)
class TopicSelection:
    """Which topics a tap takes: those starting with one of `prefixes` and those named in
    `topics` (exact names). Hidden topics (a '/_' segment) and services are never taken.
    Relative names (the defaults) mean names in the tap's namespace: `in_namespace` makes
    them absolute before the tap uses them."""
    prefixes: tuple = DEFAULT_PREFIXES
    topics: tuple = DEFAULT_TOPICS

    def in_namespace(self, namespace: str) -> "TopicSelection":
        """The selection with every relative name resolved in namespace ("/", "/vehicle2")."""
        return TopicSelection(tuple(name_in_namespace(p, namespace) for p in self.prefixes),
                              tuple(name_in_namespace(t, namespace) for t in self.topics))

    def validate(self) -> None:
        for name in ("prefixes", "topics"):
            for value in getattr(self, name):
                if not (isinstance(value, str) and value.startswith("/")):
                    raise ValueError(f"TopicSelection.{name}: {value!r} must be an absolute "
                                     "topic name (start with '/'); resolve relative names "
                                     "with in_namespace")

    def takes(self, topic: str) -> bool:
        if "/_" in topic:
            return False
        return topic in self.topics or any(topic.startswith(p) for p in self.prefixes)


@dataclass(frozen=True)
class TappedTopic:
    """A topic a tap subscribed to: name, type "pkg/msg/Type", the ros2msg definition, the
    publishers' QoS (rosbag2 YAML) and the type hash."""
    topic: str
    type_name: str
    definition: str
    offered_qos_yaml: str
    type_hash: str = ""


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
    rosbag2 metadata. A chunk is written out (and the file flushed) once its messages span
    flush_period_s of log time, and at flush(); None: only at 1 MiB chunks (mcap's default)
    and close. Thread-safe (one lock)."""
    path: Path
    flush_period_s: float = FLUSH_PERIOD_S
    _writer: object = field(default=None, init=False, repr=False)
    _stream: object = field(default=None, init=False, repr=False)
    _topics: dict = field(default_factory=dict, init=False)
    _schemas: dict = field(default_factory=dict, init=False)
    _first_ns: int = field(default=None, init=False)
    _last_ns: int = field(default=0, init=False)
    _chunk_start_ns: int = field(default=None, init=False)   # oldest unflushed message
    chunks_flushed: int = field(default=0, init=False)       # chunks written out so far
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
            if self._chunk_start_ns is None:
                self._chunk_start_ns = log_ns
            elif self.flush_period_s is not None and \
                    log_ns - self._chunk_start_ns >= self.flush_period_s * 1e9:
                self._flush_locked()

    def flush(self) -> None:
        """Write the open chunk (if any) and flush the file: what was written so far
        survives a kill of this process (recover makes the file readable again)."""
        with self._lock:
            if not self.closed and self._chunk_start_ns is not None:
                self._flush_locked()

    def _flush_locked(self) -> None:
        self._writer.flush()            # finishes the chunk, flushes the stream
        self._chunk_start_ns = None
        self.chunks_flushed += 1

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

def recover(path, out=None) -> dict:
    """Rewrite a recording that lost its end (its recorder was killed: chunks but no summary,
    no footer, maybe a torn last record) as a complete file, with the summary and the rosbag2
    metadata: every schema, channel and message up to the last whole record, in file order.
    Written to `out` (default: in place, through a temporary file beside it and a rename, so
    an interrupted recover leaves the original). A file whose summary reads is left as it is.

    Returns {"messages": kept, "topics": n, "lost_bytes": bytes after the last whole record,
    "rewritten": bool, "path": the readable file}."""
    import struct

    import zstandard
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap.records import Channel, Footer, Message, Schema
    from mcap.stream_reader import StreamReader

    # what reading a record cut short raises: the end of the file inside a record (mcap), a
    # short field (struct), a chunk whose CRC or compressed frame does not check out
    TORN_RECORD_ERRORS = (McapError, EOFError, struct.error, ValueError, zstandard.ZstdError)

    path = Path(path)
    target = Path(out) if out is not None else path
    with path.open("rb") as stream:
        try:
            complete = make_reader(stream).get_summary() is not None
        except TORN_RECORD_ERRORS:
            complete = False
    if complete:
        if target != path:
            target.write_bytes(path.read_bytes())
        return {"messages": None, "topics": None, "lost_bytes": 0, "rewritten": False,
                "path": target}
    temporary = target.with_name(target.name + ".recovering")
    bag = McapBag(temporary, flush_period_s=None)
    schemas, channels, kept, good_end = {}, {}, 0, 0
    size = path.stat().st_size
    with path.open("rb") as stream:
        records = StreamReader(stream, validate_crcs=True).records
        try:
            for record in records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record.topic
                    schema = schemas[record.schema_id]
                    bag.add_topic(TappedTopic(
                        record.topic, schema.name, schema.data.decode(),
                        record.metadata.get("offered_qos_profiles", ""),
                        record.metadata.get("topic_type_hash", "")))
                elif isinstance(record, Message):
                    bag.write(channels[record.channel_id], record.data, record.log_time,
                              record.publish_time, record.sequence)
                    kept += 1
                elif isinstance(record, Footer):
                    break
                good_end = stream.tell()
        except TORN_RECORD_ERRORS:      # the torn tail: a record the kill cut short
            pass
    bag.close()
    temporary.replace(target)
    return {"messages": kept, "topics": len(channels), "lost_bytes": max(0, size - good_end),
            "rewritten": True, "path": target}


def recorded_topics(path) -> list:
    """The topic names of a recording's channels (from its summary), sorted."""
    from mcap.reader import make_reader

    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    return sorted({c.topic for c in summary.channels.values()}) if summary else []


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
