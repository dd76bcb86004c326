"""Upload a plan to the firmware over a serial port (docs/protocol.md).

The device speaks a line console (docs/console.md); `upload` switches it to
framed binary mode. Frames are ``<len><seq><payload><crc16 hi><crc16 lo><0x7E>``
(len counts the whole frame, 5 ... 64; CRC-16/CCITT-FALSE over len, seq and
payload). The host sends one frame at a time and waits for the reply frame:
ACK (go on), NAK (corrupt or out of sequence: send again, after a sync
byte), FAIL (the upload is refused, with the firmware's error code), or
nothing (timeout: send again). The plan streams into the device's spare
slot; END makes the device check the whole plan (CRC-32, format, its own
limits) and only then commit it; QUIT returns to the console, where
`plan info` confirms the plan id.

Before any of that, `version` asks the device what it runs (firmware,
board, plan format, limits: docs/console.md); a plan it could not run is
refused here, before a byte of it is sent, with the code the device would
give (check_fits). A firmware without `version` (0.1) is not checked
here; it still refuses such a plan itself at END.

Every failure raises DeviceError (exit code 4) naming the port, except a
plan file that is not a plan, which raises the plan decoder's PlanError
(exit code 2) before the port is opened.
"""

from __future__ import annotations

import re
import struct
import time
from dataclasses import dataclass
from typing import Callable

from plancc.device.framing import (ACK, BAUD, FAIL, FRAME_SYNC, NAK, UPLOAD_TIMEOUT_S, FrameDecoder, Reply,
                                   begin_payload, data_payloads, encode_frame, error_text, parse_reply)
from plancc.errors import DeviceError


def _port_errors() -> tuple:
    """What a serial port raises when the device goes away: pyserial's
    SerialException, OSError, and on POSIX termios.error (from tcdrain or
    an ioctl on a pseudo-terminal whose other side closed), which is not an
    OSError."""
    import serial

    errs = (serial.SerialException, OSError)
    try:
        import termios

        errs += (termios.error,)
    except ImportError:
        pass
    return errs


def open_port(port: str, baud: int = BAUD, timeout: float = 0.05):
    """Open a serial port (or a pyserial URL such as loop://); DeviceError if it cannot be opened."""
    import serial  # pyserial

    try:
        return serial.serial_for_url(port, baudrate=baud, timeout=timeout, write_timeout=5)
    except (serial.SerialException, OSError, ValueError) as e:
        msg = str(e)
        if "No such file" in msg or "Errno 2" in msg:
            raise DeviceError(port, "no such serial port (is the board plugged in? "
                                    "on Linux it is usually /dev/ttyACM0 or /dev/ttyUSB0)") from None
        raise DeviceError(port, f"cannot open the serial port: {msg}") from None


