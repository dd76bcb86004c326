"""The one progress display (plancc.cli.progress): rate and time left on a
terminal, plain lines every few seconds when standard error is a file, a
total that does not jump within a phase, and silence with --quiet."""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

from plancc.cli.main import main
from plancc.cli.progress import Progress, calibration_progress, duration_text

ROOT = Path(__file__).resolve().parents[2]


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


class Tty(io.StringIO):
    def isatty(self):
        return True


def test_duration_text():
    assert [duration_text(x) for x in (0.4, 42, 185, 3725)] == ["0 s", "42 s", "3 min 05 s", "1 h 02 min"]


def test_timed_lines_when_not_a_terminal():
    clock, out = Clock(), io.StringIO()
    p = Progress(stream=out, label="part: calibrating", unit="openings", plain="timed", every=5.0, clock=clock)
    for k in range(1, 101):
        clock.t = 0.2 * k            # 5 openings a second
        p(k, 100, "coarse grid")
    lines = out.getvalue().splitlines()
    # one line every 5 s after the first report (at 5.2, 10.2, 15.2 s) and one at the end of the phase
    assert len(lines) == 4
    assert lines[0] == "part: calibrating (coarse grid): 26% (26/100 openings), 5.2 openings/s, 14 s left"
    assert lines[-1] == "part: calibrating (coarse grid): 100% (100/100 openings)"


def test_the_calibration_shows_trials():
    clock, out = Clock(), io.StringIO()
    p = calibration_progress("part: calibrating", trials_per_opening=12, stream=out, clock=clock)
    for k in range(1, 101):
        clock.t = 0.2 * k            # 5 openings, 60 trials a second
        p(k, 100, "coarse grid")
    lines = out.getvalue().splitlines()
    assert lines[0] == "part: calibrating (coarse grid): 26% (312/1200 trials), 62.4 trials/s, 14 s left"
    assert lines[-1] == "part: calibrating (coarse grid): 100% (1200/1200 trials)"


def test_a_new_phase_counts_again_and_its_total_holds():
    clock, out = Clock(), Tty()
    p = Progress(stream=out, label="c", unit="openings", plain="timed", clock=clock)
    clock.t = 1.0
    p(5, 10, "coarse grid")
    p(10, 10, "coarse grid")
    clock.t = 2.0
    p(1, 4, "refining 1")        # the phase starts: no rate yet
    clock.t = 3.0
    p(3, 4, "refining 1")
    text = out.getvalue()
    totals = re.findall(r"\] \d+/(\d+) openings", text)
    assert totals == ["10", "10", "4", "4"]
    assert "c (refining 1) [" in text and "3/4 openings, 3 openings/s, 0 s left" in text


def test_quiet_shows_nothing():
    out = Tty()
    p = Progress(stream=out, enabled=False)
    p(3, 10, "x")
    p.finish()
    assert out.getvalue() == ""


def test_a_calibrating_compile_reports_progress_into_a_file(tmp_path, monkeypatch, capsys):
    """stderr a file (not a terminal): the calibration still says where it is."""
    monkeypatch.setenv("PLANCC_CACHE_DIR", str(tmp_path / "cache"))
    args = [str(ROOT / "parts/triangle.json"), "--all-goals", "--json", "--calib-trials", "1",
            "--calib-coarse", "30", "--calib-step", "30", "--jobs", "1"]
    assert main(args) == 0
    out, err = capsys.readouterr()
    json.loads(out)
    assert re.search(r"^triangle: calibrating \(coarse grid\): 100% \(\d+/\d+ trials\)$", err, re.M), err
    # --quiet: nothing on stderr (the table is cached now: calibrate afresh)
    assert main(args + ["--no-cache", "--quiet"]) == 0
    assert capsys.readouterr().err == ""
