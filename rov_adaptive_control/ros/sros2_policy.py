"""The SROS2 access-control policy of a mission, generated from its running graph.

    python -m rov_adaptive_control.ros.sros2_policy [--out config/sros2/rov_policy.xml]

starts `rov-mission` with mission_args (lock-step, the recorder and the Foxglove bridge on, in
a free ROS domain, discovery on loopback) once for each of the MISSIONS (the paper ROV; the
BlueROV2 Heavy with thrusters, allocated in the controller; the same with the
thruster_allocator node), waits until the graph holds every node of ENCLAVES that such a
mission runs and their endpoints are unchanged over STABLE_POLLS polls, stops the mission and
writes the policy of the union of the graphs (format 0.2.0 of sros2's policy.xsd): one
enclave per process, one profile per node with exactly what the graphs list for it: the topics it
publishes and subscribes, the services it serves (reply) and calls (request), the parameter
and type-description services, /rosout and /parameter_events included; names fully
qualified. One profile is added by hand (TUNING): the operator's tuning console, the only
enclave that may call the controller's parameter services and ~/arm; no mission process
calls them. `test/ros/test_sros2_policy.py` checks that the policy covers a running mission
exactly; what cannot be tested here (the PyPI Fast DDS has no security plugins): see
config/sros2/README.md.
"""
import argparse
import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

# The enclave of each node: one per process (an enclave belongs to a process's context):
# rov-mission's own process holds the monitor and the taps.
ENCLAVES = {
    "adaptive_controller": "/rov/controller",
    "plant_sim": "/rov/plant",
    "reference_path": "/rov/reference",
    "fault_relay": "/rov/fault_relay",
    "thruster_allocator": "/rov/thruster_allocator",
    "mission_monitor": "/rov/mission",
    "mcap_recorder": "/rov/mission",
    "rov_foxglove_bridge": "/rov/mission",
}
# The nodes of a mission started with mission_args.
MISSION_NODES = ("adaptive_controller", "plant_sim", "reference_path", "mission_monitor",
                 "mcap_recorder", "rov_foxglove_bridge")
SMALL_VEHICLE = ("--vehicle", "bluerov2_heavy", "--path-scale", "0.25", "--path-speed", "0.5")
# The missions the policy covers: {name: (rov-mission arguments beyond mission_args, nodes)}.
MISSIONS = {
    "paper_rov": ((), MISSION_NODES),
    "thrusters": (SMALL_VEHICLE + ("--param", "plant_sim:thrusters:=true"), MISSION_NODES),
    "thruster_allocator": (SMALL_VEHICLE + ("--thruster-allocator",),
                           MISSION_NODES + ("thruster_allocator",)),
}
KINDS = ("publish", "subscribe", "reply", "request")
# The tuning console: ros2 param / ros2 service call from this enclave, as node
# tuning_console (config/sros2/README.md).
TUNING_ENCLAVE, TUNING_NODE = "/rov/tuning", "/tuning_console"
CONTROLLER_SERVICES = ("arm", "disarm", "describe_parameters", "get_parameter_types",
                       "get_parameters", "list_parameters", "set_parameters",
                       "set_parameters_atomically")
TUNING = {
    "publish": {"/rosout"},
    "subscribe": {"/diagnostics", "/parameter_events"},
    "reply": set(),
    "request": {f"/adaptive_controller/{s}" for s in CONTROLLER_SERVICES},
}
STABLE_POLLS = 4
POLL_PERIOD_S = 0.5
DEFAULT_OUT = Path(__file__).resolve().parents[2] / "config" / "sros2" / "rov_policy.xml"


def mission_args(out_dir: Path, mission: str = "paper_rov") -> list:
    """The rov-mission arguments of one of the MISSIONS the policy is made from (and tested
    on)."""
    return ["--duration", "3600", "--record", str(out_dir / "policy.mcap"), "--foxglove", "0",
            "--quiet", *MISSIONS[mission][0]]


def union(graphs) -> dict:
    """{node: {kind: names}}: every node of the graphs with every name any of them lists."""
    out = {}
    for graph in graphs:
        for fqn, kinds in graph.items():
            mine = out.setdefault(fqn, {kind: set() for kind in KINDS})
            for kind in KINDS:
                mine[kind] |= set(kinds[kind])
    return out