class Device:
    """The line console and the upload protocol over an open serial port."""

    def __init__(self, ser, port: str, reply_timeout: float = 1.0, retries: int = 10,
                 sync_timeout: float = 2 * UPLOAD_TIMEOUT_S):
        self.ser = ser
        self.port = port
        self.reply_timeout = reply_timeout
        self.retries = retries
        self.sync_timeout = sync_timeout
        self._text = bytearray()
        self.retransmissions = 0
        self.messages: list[str] = []  # asynchronous lines ([run done ...]) seen on the way

    # -- the line console
    def _write(self, data: bytes) -> None:
        try:
            self.ser.write(data)
            self.ser.flush()
        except _port_errors() as e:
            raise DeviceError(self.port, f"cannot write to the serial port (the device went away?): {e}") from None

    def _read(self, n: int = 256) -> bytes:
        try:
            return self.ser.read(max(1, min(n, self.ser.in_waiting or 1)))
        except _port_errors() as e:
            raise DeviceError(self.port, f"cannot read from the serial port (the device went away?): {e}") from None

    def send(self, data: bytes) -> None:
        """Bytes to the device as they are (a real-time character, the slip test's key)."""
        self._write(data)

    def read_line(self, timeout: float) -> str | None:
        """One line from the console, without its end; None on timeout."""
        deadline = time.monotonic() + timeout
        while True:
            i = self._text.find(b"\n")
            if i >= 0:
                line, self._text = bytes(self._text[:i]), self._text[i + 1:]
                return line.decode("ascii", "replace").rstrip("\r")
            if time.monotonic() >= deadline:
                return None
            self._text += self._read()

    def sync(self) -> None:
        """Make sure a console is listening: an empty line must get `ok`.
        Retries for sync_timeout seconds, long enough for a device left in
        upload mode to time out, or for a board that resets when the port
        opens to boot."""
        deadline = time.monotonic() + self.sync_timeout
        try:
            self.ser.reset_input_buffer()
        except Exception:  # noqa: BLE001 - not every pyserial URL supports it
            pass
        self._text.clear()
        while time.monotonic() < deadline:
            self._write(b"\n")
            end = min(deadline, time.monotonic() + 0.5)
            while True:
                line = self.read_line(max(0.0, end - time.monotonic()))
                if line is None:
                    break
                if line == "ok":
                    # drain the replies to earlier newlines still on their way
                    # (for a short while: a running plan keeps sending messages)
                    quiet_until = time.monotonic() + 0.5
                    while time.monotonic() < quiet_until and self.read_line(0.1) is not None:
                        pass
                    return
        raise DeviceError(self.port, f"no reply from the device within {self.sync_timeout:g} s "
                                     f"(is the palmorient firmware running on this port, at {BAUD} baud?)")

    def command(self, line: str, timeout: float = 2.0) -> list[str]:
        """Send one console line; the lines of its reply before `ok`. An
        `error:` reply raises DeviceError with the firmware's code."""
        self._write(line.encode("ascii") + b"\n")
        out = []
        deadline = time.monotonic() + timeout
        while True:
            rest = deadline - time.monotonic()
            reply = self.read_line(max(0.0, rest))
            if reply is None:
                raise DeviceError(self.port, f"no reply to {line!r} within {timeout:g} s")
            if reply == "ok":
                return out
            m = re.match(r"error:(\d+)", reply)
            if m:
                raise DeviceError(self.port, f"{line!r} failed: {reply}", int(m.group(1)))
            if reply.startswith("[") and reply.endswith("]"):
                self.messages.append(reply)
                continue
            out.append(reply)

    def capabilities(self) -> "Capabilities | None":
        """What `version` says; None for a firmware without it (error:1)."""
        try:
            lines = self.command("version")
        except DeviceError as e:
            if e.code == 1:
                return None
            raise
        for line in lines:
            caps = Capabilities.parse(line)
            if caps is not None:
                return caps
        raise DeviceError(self.port, f"unexpected reply to 'version': {lines}")

    def plan_info(self) -> int | None:
        """The id of the plan on the device (`plan info`), None if it has none."""
        for line in self.command("plan info"):
            m = re.match(r"plan: id ([0-9A-Fa-f]{8})", line)
            if m:
                return int(m.group(1), 16)
            if line.strip() == "plan: none":
                return None
        raise DeviceError(self.port, "unexpected reply to 'plan info'")

    # -- the upload protocol
    def _exchange(self, decoder: FrameDecoder, seq: int, payload: bytes) -> Reply:
        frame = encode_frame(seq, payload)
        for attempt in range(self.retries + 1):
            if attempt:
                self.retransmissions += 1
                frame_out = bytes([FRAME_SYNC]) + frame  # resynchronise the device's decoder first
            else:
                frame_out = frame
            self._write(frame_out)
            deadline = time.monotonic() + self.reply_timeout
            while time.monotonic() < deadline:
                data = self._read()
                for rseq, rpayload in decoder.feed(data):
                    r = parse_reply(rseq, rpayload)
                    if r is None:
                        continue
                    if r.kind == NAK:
                        deadline = 0  # send again at once
                        break
                    if r.seq != seq:
                        continue  # a late reply to an earlier frame
                    return r
        raise DeviceError(self.port, f"no acknowledgement for frame {seq} after {self.retries + 1} tries "
                                     f"(a noisy or dead link?)")

    def upload(self, plan: bytes, progress: Callable[[int, int], None] | None = None) -> int:
        """Upload plan bytes; returns the plan id the device committed."""
        self.command("upload")
        decoder = FrameDecoder()
        seq = 0
        frames = [begin_payload(plan)] + [p for _off, p in data_payloads(plan)] + [b"E"]
        done = 0
        committed = None
        if progress:
            progress(0, len(plan))
        for payload in frames:
            r = self._exchange(decoder, seq, payload)
            seq = (seq + 1) & 0xFF
            if r.kind == FAIL:
                self._quit(decoder, seq)
                what = "refused the plan" if payload[:1] in (b"E", b"B") else "refused a frame"
                raise DeviceError(self.port, f"the device {what}: {error_text(r.code)}", r.code)
            if payload[:1] == b"D":
                done += len(payload) - 3
                if progress:
                    progress(done, len(plan))
            if payload == b"E":
                committed = r.plan_id
        self._quit(decoder, seq)
        return committed

    def _quit(self, decoder: FrameDecoder, seq: int) -> None:
        """Leave upload mode. QUIT is sent once (a retransmission could reach
        a device already back at its console); if its ACK is lost, wait for
        the device's upload timeout instead."""
        self._write(encode_frame(seq, b"Q"))
        deadline = time.monotonic() + self.reply_timeout
        while time.monotonic() < deadline:
            for rseq, rpayload in decoder.feed(self._read()):
                r = parse_reply(rseq, rpayload)
                if r is not None and r.seq == seq and r.kind == ACK:
                    return
        time.sleep(UPLOAD_TIMEOUT_S + 0.3)


