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

Every failure raises DeviceError (exit code 4) naming the port, except a
plan file that is not a plan, which raises the plan decoder's PlanError
(exit code 2) before the port is opened.
"""

from __future__ import annotations

import binascii
import re
import struct
import time
import zlib
from dataclasses import dataclass
from typing import Callable

from plancc.errors import DeviceError

BAUD = 115200
FRAME_SYNC = 0x7E
FRAME_MIN = 5
FRAME_MAX = 64
DATA_MAX = 48            # plan bytes per DATA frame (firmware UP_DATA_MAX)
UPLOAD_TIMEOUT_S = 3.0   # the device leaves upload mode after this long without a valid frame

ACK, NAK, FAIL = ord("A"), ord("N"), ord("F")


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

# The firmware's error codes (firmware/errors.h); tests/e2e checks that the
# two lists agree.
FIRMWARE_ERRORS = {
    0: "ok",
    1: "unknown command",
    2: "bad argument",
    3: "line too long",
    4: "receive buffer overflow, bytes lost",
    5: "busy: stop or wait for the motion to end",
    6: "outside the soft limits",
    7: "no plan stored",
    8: "calibration would be unusable",
    9: "storage write failed",
    10: "palm pose unknown: use home",
    11: "not in hold",
    20: "plan: length outside 36..448 or not 32+8n",
    21: "plan: bad magic",
    22: "plan: unknown version",
    23: "plan: step count 0, over 52 or not matching",
    24: "plan: bad CRC",
    25: "plan: reserved bits or bytes not zero",
    26: "plan: edge count outside 3..127",
    27: "plan: state byte out of range",
    28: "plan: unknown step kind",
    29: "plan: accel or omega is 0",
    30: "plan: point outside the cone's range",
    31: "plan: step end point does not fit its kind",
    40: "plan: phi below phi_min",
    41: "plan: palm angle outside its servo range",
    42: "plan: omega above the firmware's top speed",
    43: "plan: accel above the firmware's accel_max",
    44: "plan: a step lasts longer than 30 minutes",
    50: "upload: frame out of sequence",
    51: "upload: corrupt frame",
    52: "upload: no BEGIN frame yet",
    53: "upload: data offset or length wrong",
    54: "upload: END before all bytes arrived",
    55: "upload: plan id differs from BEGIN",
    56: "upload: storage read-back differs",
    57: "upload: unknown frame type",
    58: "upload: timeout, upload abandoned",
}


def error_text(code: int) -> str:
    return f"error:{code} {FIRMWARE_ERRORS.get(code, 'unknown error')}"


# ------------------------------------------------------------------ framing

def crc16(data: bytes) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF), as the firmware's crc16_buf."""
    return binascii.crc_hqx(bytes(data), 0xFFFF)


def encode_frame(seq: int, payload: bytes) -> bytes:
    if len(payload) > FRAME_MAX - FRAME_MIN:
        raise ValueError(f"payload of {len(payload)} bytes is too long for a frame")
    body = bytes([len(payload) + FRAME_MIN, seq & 0xFF]) + bytes(payload)
    return body + struct.pack(">H", crc16(body)) + bytes([FRAME_SYNC])


class FrameDecoder:
    """The firmware's decoder (firmware/frame.c) in Python: feed bytes, get
    (seq, payload) of every valid frame; after garbage or a bad frame it
    skips to the next sync byte."""

    def __init__(self):
        self._buf = bytearray()
        self._skip = False
        self.bad = 0

    def feed(self, data: bytes) -> list[tuple[int, bytes]]:
        out = []
        for b in data:
            if self._skip:
                if b == FRAME_SYNC:
                    self._skip = False
                continue
            if not self._buf:
                if b == FRAME_SYNC:
                    continue
                if not FRAME_MIN <= b <= FRAME_MAX:
                    self._skip = True
                    self.bad += 1
                    continue
            self._buf.append(b)
            n = self._buf[0]
            if len(self._buf) < n:
                continue
            frame, self._buf = bytes(self._buf), bytearray()
            if frame[-1] != FRAME_SYNC:
                self._skip = True
                self.bad += 1
                continue
            if struct.unpack(">H", frame[-3:-1])[0] != crc16(frame[:-3]):
                self.bad += 1
                continue
            out.append((frame[1], frame[2:-3]))
        return out


@dataclass(frozen=True)
class Reply:
    kind: int      # ACK, NAK or FAIL
    seq: int
    code: int      # the firmware's error code (0 with ACK)
    plan_id: int   # with the ACK of END: the committed plan's id


def parse_reply(seq: int, payload: bytes) -> Reply | None:
    if len(payload) != 7 or payload[0] not in (ACK, NAK, FAIL):
        return None
    return Reply(payload[0], seq, payload[1], struct.unpack_from("<I", payload, 2)[0])


def begin_payload(plan: bytes) -> bytes:
    return b"B" + struct.pack("<HI", len(plan), zlib.crc32(plan[:-4]))


def data_payloads(plan: bytes):
    for off in range(0, len(plan), DATA_MAX):
        yield off, b"D" + struct.pack("<H", off) + plan[off:off + DATA_MAX]


# ------------------------------------------------------------------- device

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


def check_plan_bytes(data: bytes, source: str) -> int:
    """Validate plan.bin bytes with the compiler's decoder before sending
    them; returns the plan id. Raises PlanError for a file that is not a
    valid plan."""
    from plancc.formats import planfile

    planfile.decode_plan(data, source)
    return planfile.plan_id(data)


def flash(plan: bytes, port: str, *, source: str = "plan", baud: int = BAUD, reply_timeout: float = 1.0,
          retries: int = 10, sync_timeout: float = 2 * UPLOAD_TIMEOUT_S,
          progress: Callable[[int, int], None] | None = None, ser=None) -> int:
    """Upload `plan` (plan.bin bytes) to the device on `port` and confirm it.

    Returns the plan id, which the device reported on commit and again in
    `plan info`. `ser` is an already open pyserial object (tests)."""
    plan = bytes(plan)
    want = check_plan_bytes(plan, source)
    own = ser is None
    if own:
        ser = open_port(port, baud)
    try:
        dev = Device(ser, port, reply_timeout=reply_timeout, retries=retries, sync_timeout=sync_timeout)
        dev.sync()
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
