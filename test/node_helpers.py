"""Helpers of the node tests: a private ROS domain, a background executor, probes.

Importing this module gives the test process a ROS domain of its own (from its pid) and keeps
discovery on this host, so parallel test runs do not see each other's nodes.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable

os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 200)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import rclpy  # noqa: E402  (after the domain is chosen)
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

#: The resolved model with a tiny contact grid (fast enough for tests).
TINY = [Parameter("model", value="resolved"), Parameter("contact.nodes_per_tooth", value=2),
        Parameter("contact.nodes_radial", value=1)]


def wait_for(predicate: Callable[[], bool], timeout_s: float, what: str) -> None:
    """Poll ``predicate`` until true; fail the test naming ``what`` after ``timeout_s``."""
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(0.005)


class Ros:
    """rclpy initialised, one executor spinning the added nodes on a background thread."""

    def __init__(self) -> None:
        rclpy.init()
        self.executor = SingleThreadedExecutor()
        self._nodes = []
        self._closing = threading.Event()
        self.errors: list[BaseException] = []
        """Exceptions the executor raised (a callback's, or one of a node being destroyed)."""
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        # spin_once in a loop: one callback's exception must not end the spinning for the
        # rest of the module (every later test would wait for callbacks that never run)
        while not self._closing.is_set() and rclpy.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception as exc:  # shutdown while spinning, or a callback's error
                if self._closing.is_set() or not rclpy.ok():
                    return
                self.errors.append(exc)

    def add(self, node):
        self.executor.add_node(node)
        self._nodes.append(node)
        return node

    def remove(self, node) -> None:
        self.executor.remove_node(node)
        self._nodes.remove(node)
        node.destroy_node()

    def call(self, client, request, timeout_s: float = 60.0):
        """Call a service and wait for its response."""
        assert client.wait_for_service(timeout_sec=10.0), f"service {client.srv_name} not available"
        future = client.call_async(request)
        wait_for(future.done, timeout_s, f"a response of {client.srv_name}")
        return future.result()

    def close(self) -> None:
        for node in list(self._nodes):
            self.remove(node)
        self._closing.set()
        self.executor.shutdown()
        rclpy.try_shutdown()
        self._thread.join(timeout=5.0)


def diagnostic_values(sim) -> dict[str, str]:
    """The sim's diagnostics as a dict."""
    return {kv.key: kv.value for kv in sim.diagnostics().values}
