"""Long work in a worker thread, watched from the UI thread (the add-on's modal operators).

    job = BackgroundJob(lambda progress: atlas.fit(db, progress=progress), cancelled_types=(Cancelled,))
    job.start()
    ...                      # every UI tick:
    snap = job.poll()        # JobSnapshot(state, fraction, status, result, error, elapsed)
    job.cancel()             # the next progress() call returns False; the work raises Cancelled

The worker never touches the UI; it only calls `progress(fraction, status)`, which records both under
a lock and returns False once cancel() was asked. The UI thread reads a consistent snapshot. The
result is published only when the work returns, so a cancelled or failed job leaves no half result.
bpy-free and native-free (the caller names its cancellation exception type).

At interpreter exit (Blender quitting, a script ending) every job still running is cancelled and
waited for (up to EXIT_WAIT seconds in all): a daemon worker left inside native code while the process
tears down its C++ statics aborts the process ("terminate called without an active exception").
"""

import atexit
import threading
import time
import weakref
from dataclasses import dataclass
from typing import Any, Optional

RUNNING, FINISHED, CANCELLED, FAILED = "running", "finished", "cancelled", "failed"
EXIT_WAIT = 30.0  # seconds: a job stops at its next progress call (one thumbnail render, one sweep step)
_running = weakref.WeakSet()


@dataclass(frozen=True)
class JobSnapshot:
    state: str  # 'idle' (not started), RUNNING, FINISHED, CANCELLED or FAILED
    fraction: float  # 0..1, last value the work reported
    status: str  # last status text the work reported
    result: Any = None  # the work's return value (FINISHED only)
    error: Optional[BaseException] = None  # the exception (FAILED only)
    elapsed: float = 0.0  # seconds since start (frozen once done)

    @property
    def done(self):
        return self.state in (FINISHED, CANCELLED, FAILED)


class BackgroundJob:
    """Runs `work(progress)` once in a daemon thread.

    cancelled_types: exceptions that mean "stopped because cancel() was asked" (e.g. brdfmix's
    Cancelled); any exception raised after cancel() was asked also counts as a cancellation."""

    def __init__(self, work, cancelled_types=(), name="brdfmix job", clock=time.monotonic):
        self._work = work
        self._cancelled_types = tuple(cancelled_types)
        self._name = name
        self._clock = clock
        self._lock = threading.Lock()
        self._thread = None
        self._cancel = threading.Event()
        self._state = "idle"
        self._fraction = 0.0
        self._status = ""
        self._result = None
        self._error = None
        self._start = None
        self._end = None

    # --- worker side ------------------------------------------------------------------------
    def progress(self, fraction, status=""):
        """The callback handed to the work: records progress; False once cancel() was asked."""
        try:
            fraction = min(max(float(fraction), 0.0), 1.0)
        except (TypeError, ValueError):
            fraction = 0.0
        with self._lock:
            self._fraction = max(self._fraction, fraction)  # a bar never runs backwards
            if status:
                self._status = str(status)
        return not self._cancel.is_set()

    def _run(self):
        try:
            result = self._work(self.progress)
        except BaseException as exc:  # noqa: BLE001 (the UI thread reports it)
            cancelled = isinstance(exc, self._cancelled_types) or self._cancel.is_set()
            with self._lock:
                self._state = CANCELLED if cancelled else FAILED
                self._error = None if cancelled else exc
                self._end = self._clock()
            return
        with self._lock:
            if self._cancel.is_set():  # cancelled after the last progress call: drop the result
                self._state = CANCELLED
            else:
                self._state, self._result, self._fraction = FINISHED, result, 1.0
            self._end = self._clock()

    # --- UI side ----------------------------------------------------------------------------
    def start(self):
        with self._lock:
            if self._state != "idle":
                raise RuntimeError(f"{self._name} was already started")
            self._state = RUNNING
            self._start = self._clock()
        self._thread = threading.Thread(target=self._run, name=self._name, daemon=True)
        _running.add(self)
        self._thread.start()
        return self

    def cancel(self):
        """Asks the work to stop at its next progress call (returns at once)."""
        self._cancel.set()

    @property
    def cancel_requested(self):
        return self._cancel.is_set()

    def poll(self):
        with self._lock:
            if self._start is None:
                elapsed = 0.0
            else:
                elapsed = (self._end if self._end is not None else self._clock()) - self._start
            return JobSnapshot(self._state, self._fraction, self._status, self._result, self._error, elapsed)

    def join(self, timeout=None):
        """Waits for the worker (tests, unregister); True when it has ended."""
        if self._thread is not None:
            self._thread.join(timeout)
            return not self._thread.is_alive()
        return True


def any_running():
    """True while any job's worker thread is still alive. Blender 3.4 (Python 3.11) can crash when a script
    calls an operator that draws the window (wm.redraw_timer, screen.screenshot) while another Python
    thread runs, even one that has nothing to do with brdfmix (docs/BLENDER.md, "Python threads"):
    scripts wait for this to be False before such a call."""
    return any(job._thread is not None and job._thread.is_alive() for job in list(_running))


@atexit.register
def _stop_at_exit():
    """Cancels the jobs still running and waits for them (see the module's docstring)."""
    jobs = list(_running)
    for job in jobs:
        job.cancel()
    deadline = time.monotonic() + EXIT_WAIT
    for job in jobs:
        job.join(max(0.0, deadline - time.monotonic()))
