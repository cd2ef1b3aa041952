"""Progress of long commands on stderr, and ftctrl's one-line notes.

One status line, rewritten in place (``\\r``) at most 10 times a second, on a terminal only::

    ftctrl sweep robustness: 37% runs 74/200, 3 failed | 9 s elapsed, ETA 16 s

Work is counted in simulated seconds (times the members of a batch): whole parts (a plant, a
run, a batch) through :meth:`Progress.stage`, and the part in progress by the sampled-data loop
(:mod:`ftctrl.loop`), which calls :func:`ticker`'s callable once per block of rows. The loop may
run in several threads (the physics groups of a batch): :meth:`Progress.tick` takes a lock, and
draws only when 0.1 s have passed, so it costs well under a microsecond a block
(``benchmarks/progress_overhead.py``). When stderr is not a terminal the display writes a plain
line at most every 30 s (a long sweep's log shows it is alive, a short one stays clean) and
never a carriage return; with ``quiet`` it writes nothing.

A small writer of its own rather than tqdm or rich: the lock and the rate limit have to be
ftctrl's anyway (updates from physics threads, finished parts plus the one in flight), and what
is left is formatting one line.
"""

from __future__ import annotations

import os
import shutil
import sys
import threading
import time

_active: Progress | None = None  # the display the loop reports to (one at a time)
_clock = time.monotonic


def ticker():
    """The active display's :meth:`Progress.tick` (called with simulated seconds), or ``None``:
    no display, or a worker process forked from the one that shows it."""
    p = _active
    if p is None or p.pid != os.getpid() or p.mode == "off":
        return None
    return p.tick


def _duration(seconds: float) -> str:
    if not seconds < 1e9:  # nan, inf
        return "?"
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class Progress:
    """A status line for ``total`` units of work (simulated seconds), with an ETA.

    Args:
        title: what runs (``ftctrl run minimal``); total: units of work (> 0).
        stream: where to write (default ``sys.stderr``); a terminal (``isatty()``) gets the
            live line, anything else a plain line at most every ``log_interval`` seconds.
        quiet: write nothing (``--quiet``).
        part: the size of one part (a run's duration): the line then shows the simulated time
            of the part in flight, ``t=4.4/12 s``.

    Use as a context manager: inside it, the loop's blocks of rows advance the display.
    """

    interval = 0.1  # s between redraws (at most 10 a second)
    log_interval = 30.0  # s between plain lines when the stream is not a terminal

    def __init__(self, title: str, total: float, stream=None, quiet: bool = False, part: float | None = None):
        self.title, self.total = title, max(float(total), 1e-300)
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.mode = "off" if quiet else ("tty" if isatty is not None and isatty() else "log")
        self.part = part
        self.pid = os.getpid()
        self._lock = threading.Lock()
        self._done = 0.0  # finished parts
        self._partial = 0.0  # the part in flight, from the loop
        self._start_done = 0.0
        self._text = ""
        self.t0 = _clock()
        self._last = self.t0 - self.interval  # the first update draws at once
        self._last_log = self.t0
        self._shown = False
        self._stop = threading.Event()
        self._beat: threading.Thread | None = None

    # --- updates ----------------------------------------------------------------------------
    def tick(self, amount: float) -> None:
        """``amount`` more units of the part in flight (any thread; cheap)."""
        with self._lock:
            self._partial += amount
            now = _clock()
            if now - self._last >= self.interval:
                self._last = now
                self._show(now)

    def stage(self, text: str | None = None, done: float | None = None, resumed: bool = False) -> None:
        """Start the next part: ``text`` for the line, ``done`` the units finished so far (the
        loop's count for the part in flight restarts at 0). ``resumed``: those units were done
        before this command started (they do not count towards the rate)."""
        with self._lock:
            if text is not None:
                self._text = text
            if done is not None:
                self._done = float(done)
                if resumed:
                    self._start_done = self._done
            self._partial = 0.0
            now = _clock()
            if now - self._last >= self.interval:
                self._last = now
                self._show(now)

    def note(self, line: str) -> None:
        """A line of its own (above the status line on a terminal); written even when quiet."""
        with self._lock:
            if self.mode == "tty" and self._shown:
                self.stream.write("\r\x1b[K")
            self.stream.write(line + "\n")
            if self.mode == "tty" and self._shown:
                self.stream.write(self._line(_clock()))
            self.stream.flush()

    def message(self, line: str) -> None:
        """Like :meth:`note`, but not when quiet (e.g. ``resuming``)."""
        if self.mode != "off":
            self.note(line)

    def close(self) -> None:
        """Erase the status line (the results follow on stdout)."""
        global _active
        with self._lock:
            if self.mode == "tty" and self._shown:
                self.stream.write("\r\x1b[K")
                self.stream.flush()
            self._shown = False
            self.mode = "off"
        self._stop.set()
        if self._beat is not None and self._beat is not threading.current_thread():
            self._beat.join()
        if _active is self:
            _active = None

    def __enter__(self) -> Progress:
        """Make this the display the loop reports to; on a terminal, also redraw every second
        when nothing else does (the elapsed time moves while worker processes run)."""
        global _active
        _active = self
        if self.mode == "tty" and self._beat is None:
            self._beat = threading.Thread(target=self._heartbeat, name="ftctrl-progress", daemon=True)
            self._beat.start()
        return self

    def _heartbeat(self) -> None:
        while not self._stop.wait(1.0):
            with self._lock:
                now = _clock()
                if self.mode == "tty" and now - self._last >= 1.0:
                    self._last = now
                    self._show(now)

    def __exit__(self, *exc) -> None:
        self.close()

    # --- drawing (under the lock) -------------------------------------------------------------
    def _line(self, now: float) -> str:
        done = min(self._done + self._partial, self.total)
        frac = done / self.total
        el = now - self.t0
        ran = done - self._start_done
        eta = el * (self.total - done) / ran if ran > 0 and el > 0.3 else float("nan")
        parts = [f"{self.title}: {100 * frac:3.0f}%"]
        if self._text:
            parts.append(self._text)
        if self.part is not None:
            parts.append(f"t={min(self._partial, self.part):.1f}/{self.part:g} s")
        line = " ".join(parts) + f" | {_duration(el)} elapsed, ETA {_duration(eta)}"
        if self.mode == "tty":
            width = shutil.get_terminal_size((100, 24)).columns - 1
            return "\r" + line[:width] + "\x1b[K"
        return line + "\n"

    def _show(self, now: float) -> None:
        if self.mode == "tty":
            self.stream.write(self._line(now))
            self.stream.flush()
            self._shown = True
        elif self.mode == "log" and now - self._last_log >= self.log_interval:
            self._last_log = now
            self.stream.write(self._line(now))
            self.stream.flush()


_forking: list[Progress] = []


def _before_fork() -> None:
    """No draw is half-written when a worker process is forked (``--workers``): hold the lock."""
    p = _active
    if p is not None and p.pid == os.getpid():
        p._lock.acquire()
        _forking.append(p)


def _after_fork_in_parent() -> None:
    while _forking:
        _forking.pop()._lock.release()


def _after_fork_in_child() -> None:
    while _forking:  # the child's copy: a fresh lock, and it never draws (ticker() is None there)
        p = _forking.pop()
        p._lock = threading.Lock()
        p.mode = "off"


if hasattr(os, "register_at_fork"):
    os.register_at_fork(before=_before_fork, after_in_parent=_after_fork_in_parent, after_in_child=_after_fork_in_child)
