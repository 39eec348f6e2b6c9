#!/usr/bin/env bash
# The README's test command: install deps, build, run every test (unit natively, `hil` on real
# vcan through scripts/with_vcan.sh, which says whether it ran natively or inside User-Mode Linux),
# the arm64 unit tests under qemu (scripts/test_arm64.sh: cross build into build-arm64/, ctest
# under qemu-aarch64-static, the arm64 package), then the fuzz harnesses (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh --arm64
bash scripts/build.sh
jobs=$(nproc 2>/dev/null || echo 2)
status=0
ctest --test-dir build --output-on-failure -j "$jobs" "$@" || status=$?
# ctest keeps passing tests' output to itself: show how each HIL binary reached its vcan bus.
log=build/Testing/Temporary/LastTest.log
if [[ -f $log ]]; then
  echo "HIL tests and their vcan (from $log):"
  grep -E '^(Command: .*with_vcan|with_vcan: (mode|uml run finished)|SUMMARY)' "$log" |\
    sed 's/^/  /' || echo "  (no HIL test ran)"
fi
# arm64: the RT path's unit tests, the tools and the package, cross-built and run under qemu.
bash scripts/test_arm64.sh || status=$?
# The libFuzzer harnesses (fuzz/, clang, build-fuzz/): each for FUZZ_SECONDS (default 20) on a
# copy of its seed corpus; a crash fails the test command like a failed test.
bash scripts/fuzz.sh || status=$?
exit $status
