"""The one progress display of the CLI: work done, on standard error.

On a terminal, a bar redrawn in place; otherwise plain lines (`plain`):
"deciles", one line at each further 10 %; "final", one line at the end;
"none", nothing. `__call__(done, total=None)` reports progress (a total
may be given, or changed, with each call); `finish()` ends the display.
"""

from __future__ import annotations

import sys


class Progress:
    WIDTH = 30

    def __init__(self, total: int = 0, stream=None, enabled: bool = True, label: str = "verify",
                 unit: str = "trials", percent: bool = False, plain: str = "deciles"):
        self.total = max(1, total) if total else 0
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.label = label
        self.unit = unit
        self.percent = percent
        self.plain = plain
        try:
            self.tty = bool(self.stream.isatty())
        except (AttributeError, ValueError):
            self.tty = False
        self.base = 0
        self.decile = 0
        self.last: tuple[int, int] | None = None

    def bar(self, done: int, total: int) -> str:
        frac = done / total if total else 1.0
        if self.percent:
            full = int(round(frac * self.WIDTH))
            return (f"{self.label} [{'#' * full}{'.' * (self.WIDTH - full)}] {frac * 100:5.1f}%  "
                    f"{done}/{total} {self.unit}")
        k = self.WIDTH * done // total if total else self.WIDTH
        return f"{self.label} [{'#' * k}{'.' * (self.WIDTH - k)}] {done}/{total} {self.unit}"

    def __call__(self, done_in_run: int, total: int | None = None) -> None:
        if not self.enabled:
            return
        if total is not None:
            self.total = total
        done = self.base + done_in_run
        total = self.total
        self.last = (done, total)
        if self.tty:
            self.stream.write("\r" + self.bar(done, total))
            if done >= total and not self.percent:
                self.stream.write("\n")
            self.stream.flush()
        elif self.plain == "deciles":
            d = 10 * done // max(1, total)
            if d > self.decile:
                self.decile = d
                self.stream.write(f"{self.label}: {10 * d}% ({done}/{total} {self.unit})\n")
                self.stream.flush()

    def next_run(self, done: int) -> None:
        """A further run of the same work: its counts add to what was done."""
        self.base += done

    def finish(self) -> None:
        if not self.enabled or self.last is None:
            return
        if self.tty and self.percent:
            self.stream.write("\n")
        elif not self.tty and self.plain == "final":
            self.stream.write(self.bar(*self.last) + "\n")
        else:
            return
        self.stream.flush()


def calibration_progress(label: str) -> Progress:
    """The calibration's display: openings simulated, on a terminal only."""
    return _Openings(label=label, unit="openings simulated", plain="none")


class _Openings(Progress):
    """`{label}: done/total openings simulated`, redrawn in place."""

    def bar(self, done: int, total: int) -> str:
        return f"{self.label}: {done}/{total} {self.unit}"
