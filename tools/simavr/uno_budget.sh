#!/usr/bin/env bash
# Budget check of the Uno firmware (flash <= 28 KB, static RAM <= 1.2 KB;
# over budget exits 1, which fails the uno_budget ctest and CI):
#   uno_budget.sh palmorient-uno.elf [OBJDIR-with-.su-files]
# Prints the measured numbers next to the budgets and fails when one is over.
# The largest stack frames (-fstack-usage) are listed for information; the
# measured stack high-water mark is in tools/bench/uno_bench.sh.
#
#   uno_budget.sh --by-file
# Flash by source file: the firmware built again without -flto (with -flto
# the code of all files is merged, so the bytes have no file), each file
# compiled on its own with the size flags of tools/simavr/CMakeLists.txt,
# then the input sections the link keeps summed per object from the map.
# The total is within a few hundred bytes of the -flto image.
set -euo pipefail
if [ "${1:-}" = "--by-file" ]; then
  cd "$(dirname "$0")/../.."
  d=$(mktemp -d)
  trap 'rm -rf "$d"' EXIT
  flags=(-mmcu=atmega328p -DF_CPU=16000000UL -std=c99 -Os -ffunction-sections -fdata-sections
         -mcall-prologues -mrelax -mstrict-X -fno-move-loop-invariants -fno-gcse
         -fno-tree-dominator-opts -fno-early-inlining -fno-tree-copy-prop -Ifirmware)
  for f in boards/uno/*.c firmware/*.c; do
    avr-gcc "${flags[@]}" -c "$f" -o "$d/$(basename "$f" .c).o"
  done
  avr-gcc "${flags[@]}" -Wl,--gc-sections -Wl,-Map="$d/map" "$d"/*.o -o "$d/elf"
  read -r text data < <(avr-size -A "$d/elf" | awk '$1==".text"{t=$2} $1==".data"{d=$2} END{print t+0, d+0}')
  awk '
    function hex(s,   i, v) { s = tolower(s); sub(/^0x/, "", s); v = 0
      for (i = 1; i <= length(s); i++) v = v * 16 + index("0123456789abcdef", substr(s, i, 1)) - 1
      return v }
    function add(n, obj) { sub(/\(.*/, "", obj); sub(/.*\//, "", obj); tot[obj] += n; sum += n }
    /^Discarded input sections/ { skip = 1 } /^Memory Configuration/ { skip = 0 }
    skip { next }
    /^ \.(text|progmem|data|rodata)[^ ]*$/ { pend = 1; next }
    pend && /^ +0x[0-9a-f]+ +0x[0-9a-f]+ / { add(hex($2), $3); pend = 0; next }
    /^ \.(text|progmem|data|rodata)[^ ]* +0x[0-9a-f]+ +0x[0-9a-f]+ / { add(hex($3), $4) }
    { pend = 0 }
    END { for (o in tot) if (tot[o] > 0) printf "%6d  %s\n", tot[o], o
          printf "%6d  (vectors, start-up)\n", flash - sum > "/dev/stderr" }
  ' flash=$((text + data)) "$d/map" 2>"$d/rest" | sort -rn
  cat "$d/rest"
  echo "$((text + data))  flash without -flto (.text $text + .data $data)"
  exit 0
fi
elf=$1
[ -f "$elf" ] || { echo "uno_budget: $elf is missing (build it first)" >&2; exit 1; }
objdir=${2:-}
FLASH_BUDGET=${FLASH_BUDGET:-28672}   # 28 KB
RAM_BUDGET=${RAM_BUDGET:-1228}   # 1.2 KB
read -r text data bss noinit < <(avr-size -A "$elf" | awk '$1==".text"{t=$2} $1==".data"{d=$2} $1==".bss"{b=$2} $1==".noinit"{n=$2} END{print t+0, d+0, b+0, n+0}')
flash=$((text + data))
ram=$((data + bss + noinit))
status=0
printf 'uno_budget: flash %d bytes (.text %d + .data %d), budget %d: %s\n' "$flash" "$text" "$data" "$FLASH_BUDGET" \
  "$([ "$flash" -le "$FLASH_BUDGET" ] && echo ok || echo OVER)"
printf 'uno_budget: static RAM %d bytes (.data %d + .bss %d + .noinit %d), budget %d: %s; %d of 2048 left for the stack\n' \
  "$ram" "$data" "$bss" "$noinit" "$RAM_BUDGET" "$([ "$ram" -le "$RAM_BUDGET" ] && echo ok || echo OVER)" $((2048 - ram))
[ "$flash" -le "$FLASH_BUDGET" ] || status=1
[ "$ram" -le "$RAM_BUDGET" ] || status=1
if [ -n "$objdir" ] && ls "$objdir"/*.su >/dev/null 2>&1; then
  echo "uno_budget: largest stack frames (-fstack-usage):"
  cat "$objdir"/*.su | sort -t$'\t' -k2 -n -r | head -5 | sed 's/^/  /'
fi
exit $status