def node_name(namespace: str, name: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


def graph_of(node, skip=()) -> dict:
    """{fully qualified node name: {kind: set of names}} of every node node's graph shows,
    but node itself, hidden nodes (_name) and the names in skip."""
    graph = {}
    for name, namespace in node.get_node_names_and_namespaces():
        fqn = node_name(namespace, name)
        if name.startswith("_") or fqn in skip or fqn == node.get_fully_qualified_name():
            continue
        graph[fqn] = {
            "publish": {t for t, _ in node.get_publisher_names_and_types_by_node(name,
                                                                               namespace)},
            "subscribe": {t for t, _ in node.get_subscriber_names_and_types_by_node(name,
                                                                                  namespace)},
            "reply": {s for s, _ in node.get_service_names_and_types_by_node(name, namespace)},
            "request": {s for s, _ in node.get_client_names_and_types_by_node(name, namespace)},
        }
    return graph


def policy_xml(graph: dict) -> str:
    """The SROS2 policy of a graph ({node: {kind: names}}) plus the tuning console."""
    nodes = dict(graph)
    nodes[TUNING_NODE] = TUNING
    enclaves = {}
    for fqn in sorted(nodes):
        short = fqn.rsplit("/", 1)[-1]
        path = TUNING_ENCLAVE if fqn == TUNING_NODE else ENCLAVES.get(short, f"/rov/{short}")
        enclaves.setdefault(path, []).append(fqn)
    policy = ET.Element("policy", version="0.2.0")
    xml_enclaves = ET.SubElement(policy, "enclaves")
    for path in sorted(enclaves):
        profiles = ET.SubElement(ET.SubElement(xml_enclaves, "enclave", path=path), "profiles")
        for fqn in enclaves[path]:
            namespace, short = fqn.rsplit("/", 1)
            profile = ET.SubElement(profiles, "profile", ns=namespace or "/", node=short)
            for kind in KINDS:
                names = sorted(nodes[fqn][kind])
                if not names:
                    continue
                tag, item = ("topics", "topic") if kind in ("publish", "subscribe") \
                    else ("services", "service")
                rules = ET.SubElement(profile, tag, {kind: "ALLOW"})
                for name in names:
                    ET.SubElement(rules, item).text = name
    ET.indent(policy, space="  ")
    header = ("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- Generated by python -m "
              "rov_adaptive_control.ros.sros2_policy from the graphs of running missions "
              "(rov-mission with that module's mission_args and MISSIONS: lock-step, "
              "recorder and Foxglove bridge on; the paper ROV, the BlueROV2 Heavy with "
              "thrusters, and with thruster_allocator); do not edit. See "
              "config/sros2/README.md. -->\n")
    return header + ET.tostring(policy, encoding="unicode") + "\n"


def allowed(policy_text: str) -> dict:
    """{fully qualified node name: {kind: names}} a policy allows (the inverse of
    policy_xml for its profiles)."""
    root = ET.fromstring(policy_text)
    out = {}
    for profile in root.iter("profile"):
        fqn = node_name(profile.get("ns", "/"), profile.get("node"))
        kinds = out.setdefault(fqn, {kind: set() for kind in KINDS})
        for rules in list(profile):
            for kind in KINDS:
                if rules.get(kind) == "ALLOW":
                    kinds[kind] |= {e.text for e in rules}
    return out


def wait_for_graph(node, expected, deadline_s: float, alive=lambda: True) -> dict:
    """The graph of the nodes in expected (by name; any other node in the domain is not the
    mission's and is left out) once all are in it and it is unchanged over STABLE_POLLS
    polls POLL_PERIOD_S apart; RuntimeError after deadline_s or when alive() turns false."""
    end = time.monotonic() + deadline_s
    last, same, seen = None, 0, set()
    while time.monotonic() < end and alive():
        whole = graph_of(node)
        seen = set(whole)
        graph = {fqn: kinds for fqn, kinds in whole.items()
                 if fqn.rsplit("/", 1)[-1] in expected}
        present = {fqn.rsplit("/", 1)[-1] for fqn in graph}
        if set(expected) <= present and graph == last:
            same += 1
            if same >= STABLE_POLLS:
                return graph
        else:
            same = 0
        last = graph
        time.sleep(POLL_PERIOD_S)
    raise RuntimeError(f"the graph did not settle with the nodes {sorted(expected)} within "
                       f"{deadline_s} s; it holds {sorted(seen)} (a node renamed or added: "
                       "update ENCLAVES and MISSION_NODES in ros/sros2_policy.py)")


def generate(out_file: Path, work_dir: Path, deadline_s: float = 300.0) -> dict:
    """Run each of the MISSIONS, write the policy of their graphs to out_file; the union."""
    graphs = [mission_graph(name, work_dir / name, deadline_s) for name in MISSIONS]
    graph = union(graphs)
    out_file.write_text(policy_xml(graph))
    return graph


def mission_graph(mission: str, work_dir: Path, deadline_s: float) -> dict:
    """Run the mission in a free domain; its settled graph."""
    work_dir.mkdir(parents=True, exist_ok=True)
    import domain_coordinator
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    with domain_coordinator.domain_id() as domain:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain),
                   ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        process = subprocess.Popen(
            [sys.executable, "-m", "rov_adaptive_control.ros.mission", "--domain-id",
             str(domain), "--out", str(work_dir), *mission_args(work_dir, mission)], env=env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=int(domain),
                   signal_handler_options=SignalHandlerOptions.NO)
        node = Node("_sros2_policy_probe", context=context,
                    start_parameter_services=False, enable_rosout=False)
        try:
            graph = wait_for_graph(node, MISSIONS[mission][1], deadline_s,
                                   alive=lambda: process.poll() is None)
        finally:
            node.destroy_node()
            rclpy.try_shutdown(context=context)
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
                try:
                    process.wait(timeout=60)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
    return graph


def main(argv=None) -> int:
    import tempfile

    ap = argparse.ArgumentParser(prog="python -m rov_adaptive_control.ros.sros2_policy",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="policy file written")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as work:
        try:
            graph = generate(args.out, Path(work))
        except RuntimeError as exc:
            print(f"sros2_policy: {exc}", file=sys.stderr)
            return 1
    print(f"wrote {args.out}: {len(graph)} nodes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