@dataclass(frozen=True)
class Capabilities:
    """The device's `version` line (docs/console.md): limits in plan.bin's
    integer units (1e-4 rad, 1e-3 rad/s, 1e-3 rad/s^2), as the firmware
    holds them, so that check_fits decides exactly as the firmware does."""

    firmware: str
    board: str
    plan_version: int
    max_steps: int
    max_bytes: int
    phi_min: int
    left: tuple[int, int]
    right: tuple[int, int]
    omega_max: int
    accel_max: int
    tick_hz: int

    _LINE = re.compile(r"version (\S+) board:(\S+) plan:(\d+) steps:(\d+) bytes:(\d+) settings:\d+ "
                       r"phi_min:(-?[\d.]+) left:(-?[\d.]+)\.\.(-?[\d.]+) right:(-?[\d.]+)\.\.(-?[\d.]+) "
                       r"omega_max:([\d.]+) accel_max:([\d.]+) tick_hz:(\d+)")

    @classmethod
    def parse(cls, line: str) -> "Capabilities | None":
        m = cls._LINE.match(line)
        if not m:
            return None
        g = m.groups()

        def e4(t: str) -> int:  # exact: 4 decimals
            return round(float(t) * 1e4)

        def e3(t: str) -> int:
            return round(float(t) * 1e3)

        return cls(g[0], g[1], int(g[2]), int(g[3]), int(g[4]), e4(g[5]), (e4(g[6]), e4(g[7])),
                   (e4(g[8]), e4(g[9])), e3(g[10]), e3(g[11]), int(g[12]))


_PI_E4 = 31416    # round(pi * 1e4), as the firmware (kin.h)
_PALM_TOL = 2     # the firmware's palm range tolerance, 1e-4 rad (KIN_PALM_TOL)


