#!/usr/bin/env bash
# Run every test of the project (the README's test command; .ci/run calls it):
#   1. the Python set-up (tools/setup.sh),
#   2. the firmware: unit tests (ctest), the AVR build check and the fuzzers
#      for a bounded time (tools/test-firmware.sh; it installs the Debian
#      toolchains it needs when run as root),
#   3. the compiler's import contract (lint-imports: its layers only import
#      downward, pyproject.toml),
#   4. pytest: the compiler tests and the end-to-end tests of the host build.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
bash tools/test-firmware.sh
.venv/bin/lint-imports
.venv/bin/python -m pytest -q tests/compiler tests/e2e
