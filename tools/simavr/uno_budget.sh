#!/usr/bin/env bash
# Budget check of the Uno firmware (issue: flash <= 16 KB, static RAM <= 1.2 KB):
#   uno_budget.sh palmorient-uno.elf [OBJDIR-with-.su-files]
# Prints the measured numbers next to the budgets and fails when one is over.
# The largest stack frames (-fstack-usage) are listed for information; the
# measured stack high-water mark is in tools/bench/uno_bench.sh.
set -euo pipefail
elf=$1
[ -f "$elf" ] || { echo "uno_budget: $elf is missing (build it first)" >&2; exit 1; }
objdir=${2:-}
FLASH_BUDGET=${FLASH_BUDGET:-16384}
RAM_BUDGET=${RAM_BUDGET:-1228}   # 1.2 KB
read -r text data bss < <(avr-size -A "$elf" | awk '$1==".text"{t=$2} $1==".data"{d=$2} $1==".bss"{b=$2} END{print t+0, d+0, b+0}')
flash=$((text + data))
ram=$((data + bss))
status=0
printf 'uno_budget: flash %d bytes (.text %d + .data %d), budget %d: %s\n' "$flash" "$text" "$data" "$FLASH_BUDGET" \
  "$([ "$flash" -le "$FLASH_BUDGET" ] && echo ok || echo OVER)"
printf 'uno_budget: static RAM %d bytes (.data %d + .bss %d), budget %d: %s; %d of 2048 left for the stack\n' \
  "$ram" "$data" "$bss" "$RAM_BUDGET" "$([ "$ram" -le "$RAM_BUDGET" ] && echo ok || echo OVER)" $((2048 - ram))
[ "$flash" -le "$FLASH_BUDGET" ] || status=1
[ "$ram" -le "$RAM_BUDGET" ] || status=1
if [ -n "$objdir" ] && ls "$objdir"/*.su >/dev/null 2>&1; then
  echo "uno_budget: largest stack frames (-fstack-usage):"
  cat "$objdir"/*.su | sort -t$'\t' -k2 -n -r | head -5 | sed 's/^/  /'
fi
exit $status
