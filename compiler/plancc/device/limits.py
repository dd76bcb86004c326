"""The rig's limits on the device: `plancc flash --rig RIG.json` sets the
firmware's soft limits from the rig file (its `set` options phi_min,
left_min/left_max, right_min/right_max and omega_max, docs/console.md) and
saves them, so that they are typed once, in the rig file.

A plan that needs more than the rig allows is refused before the device is
touched (check_plan_against_rig: the firmware's own check, check_fits, with
the rig's limits in the firmware's units); a rig the device cannot take
(past its hard limits: error:12, or a travel its calibration cannot reach:
error:8) is refused by the device itself, and the settings it had are put
back. Every failure is a DeviceError (exit code 4) naming the port and the
rig file's key.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

from plancc.device.flash import Capabilities, Device, check_fits
from plancc.device.framing import error_text
from plancc.errors import DeviceError
from plancc.model.rig import Rig

# The firmware's outer travel ends: the palms horizontal (kin_cal_check).
_LEFT_OUTER_DEG = 180.0
_RIGHT_OUTER_DEG = 0.0


def rig_settings(rig: Rig) -> list[tuple[str, str, str]]:
    """The `set` options for a rig, in the order they are sent: (option,
    value as typed, the rig file's key). Degrees to hundredths, rad/s to
    thousandths, as the console keeps them. A travel end past horizontal
    (left above 180 deg, right below 0 deg) is set at horizontal, the
    firmware's outer end; plans never go there."""
    left = [math.degrees(a) for a in rig.left_range]
    right = [math.degrees(a) for a in rig.right_range]
    return [
        ("phi_min", f"{math.degrees(rig.phi_min):.2f}", "phi_min_rad"),
        ("left_min", f"{left[0]:.2f}", "left_palm_deg[0]"),
        ("left_max", f"{min(left[1], _LEFT_OUTER_DEG):.2f}", "left_palm_deg[1]"),
        ("right_min", f"{max(right[0], _RIGHT_OUTER_DEG):.2f}", "right_palm_deg[0]"),
        ("right_max", f"{right[1]:.2f}", "right_palm_deg[1]"),
        ("omega_max", f"{rig.omega_max:.3f}", "omega_max_rad_s"),
    ]


def rig_capabilities(rig: Rig, caps: Capabilities) -> Capabilities:
    """`caps` with the rig's limits in the firmware's integer units (what
    the device will hold once rig_settings are set)."""
    def e4_deg(text: str) -> int:
        return round(math.radians(float(text)) * 1e4)

    v = {name: value for name, value, _key in rig_settings(rig)}
    return replace(caps, phi_min=e4_deg(v["phi_min"]), left=(e4_deg(v["left_min"]), e4_deg(v["left_max"])),
                   right=(e4_deg(v["right_min"]), e4_deg(v["right_max"])),
                   omega_max=round(float(v["omega_max"]) * 1e3))


# Limits of a device with no `version` (only its plan format matters here).
_ANY_DEVICE = Capabilities("?", "?", 1, 255, 1 << 16, 0, (0, 31416), (0, 31416), 65535, 65535, 50)


def check_plan_against_rig(plan: bytes, rig: Rig, rig_source: str, port: str) -> None:
    """Refuse (DeviceError, with the firmware's code) a plan that needs
    more than the rig allows: phi below phi_min_rad, a palm outside its
    travel, a step faster than omega_max_rad_s. Before the port is opened."""
    caps = replace(rig_capabilities(rig, _ANY_DEVICE), plan_version=plan[4])
    misfit = check_fits(plan, caps)
    if misfit is not None:
        code, why = misfit
        why = why.replace("the device's", f"{rig_source}'s")
        raise DeviceError(port, f"the plan needs more than {rig_source} allows, not sent (the device is "
                                f"unchanged): {error_text(code)} ({why})", code)


_SET_LINE = re.compile(r"(\w+) (-?[\d.]+)")


def _current(dev: Device) -> dict[str, str]:
    """The device's options as `set` lists them: name -> value."""
    out = {}
    for line in dev.command("set"):
        m = _SET_LINE.match(line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def apply_rig_limits(dev: Device, rig: Rig, rig_source: str) -> list[str]:
    """Set the device's limits from the rig and save them; the `set` lines
    sent. A value the device refuses puts every option back as it was (in
    RAM; nothing was saved) and raises DeviceError naming the rig's key."""
    before = _current(dev)
    done: list[str] = []
    for name, value, key in rig_settings(rig):
        try:
            dev.command(f"set {name} {value}")
        except DeviceError as e:
            for undo in reversed(done):
                try:
                    dev.command(f"set {undo} {before[undo]}")
                except (DeviceError, KeyError):
                    pass
            if e.code == 5:
                why = "the device is busy (a motion under way: stop it or wait)"
            else:
                why = f"{rig_source}: {key}: {value} is refused by the device"
            raise DeviceError(dev.port, f"{why}: {e.problem.split(': ', 1)[-1]}; "
                                        f"its settings are as they were, nothing sent", e.code) from None
        done.append(name)
    dev.command("save")
    return [f"set {name} {value}" for name, value, _key in rig_settings(rig)]
