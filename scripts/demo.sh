#!/usr/bin/env bash
# The README's main job: install deps, build, then run the HIL demo on real vcan (natively, or
# inside User-Mode Linux when the host kernel has no CAN). Extra arguments go to the demo.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
exec scripts/with_vcan.sh --timeout 900 -- build/app/proxbase-sim ${PROXBASE_DEMO:-demo} "$@"
