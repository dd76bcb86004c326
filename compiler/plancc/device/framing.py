"""The upload protocol's bytes (docs/protocol.md): frames
``<len><seq><payload><crc16 hi><crc16 lo><0x7E>`` (len counts the whole
frame, 5 ... 64; CRC-16/CCITT-FALSE over len, seq and payload), their
decoder, the reply frames, the BEGIN and DATA payloads of a plan, the
firmware's error and alarm codes (firmware/errors.h), and picking one
asynchronous console message ("[jog done]", ...) out of the lines read."""

from __future__ import annotations

import binascii
import struct
import time
import zlib
from dataclasses import dataclass
from typing import Callable

BAUD = 115200
FRAME_SYNC = 0x7E
FRAME_MIN = 5
FRAME_MAX = 64
DATA_MAX = 48            # plan bytes per DATA frame (firmware UP_DATA_MAX)
UPLOAD_TIMEOUT_S = 3.0   # the device leaves upload mode after this long without a valid frame

ACK, NAK, FAIL = ord("A"), ord("N"), ord("F")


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
    12: "beyond the rig's hard limits",
    13: "alarm: type unlock first",
    14: "palm not horizontal: jog it level first",
    20: "plan: length outside 36..448",
    21: "plan: bad magic",
    22: "plan: unknown version",
    23: "plan: step count 0, too many or not matching",
    24: "plan: bad CRC",
    25: "plan: reserved bits or bytes not zero",
    26: "plan: edge count outside 3..127",
    27: "plan: state byte out of range",
    28: "plan: unknown step kind",
    29: "plan: accel or omega is 0",
    30: "plan: point outside the cone's range",
    31: "plan: step end point does not fit its kind",
    32: "plan: bad model, uncertainty or certificate",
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
    57: "upload: unknown frame type",
}


# The firmware's alarms (firmware/errors.h, FW_ALARM_LIST): `[alarm:<code> ...]`
# on the console; tests/e2e checks that the two lists agree.
FIRMWARE_ALARMS = {
    0: "none",
    1: "reset while moving: the palms may be anywhere",
    2: "watchdog reset: the firmware was stuck",
    3: "brown-out reset: the supply sagged",
    4: "settings lost: the nominal table is in use",
    5: "ticks ran late: motion stopped",
}


def error_text(code: int) -> str:
    return f"error:{code} {FIRMWARE_ERRORS.get(code, 'unknown error')}"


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


def take_message(messages: list, read_line: Callable, prefix: str, timeout: float,
                 poll: float = 0.0) -> str | None:
    """The next asynchronous line ("[...]") starting with `prefix`: one seen
    on the way already (taken out of `messages`), else read with
    `read_line(seconds)` for at most `timeout` s (each read at least `poll`
    s), other asynchronous lines kept in `messages`; None when none came."""
    for i, m in enumerate(messages):
        if m.startswith(prefix):
            return messages.pop(i)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = read_line(max(poll, deadline - time.monotonic()))
        if line is None:
            break
        if line.startswith(prefix):
            return line
        if line.startswith("["):
            messages.append(line)
    return None
