#!/usr/bin/env bash
# HIL test: the demo's comfort halts under a bounded CPU load on every core of the host (the
# UML guest and the load share them). Every halt must end within 2 cm of the prediction or
# farther from the person - never more than 2 cm closer.
#   loaded_demo_hil_test.sh PROXBASE_EXE WITH_VCAN [LOAD_PERCENT]
set -euo pipefail
exe=$1
with_vcan=$2
load=${3:-60}
out=$(mktemp -d /tmp/proxbase_loaded_demo.XXXXXX)
cores=$(nproc)
echo "loaded demo: stress-ng --cpu $cores --cpu-load $load (every core at ${load} %)"
stress-ng --cpu "$cores" --cpu-load "$load" --timeout 900s --quiet &
stress=$!
trap 'kill $stress 2>/dev/null || true; wait $stress 2>/dev/null || true' EXIT
status=0
# The load starves the single-CPU guest: the simulated drives' TPDOs can be 100 ms late while
# the daemon enables them, which the feedback watchdog (10 periods at 100 Hz) rightly takes for
# a fault. This test is about where the halts end under load, so the freshness bound is 300 ms
# here (still inside the 1 s heartbeat timeout the rig uses); supervision has its own HIL tests.
"$with_vcan" --timeout 780 -- "$exe" demo --no-user-stops --out "$out" --json "$out/demo.json" \
  --set watchdog.feedback_max_age_periods=30 || status=$?
# The daemon's loop runs SCHED_FIFO inside the guest, as on the robot (config/robot.yaml): its
# "active" line says what was granted. Under load that is what keeps the halts where they belong.
rt=$(grep -o ', rt [^)]*' "$out/daemon.log" | head -1 | cut -c3- || true)
echo "loaded demo: daemon ${rt:-rt line missing}"
[[ $rt == "rt SCHED_FIFO"* ]] || { echo "loaded demo: the daemon's loop did not run SCHED_FIFO"; exit 1; }
py=0
python3 - "$out/demo.json" <<'PY' || py=$?
import json, sys
rows = json.load(open(sys.argv[1]))
bad = 0
for r in rows:
    err = r["halt_distance_m"] - r["predicted_comfort_distance_m"]
    ok = r["stop_reason"] == "comfort_distance" and err >= -0.02
    bad += not ok
    print(f"loaded demo: bearing {r['bearing_deg']:+6.1f} deg: {r['stop_reason']}, predicted "
          f"{r['predicted_comfort_distance_m']:.3f} m, halt {r['halt_distance_m']:.3f} m, error "
          f"{err * 100:+.1f} cm {'ok' if ok else 'CLOSER THAN ALLOWED'}")
print(f"loaded demo: {len(rows) - bad}/{len(rows)} halts within 2 cm or farther")
sys.exit(1 if bad or len(rows) == 0 else 0)
PY
# The demo's own exit code counts |error| > 2 cm as a failure; farther is allowed here.
[[ $status -eq 0 || $status -eq 1 ]] || exit $status
exit $py
