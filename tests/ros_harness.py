"""Launch-free integration testing: real node executables as separate processes.

The node executables are started from the colcon install space exactly where ``ros2 run``
looks (``install/<pkg>/lib/<pkg>/<exe>``), on the ROS domain reserved for this test session,
with discovery limited to localhost. They are stopped with SIGINT (SIGKILL would leave Fast DDS
shared-memory segments behind that disturb later runs) and must exit cleanly.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / "install"


def executable(package: str, name: str) -> Path:
    """Path of an installed node executable, where ``ros2 run package name`` finds it."""
    return INSTALL / package / "lib" / package / name


def ros_args(params: dict | None = None, namespace: str | None = None,
             remaps: dict | None = None) -> list[str]:
    args = ["--ros-args"]
    for key, value in (params or {}).items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ["-p", f"{key}:={text}"]
    if namespace:
        args += ["-r", f"__ns:={namespace}"]
    for src, dst in (remaps or {}).items():
        args += ["-r", f"{src}:={dst}"]
    return args


class NodeProcess:
    """One node executable running in its own process, output captured to a log file."""

    def __init__(self, package: str, name: str, log_dir: Path, params: dict | None = None,
                 namespace: str | None = None, remaps: dict | None = None,
                 extra_args: list[str] | None = None) -> None:
        self.package, self.name = package, name
        tag = f"{namespace.strip('/').replace('/', '_')}_" if namespace else ""
        self.log_path = log_dir / f"{tag}{package}_{name}_{time.monotonic_ns()}.log"
        self._log = self.log_path.open("wb")
        cmd = [str(executable(package, name)), *(extra_args or []),
               *ros_args(params, namespace, remaps)]
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT,
                                     env=os.environ.copy(), stdin=subprocess.DEVNULL)

    def output(self) -> str:
        self._log.flush()
        return self.log_path.read_text(errors="replace")

    def running(self) -> bool:
        return self.proc.poll() is None

    def stop(self, sig: int = signal.SIGINT, timeout: float = 10.0) -> int:
        """Stop the process with ``sig`` and return its exit code (SIGKILL if it hangs)."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._log.close()
        return self.proc.returncode


class TestNode:
    """An rclpy node living in the test process, spun on demand by :meth:`spin_until`."""

    def __init__(self, context, name: str = "test_probe") -> None:
        self.node = Node(name, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate: Callable[[], bool], timeout: float,
                   what: str = "condition") -> None:
        """Spin until ``predicate()`` holds; AssertionError naming ``what`` after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise AssertionError(f"timed out after {timeout} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.01)

    def call(self, client, request, timeout: float = 10.0):
        """Call a service once it is discovered and return the response."""
        if not client.wait_for_service(timeout_sec=timeout):
            raise AssertionError(f"service {client.srv_name} not available after {timeout} s")
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f"response of {client.srv_name}")
        return future.result()

    def destroy(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def new_context(domain_id: int):
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    return context


def signal_name(code: int) -> str:
    return signal.Signals(-code).name if code < 0 else str(code)
