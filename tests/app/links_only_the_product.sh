#!/usr/bin/env bash
# proxbased carries the robot's product code only: no simulator (proxbase::hil_sim), no training
# (proxbase::proxemics::learn), no personalisation or preference store (proxbase::personalize,
# sqlite3). Usage: links_only_the_product.sh PROXBASED
set -euo pipefail
symbols=$(nm -C "$1")
grep -q 'proxbase::daemon::Daemon::configure' <<<"$symbols" || { echo "no daemon in $1?"; exit 1; }
if found=$(grep -E 'proxbase::hil_sim|proxbase::proxemics::learn|proxbase::personalize|sqlite3_' <<<"$symbols" | head -5) && [[ -n "$found" ]]; then
  echo "proxbased links code that does not belong on the robot:"
  echo "$found"
  exit 1
fi
echo "proxbased: $(wc -l <<<"$symbols") symbols, none from the simulator, training or the preference store"
