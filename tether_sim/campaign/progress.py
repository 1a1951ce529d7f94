"""The progress line of a campaign, on stderr: done, failed, runs per second, time left.

On a terminal one line is rewritten in place (at most every 0.2 s); otherwise (a log file, CI)
a line is printed every `every_s` seconds, so a long campaign's log stays short.
"""

from __future__ import annotations

import sys
import time

__all__ = ["Progress", "format_duration"]


def format_duration(seconds: float) -> str:
    if seconds != seconds or seconds == float("inf"):
        return "?"
    seconds = int(round(seconds))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h:d}:{m:02d}:{s:02d}"


class Progress:
    def __init__(self, total: int, already_done: int = 0, *, stream=None, enabled: bool = True,
                 every_s: float = 10.0, label: str = "sweep"):
        self.total, self.skipped = total, already_done
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.every_s = 0.2 if self.tty else every_s
        self.label = label
        self.done = self.failed = 0
        self.started = time.monotonic()
        self._last = 0.0

    def line(self) -> str:
        elapsed = time.monotonic() - self.started
        rate = self.done / elapsed if elapsed > 0 else 0.0
        left = self.total - self.skipped - self.done
        eta = left / rate if rate > 0 else float("nan")
        resumed = f" ({self.skipped} from before)" if self.skipped else ""
        return (f"{self.label}: {self.skipped + self.done}/{self.total} done{resumed}, "
                f"{self.failed} failed, {rate:.1f} runs/s, elapsed {format_duration(elapsed)}, "
                f"left {format_duration(eta)}")

    def update(self, rows) -> None:
        for row in rows:
            self.done += 1
            self.failed += row.get("status") != "ok"
        now = time.monotonic()
        if self.enabled and now - self._last >= self.every_s:
            self._last = now
            self._write()

    def _write(self, end: str = "") -> None:
        text = self.line()
        if self.tty:
            self.stream.write("\r\x1b[2K" + text + end)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def finish(self) -> None:
        if self.enabled:
            self._write("\n" if self.tty else "")
