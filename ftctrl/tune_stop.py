"""Ctrl-C in ``ftctrl tune`` (:mod:`ftctrl.tune`): the study stops within one control step of the
episode batch in flight, keeps its trials, and says so in one line.

- The batch in flight: :func:`ftctrl.runner.run_batch_metrics` stops the threads that step the
  batch's groups at their next step when the waiting thread is interrupted (before, the
  interrupt waited for their whole episodes).
- Optuna records the interrupted trial as ``FAIL`` (a resumed study does not count it) and logs it
  with its traceback; :func:`quiet_interrupted_trials` drops those two log records, so that the
  one line of :class:`TuneInterrupted` is what a user reads.
- Where the interrupt lands: :data:`STOP` takes the signal. Inside a trial's simulations
  (:meth:`StopRequest.simulations`) it raises ``KeyboardInterrupt`` at once; elsewhere (Optuna's
  sampler or storage, whose SQLite writes an exception must not cut) it is noted, the next
  trial's simulations raise it before they start, and a trial that finishes stops the study
  (``study.stop``). A second Ctrl-C raises at once, wherever it lands.
- ``--workers N``: the terminal sends SIGINT to every process of the group; a worker process
  ignores it (:func:`worker_signals`) and takes SIGTERM, which its parent sends once on its own
  interrupt, as its interrupt. Each then records its trial in flight as failed and exits.
"""

from __future__ import annotations

import logging
import signal
from contextlib import contextmanager

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports a process stopped by Ctrl-C


class TuneInterrupted(KeyboardInterrupt):
    """The study was interrupted; the message is the line ``ftctrl tune`` prints."""


class _DropInterrupted(logging.Filter):
    """Optuna's two warnings about a trial that failed on a ``KeyboardInterrupt`` (the traceback,
    then ``failed with value None``)."""

    def __init__(self):
        super().__init__()
        self.pending = False

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info
        if exc and exc[0] is not None and issubclass(exc[0], KeyboardInterrupt):
            self.pending = True
            return False
        if self.pending and "failed with value" in record.getMessage():
            self.pending = False
            return False
        return True


@contextmanager
def quiet_interrupted_trials():
    """Within the block, Optuna does not log an interrupted trial (it still records it as failed)."""
    log = logging.getLogger("optuna.study._optimize")
    f = _DropInterrupted()
    log.addFilter(f)
    try:
        yield
    finally:
        log.removeFilter(f)


class StopRequest:
    """A process's interrupt, raised where it is safe (module docstring)."""

    def __init__(self):
        self.requested = False
        self.in_simulations = 0

    def handler(self, signum, frame):
        again = self.requested
        self.requested = True
        if self.in_simulations or again:
            raise KeyboardInterrupt

    @contextmanager
    def simulations(self):
        """A trial's simulations: an interrupt here (or one noted before) raises ``KeyboardInterrupt``."""
        if self.requested:
            raise KeyboardInterrupt
        self.in_simulations += 1
        try:
            yield
        finally:
            self.in_simulations -= 1

    def callback(self, study, trial) -> None:
        """An Optuna callback: after a trial, stop the study if an interrupt was noted."""
        if self.requested:
            study.stop()


STOP = StopRequest()


@contextmanager
def taking(signum: int):
    """Within the block, ``signum`` goes to :data:`STOP` (in the main thread only: elsewhere a no-op).
    Yields a dict whose ``"requested"`` says, after the block, whether an interrupt was noted;
    :data:`STOP` is cleared on the way out (a later evaluation in this process runs)."""
    import threading

    noted = {"requested": False}
    if threading.current_thread() is not threading.main_thread():
        yield noted
        return
    STOP.requested = False
    old = signal.signal(signum, STOP.handler)
    try:
        yield noted
    finally:
        signal.signal(signum, old)
        noted["requested"], STOP.requested = STOP.requested, False


def worker_signals() -> None:
    """In a ``--workers`` process: ignore SIGINT (the parent forwards one stop), take SIGTERM as the interrupt."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, STOP.handler)


def stop_workers(procs) -> None:
    """The parent's interrupt: SIGTERM once to each live worker, then wait for all of them."""
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join()


def interrupted_line(db, counts: dict, wrote: bool) -> str:
    """The one line printed on an interrupt: what the storage keeps and how to resume."""
    kept = f"{counts['complete']} complete and {counts['pruned']} pruned trials"
    files = "; best.yaml and the other files are written from the complete ones" if wrote else ""
    return (f"interrupted: {db} keeps {kept} (a trial cut off in flight is recorded as failed){files}; "
            "rerun the same command to resume")
