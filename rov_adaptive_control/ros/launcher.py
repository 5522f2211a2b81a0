"""The node processes of `rov-mission`, each in its own session / process group."""
import contextlib
import os
import signal
import subprocess
import time
from pathlib import Path


class NodeProcesses:
    """Started processes by name, their output in one log file each."""

    def __init__(self):
        self.procs = {}
        self.logs = []

    def start(self, name: str, argv: list, env: dict, log_path: Path) -> None:
        log = open(log_path, "wb")
        self.logs.append(log)
        self.procs[name] = subprocess.Popen(argv, env=env, stdout=log, stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL, start_new_session=True)

    def dead(self) -> list:
        """(name, exit code) of every process that has ended."""
        return [(n, p.returncode) for n, p in self.procs.items() if p.poll() is not None]

    def stop(self, deadline_s: float = 10.0) -> None:
        """SIGINT each group, SIGTERM after deadline_s, SIGKILL after as long again."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            alive = [p for p in self.procs.values() if p.poll() is None]
            for p in alive:
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(p.pid, sig)
            end = time.monotonic() + deadline_s
            while time.monotonic() < end and any(p.poll() is None for p in alive):
                time.sleep(0.05)
            if all(p.poll() is not None for p in self.procs.values()):
                break
        for p in self.procs.values():
            # the group may hold grandchildren; make sure none survive
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(p.pid, signal.SIGKILL)
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(timeout=deadline_s)
        for log in self.logs:
            log.close()
