#!/usr/bin/env bash
# The companion against a robot on this host: the daemon over the in-process CAN bus with the
# simulated drives (build/tests/companion/inproc_daemon: this kernel has no CAN, and a browser in
# the UML guest takes minutes per page), the tracker, and proxbase-companion with a new PKI.
# Prints the address and a one-time pairing code; open the address in a browser (on a tablet on
# the same network with --listen 0.0.0.0) and type the code. Ctrl-C stops everything.
#   bash scripts/companion_demo.sh [--listen ADDR] [--port N]
# --rig: against the HIL rig on vcan instead: the real proxbased and the simulated CiA 402 drives
# on vcan0, and a simulated person who only stands and is tracked (`proxbase-sim rig
# --person-on-tablet`: you press Stop and answer), with the companion beside them. Where this
# kernel has no vcan it all runs in User-Mode Linux with a network link to this host
# (scripts/with_vcan.sh --net, root for the tap): open https://10.203.0.2:8443/ here.
set -euo pipefail
cd "$(dirname "$0")/.."
listen=127.0.0.1
listen_set=0
port=8443
mode=inproc
while (($#)); do
  case $1 in
    --listen) listen=$2; listen_set=1; shift 2 ;;
    --port) port=$2; shift 2 ;;
    --rig) mode=rig; shift ;;
    --inside-rig) mode=inside-rig; shift ;;  # (the part that runs where vcan0 is)
    *) echo "usage: $0 [--rig] [--listen ADDR] [--port N]" >&2; exit 2 ;;
  esac
done
out=${COMPANION_DEMO_OUT:-companion_demo_out}
if [[ $mode == rig ]]; then
  [[ -x build/app/proxbase-companion && -x build/app/proxbase-sim ]] || bash scripts/build.sh
  args=(--inside-rig --port "$port")
  ((listen_set)) && args+=(--listen "$listen")
  exec bash scripts/with_vcan.sh --net --timeout "${COMPANION_RIG_SECONDS:-14400}" -- \
    env COMPANION_DEMO_OUT="$out" bash scripts/companion_demo.sh "${args[@]}"
fi
if [[ $mode == inside-rig ]]; then
  ((listen_set)) || listen=${PROXBASE_GUEST_ADDR:-127.0.0.1}
  rm -rf "$out/rig"
  mkdir -p "$out/rig"
  build/app/proxbase-sim rig --person-on-tablet -v --out "$out/rig" --ready-file "$out/rig/ready" \
    >"$out/rig.log" 2>&1 &
  rig=$!
  trap 'kill $rig $companion 2>/dev/null; wait 2>/dev/null' EXIT INT TERM
  for _ in $(seq 600); do [[ -f $out/rig/ready ]] && break; kill -0 $rig 2>/dev/null || break; sleep 0.2; done
  [[ -f $out/rig/ready ]] || { echo "companion_demo: the rig did not come up:" >&2; tail -20 "$out/rig.log" >&2; exit 1; }
  grep "^rig:" "$out/rig.log"
  domain=$(awk '$1 == "domain" {print $2}' "$out/rig/ready")
  model=$(awk '$1 == "model" {print $2}' "$out/rig/ready")
  pki=$(awk '$1 == "pki" {print $2}' "$out/rig/ready")
  # "Learn from my stops" writes the daemon's model file: the rig's daemon hot-swaps it.
  build/app/proxbase-companion serve --set "dds.security.pki=$pki" --set "dds.domain=$domain" \
    --listen "$listen" --port "$port" --state "$out/state" --store "$out/preferences.db" \
    --model-out "$model" &
  companion=$!
  for _ in $(seq 100); do [[ -f $out/state/tls/cert.pem ]] && break; sleep 0.2; done
  sleep 1
  build/app/proxbase-companion pair --state "$out/state" --url "https://$listen:$port/" --qr "$out/pair.svg"
  echo "open https://$listen:$port/ (the certificate is the robot's own: accept it once); the rig's log: $out/rig.log"
  wait $companion
  exit
fi
[[ -x build/app/proxbase-companion && -x build/tests/companion/inproc_daemon ]] || bash scripts/build.sh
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
