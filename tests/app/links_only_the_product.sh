#!/usr/bin/env bash
# An executable carries only the code it is for. Usage:
#   links_only_the_product.sh EXE EXPECTED_SYMBOL FORBIDDEN_REGEX WHAT
# passes when `nm -C EXE` holds EXPECTED_SYMBOL (so the check looks at the right binary) and no
# symbol matches FORBIDDEN_REGEX (WHAT names the forbidden parts in the messages).
set -euo pipefail
exe=$1 expected=$2 forbidden=$3 what=$4
symbols=$(nm -C "$exe")
grep -qF "$expected" <<<"$symbols" || { echo "no $expected in $exe?"; exit 1; }
if found=$(grep -E "$forbidden" <<<"$symbols" | head -5) && [[ -n "$found" ]]; then
  echo "$(basename "$exe") links $what:"
  echo "$found"
  exit 1
fi
echo "$(basename "$exe"): $(wc -l <<<"$symbols") symbols, none from $what"
