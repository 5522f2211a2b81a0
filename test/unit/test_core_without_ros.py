"""The core imports and runs with rclpy and every message package unimportable."""
import subprocess
import sys
import textwrap

CORE_MODULES = [
    "rov_adaptive_control.model.kinematics", "rov_adaptive_control.model.regressor",
    "rov_adaptive_control.control.gains", "rov_adaptive_control.control.tracking", "rov_adaptive_control.control.laws",
    "rov_adaptive_control.control.dac", "rov_adaptive_control.control.daac",
    "rov_adaptive_control.control.supervisor", "rov_adaptive_control.sim.latency",
    "rov_adaptive_control.sim.metrics", "rov_adaptive_control.sim.reference",
    "rov_adaptive_control.sim.closed_loop", "rov_adaptive_control.model.vehicle", "rov_adaptive_control.model.fossen",
    "rov_adaptive_control.sim.integrators", "rov_adaptive_control.sim.plant",
]
BLOCKED = ["rclpy", "std_msgs", "geometry_msgs", "nav_msgs", "trajectory_msgs",
           "diagnostic_msgs", "std_srvs", "rosgraph_msgs", "builtin_interfaces"]


def test_core_imports_and_runs_with_rclpy_blocked():
    script = textwrap.dedent(f"""
        import importlib, sys
        for name in {BLOCKED!r}:
            sys.modules[name] = None  # makes `import name` raise ImportError
        for module in {CORE_MODULES!r}:
            importlib.import_module(module)
        from rov_adaptive_control.sim.scenario import Scenario
        from rov_adaptive_control.control.config import ControllerConfig
        from rov_adaptive_control.sim.closed_loop import simulate
        for design in ("DAC", "DAAC"):
            scenario = Scenario(duration_s=2.0, noise=True)
            metrics = simulate(scenario, ControllerConfig(design).build(scenario.h_s)).metrics
            assert metrics["bounded"] and metrics["steps"] == 40, metrics
        loaded = [m for m in sys.modules if m.split(".")[0] in {BLOCKED!r}
                  and sys.modules[m] is not None]
        assert not loaded, loaded
        print("core ok")
    """)
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    assert "core ok" in result.stdout
