"""A progress bar on stderr for long work (the native core calls it through a callback).

On a terminal it redraws one line; otherwise it prints at most a line per 10% so logs stay short."""

import sys
import time


class ProgressBar:
    def __init__(self, label, stream=None, enabled=True, width=30):
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.width = width
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._last_decile = -1
        self._start = time.monotonic()

    def __call__(self, fraction, status=""):
        if not self.enabled:
            return True
        fraction = min(max(float(fraction), 0.0), 1.0)
        if self.tty:
            filled = int(round(fraction * self.width))
            bar = "#" * filled + "-" * (self.width - filled)
            self.stream.write(f"\r{self.label} [{bar}] {fraction * 100:5.1f}% {status[:40]:<40}")
            self.stream.flush()
        else:
            decile = int(fraction * 10)
            if decile != self._last_decile:
                self._last_decile = decile
                self.stream.write(f"{self.label}: {fraction * 100:.0f}% {status}\n")
        return True

    def close(self):
        if self.enabled and self.tty:
            self.stream.write(f"\r{self.label}: done in {time.monotonic() - self._start:.1f} s" + " " * 60 + "\n")
            self.stream.flush()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
