"""The host build of the firmware (boards/host) driven from Python: build it,
run it on a pseudo-terminal (a power cycle is a restart), and a line
terminal on its console. The end-to-end tests (tests/e2e) and the demo
(tools/demo.py) use it; it needs a checkout (the CMake build in build/)."""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]   # the checkout: compiler/plancc/device/host.py
HOST = Path(os.environ.get("PALM_HOST_BINARY", ROOT / "build" / "palmorient-host"))


def build_host() -> str | None:
    """Build the host binary if it is missing; the reason when it cannot."""
    if shutil.which("cmake") is None:
        return "cmake is not installed"
    try:
        subprocess.run(["cmake", "-S", str(ROOT), "-B", str(ROOT / "build")], check=True,
                       capture_output=True, timeout=300)
        subprocess.run(["cmake", "--build", str(ROOT / "build"), "--target", "palmorient-host"],
                       check=True, capture_output=True, timeout=600)
    except (subprocess.CalledProcessError, subprocess.TimeoutExpired) as e:
        out = getattr(e, "stderr", b"") or b""
        return f"building it failed: {out.decode(errors='replace')[-400:]}"
    return None


def stop_process(proc) -> None:
    """End a device process started with pipes (terminate, then kill) and close them."""
    if proc is None:
        return
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)
    proc.stdout.close()
    proc.stderr.close()


class HostDevice:
    """One run of the host build: .port is its pty; restart() is a power cycle."""

    def __init__(self, binary: Path, folder: Path, extra=(), fast=True):
        self.binary = binary
        self.fast = fast
        self.folder = folder
        self.storage = folder / "eeprom.bin"
        self.log = folder / "servo.csv"
        self.extra = list(extra)
        self.proc = None
        self.port = None
        self.start()

    def start(self, extra=None):
        args = [str(self.binary), "--pty", "--storage", str(self.storage), "--log", str(self.log)]
        if self.fast:
            args.append("--fast")
        args += self.extra if extra is None else list(extra)
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        if not line.startswith("pty: "):
            err = self.proc.stderr.read() if self.proc.poll() is not None else ""
            raise RuntimeError(f"host build did not start: {line!r} {err}")
        self.port = line.split(" ", 1)[1].strip()

    def stop(self):
        stop_process(self.proc)
        self.proc = None

    def restart(self, extra=None):
        self.stop()
        self.start(extra)

    def wait_exit(self, timeout=10.0) -> int:
        return self.proc.wait(timeout)


class Console:
    """A terminal on the device's pty (pyserial), as a person would use it."""

    def __init__(self, port: str):
        import serial

        self.ser = serial.Serial(port, 115200, timeout=0.1)
        self.buf = b""
        self.messages: list[str] = []

    def close(self):
        self.ser.close()

    def read_line(self, timeout=5.0):
        deadline = time.monotonic() + timeout
        while b"\n" not in self.buf:
            if time.monotonic() > deadline:
                return None
            self.buf += self.ser.read(256)
        line, self.buf = self.buf.split(b"\n", 1)
        return line.decode(errors="replace").rstrip("\r")

    def send(self, text: str):
        self.ser.write(text.encode())
        self.ser.flush()

    def cmd(self, line: str, timeout=5.0) -> list[str]:
        """Send a line; every reply line up to and including ok / error:N."""
        self.send(line + "\n")
        out = []
        while True:
            r = self.read_line(timeout)
            assert r is not None, f"no reply to {line!r}; got {out}"
            if r.startswith("[") and r.endswith("]"):
                self.messages.append(r)
                continue
            out.append(r)
            if r == "ok" or r.startswith("error:"):
                return out

    def read_until(self, prefix: str, timeout=5.0) -> list[str]:
        """Every line read up to and including the first that starts with prefix."""
        out = []
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            ln = self.read_line(max(0.05, deadline - time.monotonic()))
            if ln is None:
                break
            out.append(ln)
            if ln.startswith(prefix):
                return out
        raise AssertionError(f"no line starting {prefix!r} within {timeout} s; got {out}")

    def wait_message(self, prefix: str, timeout=60.0) -> str:
        from plancc.device.framing import take_message

        r = take_message(self.messages, self.read_line, prefix, timeout, poll=0.01)
        if r is None:
            raise AssertionError(f"no {prefix!r} within {timeout} s (seen {self.messages})")
        return r

    def sync(self):
        deadline = time.monotonic() + 8
        while time.monotonic() < deadline:
            self.send("\n")
            r = self.read_line(0.5)
            while r is not None and r != "ok":
                r = self.read_line(0.5)
            if r == "ok":
                quiet_until = time.monotonic() + 0.5
                while time.monotonic() < quiet_until and self.read_line(0.2) is not None:
                    pass
                return
        raise AssertionError("the device does not answer")
