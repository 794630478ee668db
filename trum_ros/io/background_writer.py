"""A :class:`~trum_ros.io.mcap_log.Ros2McapWriter` driven from a thread of its own.

Whoever records (the ``sim`` node's model thread, an executor's callbacks) only queues: the
message encoding into records, the chunk compression (lz4 and zstd release the GIL while
they compress) and the file I/O run on the writer thread. Every operation, registrations
included, is done on that thread in the order it was queued, so a channel's Schema and
Channel records precede its first Message in the file whichever thread registered it. A
chunk is finished at least every ``flush_period_s`` of wall time, so a killed process loses
about that much.
"""

from __future__ import annotations

import itertools
import queue
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from typing import Any

from trum_ros.io.mcap_log import Ros2McapWriter

_STOP = object()


class BackgroundWriter:
    """Queue of writes to a log, done on a writer thread.

    Parameters
    ----------
    log : Ros2McapWriter
        The log (used by the writer thread only from now on).
    flush_period_s : float, optional
        Longest wall time between two chunks reaching the file.
    max_backlog : int, optional
        Queued operations at which a further one waits for the writer (0: no limit). The
        queue is lossless: it makes the producer wait, it never drops.
    name : str, optional
        The writer thread's name.
    """

    def __init__(self, log: Ros2McapWriter, *, flush_period_s: float = 1.0, max_backlog: int = 0,
                 name: str = "trum-log-writer") -> None:
        self._log = log
        self._flush_period_s = flush_period_s
        self._queue: queue.Queue = queue.Queue(maxsize=max_backlog)
        self._keys = itertools.count(1)
        self._channels: dict[int, int] = {}  # key -> channel id (writer thread)
        self.written = 0
        """Messages written (handed to the log)."""
        self.error: BaseException | None = None
        """The first failure of a queued operation, or None; the operations after it still run."""
        self.cpu_s = 0.0
        """CPU time the writer thread has used, s."""
        self._closed = False
        self.thread = threading.Thread(target=self._run, name=name, daemon=True)
        self.thread.start()

    @property
    def backlog(self) -> int:
        """Operations queued, not yet done (a :meth:`write_many` batch is one)."""
        return self._queue.qsize()

    def add_channel(self, topic: str, msgtype: str, **options: Any) -> int:
        """Queue the registration of a topic (``options`` as for
        :meth:`Ros2McapWriter.add_channel`); returns the key its messages are written with."""
        key = next(self._keys)  # (atomic: the executor and the model thread may both register)
        self._queue.put((self._register, (key, topic, msgtype, options)))
        return key

    def write(self, key: int, log_time_ns: int, data: bytes, publish_time_ns: int | None = None) -> None:
        """Queue one serialised message on the channel ``key``."""
        self._queue.put((self._write, (key, log_time_ns, data, publish_time_ns)))

    def write_many(self, messages: Iterable[tuple[int, int, bytes]]) -> None:
        """Queue messages ``(key, log time ns, data)`` as one operation; the iterable is
        consumed on the writer thread (a generator's encoding runs there)."""
        self._queue.put((self._write_many, (messages,)))

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """Queue a metadata record."""
        self._queue.put((self._log.add_metadata, (name, dict(data))))

    def close(self) -> None:
        """Do what is queued, then finish the log (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._queue.put((_STOP, ()))
        self.thread.join()
        self._log.close()

    # writer thread ---------------------------------------------------------

    def _register(self, key: int, topic: str, msgtype: str, options: dict[str, Any]) -> None:
        self._channels[key] = self._log.add_channel(topic, msgtype, **options)

    def _write(self, key: int, log_time_ns: int, data: bytes, publish_time_ns: int | None) -> None:
        self._log.write(self._channels[key], log_time_ns, data, publish_time_ns)
        self.written += 1

    def _write_many(self, messages: Iterable[tuple[int, int, bytes]]) -> None:
        for key, log_time_ns, data in messages:
            self._log.write(self._channels[key], log_time_ns, data)
            self.written += 1

    def _run(self) -> None:
        next_flush = time.monotonic() + self._flush_period_s
        cpu0 = time.thread_time()
        while True:
            self.cpu_s = time.thread_time() - cpu0
            try:
                function, args = self._queue.get(timeout=max(0.0, next_flush - time.monotonic()))
            except queue.Empty:
                function, args = None, ()
            if function is _STOP:
                return
            self._guarded(function, args)
            if time.monotonic() >= next_flush:
                self._guarded(self._log.flush, ())
                next_flush = time.monotonic() + self._flush_period_s

    def _guarded(self, function: Callable[..., None] | None, args: tuple) -> None:
        if function is None:
            return
        try:
            function(*args)
        except Exception as exc:  # reported through `error`; the producers keep running
            if self.error is None:
                self.error = exc
