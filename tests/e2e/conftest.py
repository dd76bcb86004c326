"""Fixtures for the end-to-end tests: the host build of the firmware
(build/palmorient-host, made by tools/test-firmware.sh) started on a
pseudo-terminal in fast mode, with its storage file and servo log in a
temporary folder. The host-build driver is plancc.device.host."""

from __future__ import annotations

from pathlib import Path

import pytest

from plancc.device.host import HOST, Console, HostDevice, build_host


@pytest.fixture(scope="session")
def host_binary() -> Path:
    if not HOST.exists():
        why = build_host()
        if why or not HOST.exists():
            pytest.fail(f"{HOST} is missing and could not be built ({why}); "
                        f"run 'bash tools/test-firmware.sh' first", pytrace=False)
    return HOST


@pytest.fixture
def device(host_binary, tmp_path):
    dev = HostDevice(host_binary, tmp_path)
    yield dev
    dev.stop()


@pytest.fixture
def realtime_device(host_binary, tmp_path):
    """The host build ticking in real time (for real-time characters)."""
    dev = HostDevice(host_binary, tmp_path, fast=False)
    yield dev
    dev.stop()


@pytest.fixture
def console(device):
    c = Console(device.port)
    c.sync()
    yield c
    c.close()
