#!/usr/bin/env bash
# Set up everything plancc and its tests need, on a fresh Debian machine or an
# already prepared one (it only installs what is missing). Creates .venv/.
set -euo pipefail
cd "$(dirname "$0")/.."

PY=${PYTHON:-python3}
if ! "$PY" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
  echo "setup: python3 >= 3.11 is needed (found: $("$PY" --version 2>&1))" >&2
  exit 1
fi

# The native trial engine (compiler/native, docs/simulation.md): a C++ compiler,
# CMake and the libraries it builds on, from Debian, installed when missing if
# run as root. Without them plancc installs all the same and runs its trials
# on pymunk.
debs=(cmake g++ libchipmunk-dev libeigen3-dev nlohmann-json3-dev pybind11-dev)
if ! "$PY" -c 'import os, sysconfig; os.stat(os.path.join(sysconfig.get_paths()["include"], "Python.h"))' 2>/dev/null; then
  debs+=(python3-dev)   # the interpreter's headers (Debian's python3)
fi
missing=()
for p in "${debs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
installed_now=0
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "setup: installing ${missing[*]} (the native trial engine)" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
    installed_now=1
  else
    echo "setup: ${missing[*]} missing: the native trial engine will not be built, plancc runs its trials on pymunk (run this as root, or install them)" >&2
  fi
fi

if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.plancc-installed
# (re)install when pyproject.toml or the engine's sources changed, or the engine's libraries just came
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ "$installed_now" = 1 ] \
   || [ -n "$(find compiler/native -newer "$stamp" -print -quit)" ]; then
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet -e '.[test]'
  touch "$stamp"
fi
.venv/bin/python -c 'from plancc.sim import engine; print("setup: trial engines:", ", ".join(engine.available_engines()))' >&2
