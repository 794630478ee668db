"""ROS 2 runtime helpers shared by the nodes, the command line and the tools."""

from __future__ import annotations

import signal
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager

#: what stops a node: Ctrl-C (also the second one ``ros2 launch`` forwards) and SIGTERM
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Shutdown:
    """SIGINT and SIGTERM as a request to stop, for a command that runs ROS 2 nodes.

    A signal sets :attr:`requested`, which the command's spin loop checks between two
    ``spin_once`` (so within its timeout); it never raises inside an executor callback, where
    an exception aborts the process, nor in a half-built node. Only in an :func:`interruptible`
    stretch of the start (compiling the model's kernels: nothing to finish yet) does the first
    signal raise :class:`KeyboardInterrupt` at once. Signals after the first change nothing.
    """

    def __init__(self) -> None:
        # plain flags: a handler may run inside another (two signals in quick succession),
        # where taking a lock that the first one holds (threading.Event.set) would deadlock
        self.requested = False
        self.interruptible = False
        self._previous = {signum: signal.signal(signum, self._on_signal) for signum in STOP_SIGNALS}

    def _on_signal(self, signum: int, frame) -> None:
        self.requested = True
        if self.interruptible:
            self.interruptible = False
            raise KeyboardInterrupt(f"stopped by {signal.Signals(signum).name} while starting")

    def running(self) -> bool:
        """No stop requested, and the ROS context is still up."""
        import rclpy

        return not self.requested and rclpy.ok()

    def restore(self) -> None:
        """Put back the handlers that were in place before."""
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)


#: the :class:`Shutdown` of the running :func:`ros_session` (signal handlers are per process)
_session: list[Shutdown] = []


@contextmanager
def interruptible() -> Iterator[None]:
    """A stretch of a node's start that a stop signal ends at once with
    :class:`KeyboardInterrupt` (nothing created in it needs finishing); raises at its start
    if a stop was requested already. Outside a :func:`ros_session` it does nothing."""
    if not _session:
        yield
        return
    shutdown = _session[-1]
    if shutdown.requested:
        raise KeyboardInterrupt("stopped while starting")
    shutdown.interruptible = True
    try:
        yield
    finally:
        shutdown.interruptible = False


@contextmanager
def ros_session(ros_args: list[str] | None) -> Iterator[Shutdown]:
    """``rclpy.init`` with rclpy's own signal handlers off and :class:`Shutdown`'s on.

    A stop in an :func:`interruptible` stretch (:class:`KeyboardInterrupt` out of the ``with``
    block) ends the block quietly; the caller then returns 0 like after any stop. The context
    is shut down at the end, after the block has closed its nodes (and finished their logs):
    with rclpy's handlers the context would go first, on the signal, under the feet of a node
    still publishing.
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    shutdown = Shutdown()
    _session.append(shutdown)
    try:
        rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
        yield shutdown
    except KeyboardInterrupt:
        if not shutdown.requested:  # not a stop signal's
            raise
    finally:
        _session.remove(shutdown)
        rclpy.try_shutdown()
        shutdown.restore()


def exit_on_stop_signals() -> None:
    """Until a :class:`Shutdown` takes over: SIGINT or SIGTERM ends the process at once with
    exit status 0, without a traceback (the executables call this first, while rclpy and the
    command load: nothing has been started that needs finishing)."""
    for signum in STOP_SIGNALS:
        signal.signal(signum, _exit_quietly)


def _exit_quietly(signum: int, frame) -> None:
    raise SystemExit(0)


def fast_executor():
    """rclpy's events executor where there is one (Jazzy: experimental), else the
    single-threaded one. The single-threaded executor rebuilds its wait set in Python for
    every callback: at 500–1000 commands per second the sim node's executor thread then holds
    the interpreter lock so much that the simulation thread falls 50 ms behind real time
    (measured with 2 ms periods; with the events executor the lag stays at ≈ 3 ms)."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor()
    return EventsExecutor()


def sim_process(options: list[str], **popen) -> subprocess.Popen:
    """``ros2 run trum_ros sim --no-demo --no-status OPTIONS`` in a process of its own
    (``OPTIONS`` may end in ``--ros-args ...``); ``popen`` goes to :class:`subprocess.Popen`."""
    return subprocess.Popen([sys.executable, "-m", "trum_ros.cli.ros_entry", "sim",
                             "--no-demo", "--no-status", *options], **popen)


def stop_process(process: subprocess.Popen, timeout_s: float = 10.0) -> None:
    """SIGINT (the node's own shutdown: a log is finished), then kill after ``timeout_s``."""
    process.send_signal(signal.SIGINT)
    try:
        process.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
