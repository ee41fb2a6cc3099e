"""Coalescing of rapid updates (dragging the t slider): the latest value wins, and the expensive call
(a refit that rewrites a LUT) runs at most once at a time and not more often than the UI can afford.

    live = Coalescer(apply=lambda key, value: api.set_material_t(bpy.data.materials[key], value))
    live.submit("Material", 0.31)     # from the property's update callback: only records the value
    live.submit("Material", 0.32)     # replaces 0.31 (never applied)
    delay = live.pump()               # from a timer: applies 0.32 if due; -> seconds until the next
                                      #   pump is needed, or None when nothing is pending

Pacing: after a call that took d seconds the next one waits max(min_interval, d), so while dragging
at least half of the time is left to Blender's drawing. A call that raises is recorded in
`last_error` (the value is dropped, not retried forever) and does not stop other keys.
bpy-free: the caller supplies the clock and the timer.
"""

import time
from collections import OrderedDict


class Coalescer:
    def __init__(self, apply, min_interval=0.03, clock=time.monotonic):
        self._apply = apply
        self.min_interval = float(min_interval)
        self._clock = clock
        self._pending = OrderedDict()  # key -> latest value not applied yet
        self._busy = False
        self._not_before = 0.0
        self.applied = 0  # calls made
        self.submitted = 0  # values received
        self.last_error = None
        self.last_duration = 0.0

    def submit(self, key, value):
        """Records `value` for `key` (replacing a pending one); never calls apply itself."""
        self.submitted += 1
        self._pending.pop(key, None)
        self._pending[key] = value

    def discard(self, key=None):
        """Forgets the pending value of `key` (all keys when None)."""
        if key is None:
            self._pending.clear()
        else:
            self._pending.pop(key, None)

    @property
    def pending(self):
        return dict(self._pending)

    @property
    def busy(self):
        return self._busy

    def pump(self):
        """Applies the oldest pending key's latest value if the pacing allows. Returns the delay (s)
        until the next pump should run, or None when nothing is pending. Re-entrant calls (apply
        itself triggering a submit and a pump) only record: one call is in flight at most."""
        if not self._pending:
            return None
        if self._busy:
            return self.min_interval
        now = self._clock()
        if now < self._not_before:
            return self._not_before - now
        key, value = self._pending.popitem(last=False)
        self._busy = True
        start = self._clock()
        try:
            self._apply(key, value)
            self.last_error = None
        except Exception as exc:  # noqa: BLE001 (reported by the caller through last_error)
            self.last_error = (key, value, exc)
        finally:
            self._busy = False
            self.applied += 1
            end = self._clock()
            self.last_duration = end - start
            self._not_before = end + max(self.min_interval, self.last_duration)
        if not self._pending:
            return None
        return max(self._not_before - self._clock(), 0.0)

    def flush(self):
        """Applies everything pending now, ignoring the pacing (tests, saving a file)."""
        while self._pending:
            self._not_before = 0.0
            self.pump()
