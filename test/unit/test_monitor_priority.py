"""rov-mission's monitor yields a core to the loop: scheduling.lower_priority raises the nice
value of every thread of its process (the node processes, started before, keep theirs), and
--monitor-nice is checked."""
import subprocess
import sys

import pytest

from rov_adaptive_control.ros.mission import MONITOR_NICE, parse_args

CHILD = r"""
import os, threading
from rov_adaptive_control.ros import scheduling
started = threading.Event(); stop = threading.Event()
def worker():
    started.set(); stop.wait(30)
t = threading.Thread(target=worker, daemon=True); t.start(); started.wait(30)
child = __import__("subprocess").Popen(["sleep", "30"])
base = os.getpriority(os.PRIO_PROCESS, 0)
values = scheduling.lower_priority(int(os.environ["INCREMENT"]))
print(base, len(values), min(values), max(values),
      os.getpriority(os.PRIO_PROCESS, child.pid))
child.kill(); stop.set()
"""


@pytest.mark.parametrize("increment", [0, 10, 19])
def test_every_thread_is_niced_and_a_child_started_before_is_not(increment):
    out = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                         timeout=60, env={"INCREMENT": str(increment), "PATH": "/usr/bin:/bin",
                                          "PYTHONPATH": ":".join(sys.path)})
    assert out.returncode == 0, out.stderr
    base, threads, low, high, child = (int(v) for v in out.stdout.split())
    assert threads >= 2
    assert low == high == min(19, base + increment)
    assert child == base


def test_the_flag_defaults_on_in_real_time_only_and_is_checked(capsys):
    assert parse_args(["--mode", "realtime"]).monitor_nice == MONITOR_NICE > 0
    assert parse_args(["--mode", "lockstep"]).monitor_nice == 0
    assert parse_args(["--mode", "lockstep", "--monitor-nice", "3"]).monitor_nice == 3
    assert parse_args(["--monitor-nice", "0"]).monitor_nice == 0
    for bad in ("-1", "20"):
        with pytest.raises(SystemExit):
            parse_args(["--monitor-nice", bad])
        assert "--monitor-nice" in capsys.readouterr().err
    with pytest.raises(ValueError, match="0..19"):
        from rov_adaptive_control.ros import scheduling
        scheduling.lower_priority(20)
