#!/usr/bin/env bash
# The personalisation commands a user runs on the robot, run against the HIL rig:
#   proxbase rig          simulated CiA 402 drives on vcan + the daemon + one simulated person
#                         on DDS, kept up in the background (the "robot");
#   proxbase radius       a ComfortRadius consumer: the general model's radius;
#   proxbase session      RS session (held out for validation), then an ATL session (training),
#                         then an RS "test" session: the robot's live predictions vs the stops;
#   proxbase personalize  fine-tunes on the stored stops and writes the daemon's model file;
#   proxbase radius       waits until ComfortRadius reports the new model version (hot swap);
#   proxbase session      the same RS test bearings again, now with the personal model;
#   sqlite3               the store, read (-readonly) while a session writes it.
# Usage: bash scripts/personalize_demo.sh [OUT_DIR]   (default personalize_out)
# Installs and builds first; runs natively where the kernel has vcan, else in User-Mode Linux.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-personalize_out}
if [[ -z "${PROXBASE_PERSONALIZE_GUEST:-}" ]]; then
  bash scripts/install_deps.sh
  bash scripts/build.sh
  export PROXBASE_PERSONALIZE_GUEST=1
  exec scripts/with_vcan.sh --timeout 2400 -- bash scripts/personalize_demo.sh "$out"
fi

bin=build/app/proxbase
person=${PROXBASE_PERSON:-alice}
rm -rf "$out"
mkdir -p "$out"
out=$(cd "$out" && pwd)
domain=$((100 + $$ % 100))
# The store lives in tmpfs while the rig runs: in UML every fsync on the host file system stalls
# the whole guest (daemon loop, drives) for up to a second. It is copied to $out at the end.
db=/dev/shm/proxbase_personalize_$$.db
rm -f "$db" "$db-wal" "$db-shm"

"${bin}-sim" rig --domain "$domain" --person 2 --population-seed 7 --out "$out/rig" \
  --ready-file "$out/rig.ready" >"$out/rig.log" 2>&1 &
rig_pid=$!
finish() {
  kill -INT "$rig_pid" 2>/dev/null && wait "$rig_pid" 2>/dev/null
  [[ -f "$db" ]] && sqlite3 "$db" ".backup '$out/preferences.db'" && rm -f "$db" "$db-wal" "$db-shm"
  echo "== rig log: $out/rig.log; store: $out/preferences.db"
}
trap finish EXIT
for _ in $(seq 900); do
  [[ -f "$out/rig.ready" ]] && break
  kill -0 "$rig_pid" 2>/dev/null || { echo "rig failed to start:"; cat "$out/rig.log"; exit 1; }
  sleep 0.2
done
[[ -f "$out/rig.ready" ]] || { echo "rig not ready after 180 s:"; cat "$out/rig.log"; exit 1; }
model_file=$(awk '/^model /{print $2}' "$out/rig.ready")
# The rig's throw-away DDS Security PKI: the tools join as their own roles in it.
pki=$(awk '/^pki /{print $2}' "$out/rig.ready")
sec=(--set "dds.security.pki=$pki")
grep -E '^rig: (serving|simulated person)' "$out/rig.log"

step() { echo; echo "== $*"; }
# Runs `proxbase session`, its output shown and kept in $out/<name>.txt.
session() {
  local name=$1; shift
  "$bin" session --person "$person" --domain "$domain" --db "$db" "${sec[@]}" "$@" | tee "$out/$name.txt"
}
session_id() { awk '/^session [0-9]+ /{print $2}' "$out/$1.txt"; }
step "ComfortRadius from the general model"
"$bin" radius --domain "$domain" "${sec[@]}" --count 1
step "session 1: RS, 6 trials (held out for validation)"
session validation --sampler rs --trials 6 --seed 11
step "session 2: ATL, 18 trials (training), sqlite3 reading the store meanwhile"
(while [[ ! -f "$out/.reader_stop" ]]; do
   sqlite3 -readonly "$db" "SELECT COUNT(*) FROM trials;" || echo "read failed"
   sleep 2
 done) >"$out/reader.txt" 2>&1 &
reader_pid=$!
session training --sampler atl --trials 18 --seed 12
touch "$out/.reader_stop"
wait "$reader_pid"
echo "sqlite3 -readonly saw these trial counts while session 2 wrote:" \
  "$(uniq "$out/reader.txt" | tr '\n' ' ')"
step "session 3: RS, 8 test trials with the general model"
session test_general --sampler rs --trials 8 --seed 99
step "the store so far (session, sampler, trials, person stops)"
sqlite3 "$db" "SELECT s.id, s.sampler, COUNT(t.id), SUM(t.stop_source = 'person')
               FROM sessions s JOIN trials t ON t.session_id = s.id GROUP BY s.id;"
step "personalize: train on the ATL session, validate on the first RS one, into the daemon's model file"
"$bin" personalize --person "$person" --db "$db" --train-sessions "$(session_id training)" \
  --validation-sessions "$(session_id validation)" \
  --out "$model_file" \
  | tee "$out/personalize.txt"
version=$(sed -n 's/.*-> .* (version \([0-9]*\))$/\1/p' "$out/personalize.txt")
step "hot swap: wait for ComfortRadius from model version $version"
"$bin" radius --domain "$domain" "${sec[@]}" --wait-version "$version" --timeout 30
step "session 4: the same 8 RS test bearings with the personal model"
session test_personal --sampler rs --trials 8 --seed 99
step "summary"
echo "general model : $(grep "the robot's model" "$out/test_general.txt")"
echo "personal model: $(grep "the robot's model" "$out/test_personal.txt")"
sqlite3 "$db" "SELECT 'model_versions', id, model_version_id, file_path FROM model_versions;"
