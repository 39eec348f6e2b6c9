#!/usr/bin/env bash
# Configures and builds proxbase into build/ (Release-with-debug-info). -Werror when CI=true.
set -euo pipefail
cd "$(dirname "$0")/.."
werror=OFF
[[ "${CI:-}" == true ]] && werror=ON
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -G Ninja -DPROXBASE_WERROR=$werror ${PROXBASE_CMAKE_ARGS:-} >/dev/null
cmake --build build -j "$jobs"
