#!/usr/bin/env bash
# Build and test the firmware (docs/firmware.md, "Tests"):
#   1. configure + build with CMake into build/ (unit tests and the host board
#      build/palmorient-host, with AddressSanitizer and UBSan),
#   2. run the Unity unit tests with ctest (plus the avr-gcc build check and
#      the Uno's flash and RAM budgets), and print the Uno's sizes,
#   3. build the libFuzzer targets with clang into build/fuzz/ and run each for
#      FUZZ_SECONDS (default 20; 0 skips them).
# On a fresh Debian machine, run as root, it installs what is missing with
# apt-get (no prompt). Other variables: PALM_SANITIZE=OFF for a plain build.
set -euo pipefail
cd "$(dirname "$0")/.."

FUZZ_SECONDS=${FUZZ_SECONDS:-20}
PALM_SANITIZE=${PALM_SANITIZE:-ON}

# ---- packages ----------------------------------------------------------------
missing=()
have() { command -v "$1" >/dev/null 2>&1; }
have cmake || missing+=(cmake)
have ninja || missing+=(ninja-build)
have gcc || missing+=(gcc)
have make || missing+=(make)
have avr-gcc || missing+=(gcc-avr avr-libc binutils-avr)
# the simavr harness of the Uno board (tools/simavr, tests/e2e/test_uno_simavr.py)
have pkg-config || missing+=(pkg-config)
{ have pkg-config && pkg-config --exists simavr; } || missing+=(simavr libsimavr-dev libelf-dev)
if [ "$FUZZ_SECONDS" != 0 ]; then
  have clang || missing+=(clang)
fi
fuzzer_runtime_ok() {
  have clang || return 1
  local d
  d=$(mktemp -d)
  printf 'int LLVMFuzzerTestOneInput(const unsigned char *d, unsigned long n){(void)d;(void)n;return 0;}\n' > "$d/t.c"
  clang -fsanitize=fuzzer,address,undefined "$d/t.c" -o "$d/t" >/dev/null 2>&1
  local rc=$?
  rm -rf "$d"
  return $rc
}
apt_updated=
install_missing() {
  [ ${#missing[@]} -gt 0 ] || return 0
  if [ "$(id -u)" = 0 ] && have apt-get; then
    echo "test-firmware: installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    [ -n "$apt_updated" ] || { apt-get update -qq; apt_updated=1; }
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    missing=()
  else
    echo "test-firmware: missing packages: ${missing[*]} (run as root to install them with apt-get)" >&2
    exit 1
  fi
}
install_missing
# clang's fuzzer runtime is a package of its own (libclang-rt-N-dev): it can
# only be chosen once clang is there, so it is checked after the first install.
if [ "$FUZZ_SECONDS" != 0 ] && have clang && ! fuzzer_runtime_ok; then
  v=$(clang --version | sed -n 's/.*clang version \([0-9]*\).*/\1/p' | head -1)
  missing+=("libclang-rt-${v:-14}-dev")
  install_missing
fi
if [ "$FUZZ_SECONDS" != 0 ] && ! fuzzer_runtime_ok; then
  echo "test-firmware: clang cannot link -fsanitize=fuzzer,address,undefined (libclang-rt dev package?)" >&2
  exit 1
fi

gen=()
have ninja && gen=(-G Ninja)

# ---- unit tests and the host board ---------------------------------------------
if [ -f build/CMakeCache.txt ] && ! grep -q "PALM_SANITIZE:BOOL=$PALM_SANITIZE" build/CMakeCache.txt; then
  rm -rf build/CMakeCache.txt build/CMakeFiles
fi
mkdir -p build
run_logged() { # run a command into a log; show the log only when it fails
  local log=$1; shift
  if ! "$@" >"$log" 2>&1; then cat "$log" >&2; echo "test-firmware: failed: $*" >&2; exit 1; fi
}
# The Uno's budgets (flash <= 28 KB, static RAM <= 1.2 KB) are a ctest
# (uno_budget); the numbers are printed again after ctest (docs/boards/uno.md).
run_logged build/configure.log cmake -S . -B build "${gen[@]}" -DPALM_SANITIZE="$PALM_SANITIZE" \
  -DPALM_UNO_BUDGET_TEST=ON
grep -E "^-- (Unity|avr-gcc)" build/configure.log || true
run_logged build/build.log cmake --build build -j "$(nproc)"
echo "test-firmware: built build/palmorient-host and the unit tests (sanitizers: $PALM_SANITIZE)"
(cd build && ctest --output-on-failure)
if [ -f build/palmorient-uno.elf ]; then
  bash tools/simavr/uno_budget.sh build/palmorient-uno.elf
fi

# ---- fuzzers -------------------------------------------------------------------
if [ "$FUZZ_SECONDS" != 0 ]; then
  mkdir -p build/fuzz
  run_logged build/fuzz/configure.log env CC=clang cmake -S . -B build/fuzz "${gen[@]}" -DPALM_FUZZ=ON
  run_logged build/fuzz/build.log cmake --build build/fuzz -j "$(nproc)" --target fuzz_plan fuzz_console fuzz_frame
  for t in plan console frame; do
    corpus=build/fuzz/corpus_$t
    mkdir -p "$corpus" build/fuzz/crashes
    log=build/fuzz/fuzz_$t.log
    if ! build/fuzz/fuzz_$t -max_total_time="$FUZZ_SECONDS" -timeout=10 -rss_limit_mb=2048 \
         -artifact_prefix=build/fuzz/crashes/$t- -print_final_stats=1 \
         "$corpus" tests/firmware/fuzz/corpus/$t >"$log" 2>&1; then
      tail -40 "$log" >&2
      echo "test-firmware: fuzz_$t found a failure (input in build/fuzz/crashes/)" >&2
      exit 1
    fi
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1)
    echo "fuzz_$t: ${runs:-?} inputs in ${FUZZ_SECONDS} s, $cov, no failure"
  done
fi
echo "test-firmware: all firmware tests passed"