def check_fits(plan: bytes, caps: Capabilities) -> tuple[int, str] | None:
    """Would the device refuse this (well-formed) plan? (code, why) with the
    firmware's error code, or None. The same checks, in the same order and
    in the same integers, as the firmware's plan_check_limits (plan.c);
    the step duration (code 44) is left to the device."""
    from plancc.formats.planfile import HEADER_SIZES

    version, step_count = plan[4], plan[6]
    if version > caps.plan_version:   # a device reads its format and every older one
        return 22, f"plan format {version}, the device reads formats up to {caps.plan_version}"
    if step_count > caps.max_steps or len(plan) > caps.max_bytes:
        return 23, f"{step_count} steps / {len(plan)} bytes, the device takes {caps.max_steps} / {caps.max_bytes}"
    load_phi, load_beta, accel = struct.unpack_from("<HhH", plan, 14)
    if accel > caps.accel_max:
        return 43, f"accel {accel / 1e3:.3f} rad/s^2 > the device's accel_max {caps.accel_max / 1e3:.3f}"

    def point(where: str, phi: int, beta: int) -> tuple[int, str] | None:
        if phi < caps.phi_min:
            return 40, f"{where}: phi {phi / 1e4:.4f} rad < the device's phi_min {caps.phi_min / 1e4:.4f}"
        for name, psi2, (lo, hi) in (("left", _PI_E4 + phi + 2 * beta, caps.left),
                                     ("right", _PI_E4 - phi + 2 * beta, caps.right)):
            if not 2 * (lo - _PALM_TOL) <= psi2 <= 2 * (hi + _PALM_TOL):
                return 41, (f"{where}: {name} palm at {psi2 / 2e4:.4f} rad, outside the device's travel "
                            f"{lo / 1e4:.4f}..{hi / 1e4:.4f}")
        return None

    bad = point("the loading pose", load_phi, load_beta)
    if bad:
        return bad
    for i in range(step_count):
        _kind, _dwell, phi, beta, omega = struct.unpack_from("<BBHhH", plan, HEADER_SIZES[version] + 8 * i)
        bad = point(f"step {i + 1}", phi, beta)
        if bad:
            return bad
        if omega > caps.omega_max:
            return 42, f"step {i + 1}: omega {omega / 1e3:.3f} rad/s > the device's omega_max {caps.omega_max / 1e3:.3f}"
    return None


def check_plan_bytes(data: bytes, source: str) -> int:
    """Validate plan.bin bytes with the compiler's decoder before sending
    them; returns the plan id. Raises PlanError for a file that is not a
    valid plan."""
    from plancc.formats import planfile

    planfile.decode_plan(data, source)
    return planfile.plan_id(data)


def flash(plan: bytes, port: str, *, source: str = "plan", baud: int = BAUD, reply_timeout: float = 1.0,
          retries: int = 10, sync_timeout: float = 2 * UPLOAD_TIMEOUT_S,
          progress: Callable[[int, int], None] | None = None, ser=None,
          prepare: Callable[["Device"], None] | None = None) -> int:
    """Upload `plan` (plan.bin bytes) to the device on `port` and confirm it.

    Returns the plan id, which the device reported on commit and again in
    `plan info`. A plan the device could not run (its `version` limits:
    check_fits) raises DeviceError with the firmware's code before any of
    it is sent. `ser` is an already open pyserial object (tests);
    `prepare(device)` runs once the console answers, before the check
    (plancc flash --rig: the rig's limits, plancc.device.limits)."""
    plan = bytes(plan)
    want = check_plan_bytes(plan, source)
    own = ser is None
    if own:
        ser = open_port(port, baud)
    try:
        dev = Device(ser, port, reply_timeout=reply_timeout, retries=retries, sync_timeout=sync_timeout)
        dev.sync()
        if prepare is not None:
            prepare(dev)
        caps = dev.capabilities()
        if caps is not None:
            misfit = check_fits(plan, caps)
            if misfit is not None:
                code, why = misfit
                raise DeviceError(port, f"the device cannot run this plan, not sent: {error_text(code)} ({why}; "
                                        f"palmorient {caps.firmware} on {caps.board})", code)
        got = dev.upload(plan, progress)
        if got != want:
            raise DeviceError(port, f"the device committed plan {got:08X}, not {want:08X}")
        confirmed = dev.plan_info()
        if confirmed != want:
            shown = "none" if confirmed is None else f"{confirmed:08X}"
            raise DeviceError(port, f"after the upload the device reports plan {shown}, not {want:08X}")
        return want
    finally:
        if own:
            try:
                ser.close()
            except Exception:  # noqa: BLE001 - a port whose device died; the real error is raised already
                pass
