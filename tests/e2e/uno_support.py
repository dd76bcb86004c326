"""Helpers of tests/e2e/test_uno_simavr.py: the real AVR firmware of the
Arduino Uno board (build/palmorient-uno.elf) in simavr, through the
harness tools/simavr/uno_sim.c (build/uno_sim): its UART on a pty, every
edge of OC1A/OC1B (pins 9/10) and every transmitted byte logged with the
CPU cycle count. See docs/boards/uno.md."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
from dataclasses import dataclass
from pathlib import Path

from plancc.device.host import stop_process

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("PALM_BUILD_DIR", ROOT / "build"))
UNO_ELF = Path(os.environ.get("PALM_UNO_ELF", BUILD / "palmorient-uno.elf"))
UNO_SIM = Path(os.environ.get("PALM_UNO_SIM", BUILD / "uno_sim"))
F_CPU = 16_000_000
PIN_LEFT, PIN_RIGHT = 1, 2  # PB1 = OC1A = pin 9, PB2 = OC1B = pin 10
PIN_START, PIN_READY, PIN_FAULT = 22, 24, 25  # PD2 = D2, PD4 = D4, PD5 = D5 (the line I/O)


def build_uno() -> str | None:
    """Build the ELF and the harness when missing; the reason when it cannot.
    Uses the top-level CMake build if it includes tools/simavr, else a
    build of tools/simavr alone in build/uno-sim/."""
    if shutil.which("cmake") is None:
        return "cmake is not installed"
    if shutil.which("avr-gcc") is None:
        return "avr-gcc is not installed (gcc-avr avr-libc)"
    global UNO_ELF, UNO_SIM
    try:
        if (BUILD / "CMakeCache.txt").exists() and (BUILD / "tools" / "simavr").is_dir():
            subprocess.run(["cmake", "--build", str(BUILD), "--target", "palmorient-uno", "uno_sim"],
                           check=True, capture_output=True, timeout=600)
        else:
            own = BUILD / "uno-sim"
            subprocess.run(["cmake", "-S", str(ROOT / "tools" / "simavr"), "-B", str(own)], check=True,
                           capture_output=True, timeout=300)
            subprocess.run(["cmake", "--build", str(own), "--target", "palmorient-uno", "uno_sim"], check=True,
                           capture_output=True, timeout=600)
            UNO_ELF, UNO_SIM = own / "palmorient-uno.elf", own / "uno_sim"
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as e:
        out = getattr(e, "stderr", b"") or b""
        return f"building it failed: {out.decode(errors='replace')[-600:]}"
    return None


class UnoDevice:
    """One run of uno_sim: .port is its pty; restart() is a power cycle
    (the EEPROM image is kept in folder/eeprom.bin between runs)."""

    def __init__(self, folder: Path, speed: float = 6.0, elf: Path | None = None, sim: Path | None = None,
                 extra=()):
        self.elf = elf or UNO_ELF
        self.sim = sim or UNO_SIM
        self.extra = list(extra)
        self.folder = folder
        self.eeprom = folder / "eeprom.bin"
        self.speed = speed
        self.runs = 0
        self.proc = None
        self.port = None
        self.log = None
        self.start()

    def start(self):
        self.runs += 1
        self.log = self.folder / f"sim-{self.runs}.log"
        args = [str(self.sim), str(self.elf), "--eeprom", str(self.eeprom), "--log", str(self.log),
                "--speed", str(self.speed)] + self.extra
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        while line and not line.startswith("pty: "):  # simavr's own "Loaded ..." lines
            line = self.proc.stdout.readline()
        if not line.startswith("pty: "):
            if self.proc.poll() is None:  # do not leave it running
                self.proc.kill()
            self.proc.wait(5)
            err = self.proc.stderr.read()
            self.proc = None
            raise RuntimeError(f"uno_sim did not start: {line!r} {err}")
        self.port = line.split(" ", 1)[1].strip()

    def stop(self):
        stop_process(self.proc)
        self.proc = None

    def restart(self):
        self.stop()
        self.start()

    def external_reset(self):
        """The reset pin, as the Uno's USB bridge pulls it (DTR) when a terminal opens the port."""
        os.kill(self.proc.pid, signal.SIGUSR1)

    def stop_kicking(self):
        """The firmware's watchdog kicks (WDR) stop until the next reset: simavr's watchdog resets it."""
        os.kill(self.proc.pid, signal.SIGUSR2)

    def read_log(self) -> "SimLog":
        return SimLog.parse(self.log)


@dataclass
class Pulse:
    rise: int    # cycle of the rising edge (the frame start)
    width: float  # microseconds


class SimLog:
    """The harness log: pulses per pin, the transmitted bytes, the EEPROM
    writes, the resets and every edge, with cycles."""

    def __init__(self):
        self.pulses: dict[int, list[Pulse]] = {pin: [] for pin in (0, 1, 2, 3, PIN_START, PIN_READY, PIN_FAULT)}
        self.edges: dict[int, list[tuple[int, int]]] = {pin: [] for pin in self.pulses}
        self.tx: list[tuple[int, int]] = []
        self.eeprom_writes: list[int] = []
        self.resets: list[tuple[int, str]] = []

    @classmethod
    def parse(cls, path: Path) -> "SimLog":
        log = cls()
        high: dict[int, int | None] = {pin: None for pin in log.pulses}
        with open(path) as f:
            for ln in f:
                p = ln.split()
                if len(p) == 3 and p[0] == "r" and p[1].isdigit():
                    log.resets.append((int(p[1]), p[2]))
                    for pin in high:  # the pins drop at a reset: a pulse open at it is cut, not counted
                        high[pin] = None
                    continue
                if not all(x.isdigit() for x in p[1:]):
                    continue  # a line being written
                if len(p) == 4 and p[0] == "e":
                    c, pin, lvl = int(p[1]), int(p[2]), int(p[3])
                    log.edges.setdefault(pin, []).append((c, lvl))
                    if lvl:
                        if high.get(pin) is None:
                            high[pin] = c
                    elif high.get(pin) is not None:
                        log.pulses.setdefault(pin, []).append(Pulse(high[pin], (c - high[pin]) * 1e6 / F_CPU))
                        high[pin] = None
                elif len(p) == 3 and p[0] == "u":
                    log.tx.append((int(p[1]), int(p[2])))
                elif len(p) == 3 and p[0] == "w":
                    log.eeprom_writes.append(int(p[1]))
        return log

    def text_cycle(self, needle: bytes, nth: int = 0) -> int:
        """Cycle at which the firmware started transmitting the nth occurrence of needle."""
        data = bytes(b for _, b in self.tx)
        i = -1
        for _ in range(nth + 1):
            i = data.find(needle, i + 1)
            if i < 0:
                raise AssertionError(f"{needle!r} was never transmitted")
        return self.tx[i][0]

    def frames_after(self, pin: int, cycle: int) -> list[Pulse]:
        return [p for p in self.pulses[pin] if p.rise > cycle]
