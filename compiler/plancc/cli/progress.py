"""The one progress display of the CLI: work done, on standard error.

On a terminal, a bar redrawn in place, with the rate and the time left
while the work runs. Otherwise plain lines (`plain`): "deciles", one line
at each further 10 % and at least one every `every` seconds; "timed", one
line every `every` seconds and one at the end of each phase; "final", one
line at the end. `enabled=False` (the commands' --quiet) shows nothing.

`__call__(done, total=None, phase=None)` reports progress: a total may be
given (or changed) with each call; a new `phase` (e.g. the calibration's
"coarse grid", "refining 1", ...) starts the count again, so a phase's
total never jumps. `next_run(done)` adds a further run of the same work
(verify's calibration sweep); `finish()` ends the display.
"""

from __future__ import annotations

import sys
import time


def duration_text(seconds: float) -> str:
    """'42 s', '3 min 05 s', '1 h 02 min'."""
    s = int(round(max(0.0, seconds)))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class Progress:
    WIDTH = 30

    def __init__(self, total: int = 0, stream=None, enabled: bool = True, label: str = "verify",
                 unit: str = "trials", percent: bool = False, plain: str = "deciles",
                 every: float = 5.0, clock=time.monotonic):
        self.total = max(1, total) if total else 0
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.label = label
        self.unit = unit
        self.percent = percent
        self.plain = plain
        self.every = every
        self.clock = clock
        try:
            self.tty = bool(self.stream.isatty())
        except (AttributeError, ValueError):
            self.tty = False
        self.base = 0
        self.decile = 0
        self.phase: str | None = None
        self.started = self.clock()
        self.last_line = self.started
        self.last: tuple[int, int] | None = None

    # --- what is shown ---------------------------------------------------------
    def title(self) -> str:
        return self.label if self.phase is None else f"{self.label} ({self.phase})"

    def rate_text(self, done: int, total: int) -> str:
        """', 12.3 trials/s, 40 s left' once there is a rate to tell."""
        elapsed = self.clock() - self.started
        if done <= 0 or elapsed <= 0 or done >= total:
            return ""
        rate = done / elapsed
        return f", {rate:.3g} {self.unit}/s, {duration_text((total - done) / rate)} left"

    def bar(self, done: int, total: int) -> str:
        frac = done / total if total else 1.0
        if self.percent:
            full = int(round(frac * self.WIDTH))
            return (f"{self.title()} [{'#' * full}{'.' * (self.WIDTH - full)}] {frac * 100:5.1f}%  "
                    f"{done}/{total} {self.unit}")
        k = self.WIDTH * done // total if total else self.WIDTH
        return f"{self.title()} [{'#' * k}{'.' * (self.WIDTH - k)}] {done}/{total} {self.unit}"

    def line(self, done: int, total: int) -> str:
        return f"{self.title()}: {100 * done // max(1, total)}% ({done}/{total} {self.unit}){self.rate_text(done, total)}"

    # --- reporting -------------------------------------------------------------
    def __call__(self, done_in_run: int, total: int | None = None, phase: str | None = None) -> None:
        if not self.enabled:
            return
        if phase is not None and phase != self.phase:
            if self.tty and self.last is not None and self.last[0] < self.last[1]:
                self.stream.write("\n")
            self.phase, self.base, self.decile = phase, 0, 0
            self.started = self.last_line = self.clock()
        if total is not None:
            self.total = total
        done = self.base + done_in_run
        total = self.total
        self.last = (done, total)
        now = self.clock()
        if self.tty:
            self.stream.write("\r" + self.bar(done, total) + self.rate_text(done, total) + "\x1b[K")
            if done >= total and not self.percent:
                self.stream.write("\n")
            self.stream.flush()
            return
        if self.plain == "deciles":
            d = 10 * done // max(1, total)
            if d > self.decile:
                self.decile = d
                self._plain(f"{self.title()}: {10 * d}% ({done}/{total} {self.unit})", now)
            elif now - self.last_line >= self.every:
                self._plain(self.line(done, total), now)
        elif self.plain == "timed":
            if done >= total or now - self.last_line >= self.every:
                self._plain(self.line(done, total), now)

    def _plain(self, text: str, now: float) -> None:
        self.stream.write(text + "\n")
        self.stream.flush()
        self.last_line = now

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


class ScaledProgress(Progress):
    """A Progress told its counts in one unit and showing them in another:
    `scale` of the shown per one told (a calibration's openings, shown as
    its trials)."""

    def __init__(self, scale: int, **kw):
        super().__init__(**kw)
        self.scale = int(scale)

    def __call__(self, done_in_run: int, total: int | None = None, phase: str | None = None) -> None:
        super().__call__(done_in_run * self.scale, None if total is None else total * self.scale, phase)


def calibration_progress(label: str, enabled: bool = True, trials_per_opening: int | None = None,
                         **kw) -> Progress:
    """The calibration's display per phase of the adaptive sampling: the
    trials simulated (`trials_per_opening` per opening), or the openings
    when that is not given; plain lines every few seconds when not a terminal."""
    if trials_per_opening:
        return ScaledProgress(trials_per_opening, label=label, unit="trials", plain="timed", enabled=enabled, **kw)
    return Progress(label=label, unit="openings", plain="timed", enabled=enabled, **kw)
