#!/usr/bin/env bash
# The README's test command: install deps, build, run every test (unit natively, `hil` on real
# vcan through scripts/with_vcan.sh, which says whether it ran natively or inside User-Mode Linux).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
jobs=$(nproc 2>/dev/null || echo 2)
ctest --test-dir build --output-on-failure -j "$jobs" "$@"
