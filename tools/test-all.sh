#!/usr/bin/env bash
# Run every test of the project (the README's test command; .ci/run calls it).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
.venv/bin/python -m pytest -q tests/compiler
