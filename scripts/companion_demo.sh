#!/usr/bin/env bash
# The companion against a robot on this host: the daemon over the in-process CAN bus with the
# simulated drives (build/tests/companion/inproc_daemon: this kernel has no CAN, and a browser in
# the UML guest takes minutes per page), the tracker, and proxbase-companion with a new PKI.
# Prints the address and a one-time pairing code; open the address in a browser (on a tablet on
# the same network with --listen 0.0.0.0) and type the code. Ctrl-C stops everything.
#   bash scripts/companion_demo.sh [--listen ADDR] [--port N]
set -euo pipefail
cd "$(dirname "$0")/.."
listen=127.0.0.1
port=8443
while (($#)); do
  case $1 in
    --listen) listen=$2; shift 2 ;;
    --port) port=$2; shift 2 ;;
    *) echo "usage: $0 [--listen ADDR] [--port N]" >&2; exit 2 ;;
  esac
done
[[ -x build/app/proxbase-companion && -x build/tests/companion/inproc_daemon ]] || bash scripts/build.sh
out=${COMPANION_DEMO_OUT:-companion_demo_out}
rm -rf "$out/pki"
mkdir -p "$out"
build/app/proxbase security init "$out/pki" >/dev/null
build/app/proxbase security add robot --pki "$out/pki" --role daemon,tracker >/dev/null
sets=(--set "dds.security.pki=$PWD/$out/pki" --set dds.domain=42)
# The daemon watches this file: "Learn from my stops" writes the person's model here.
cp models/default.pxbm "$out/person_model.pxbm"
build/tests/companion/inproc_daemon "${sets[@]}" --set dds.security.identity=robot \
  --set "model.path=$PWD/$out/person_model.pxbm" \
  --set loop.fifo_priority=0 --set loop.lock_memory=false >"$out/daemon.log" 2>&1 &
daemon=$!
trap 'kill $daemon $companion 2>/dev/null; wait 2>/dev/null' EXIT INT TERM
for _ in $(seq 100); do grep -q "inproc_daemon: active" "$out/daemon.log" && break; sleep 0.2; done
grep -q "inproc_daemon: active" "$out/daemon.log" || { cat "$out/daemon.log"; exit 1; }
build/app/proxbase-companion serve "${sets[@]}" --listen "$listen" --port "$port" \
  --state "$out/state" --store "$out/preferences.db" --model-out "$out/person_model.pxbm" &
companion=$!
sleep 2
build/app/proxbase-companion pair --state "$out/state" --url "https://$listen:$port/" --qr "$out/pair.svg"
echo "open https://$listen:$port/ (the certificate is the robot's own: accept it once)"
wait $companion
