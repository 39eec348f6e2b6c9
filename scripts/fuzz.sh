#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/, clang, ASan + UBSan) into build-fuzz/ and runs each for a
# bounded time on a temporary copy of its committed seed corpus (fuzz/corpus/<harness>/, never
# written to). Fails when any harness crashes (sanitizer finding, FUZZ_CHECK, timeout, OOM); the
# crashing inputs are kept in build-fuzz/artifacts/<harness>/. fuzz/dict/<harness>.dict, when
# present, is passed as the harness's libFuzzer dictionary.
#   FUZZ_SECONDS   seconds per harness (default 20; 0 = only run each harness once over its seeds)
#   FUZZ_HARNESSES space-separated subset to build and run (default: every fuzz/*_fuzz.cpp)
# Reproduce a crash: build-fuzz/fuzz/<harness> build-fuzz/artifacts/<harness>/crash-...
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${FUZZ_SECONDS:-20}
[[ $seconds =~ ^[0-9]+$ ]] || { echo "fuzz: FUZZ_SECONDS must be a whole number of seconds" >&2; exit 2; }
if [[ -n ${FUZZ_HARNESSES:-} ]]; then
  read -r -a harnesses <<<"$FUZZ_HARNESSES"
else
  harnesses=()
  for src in fuzz/*_fuzz.cpp; do harnesses+=("$(basename "$src" .cpp)"); done
fi
command -v clang++ >/dev/null || { echo "fuzz: clang++ missing (scripts/install_deps.sh installs it)" >&2; exit 2; }

jobs=$(nproc 2>/dev/null || echo 2)
# A separate build tree: the instrumented clang objects must never mix with build/ (gcc).
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DPROXBASE_FUZZ=ON \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
echo "fuzz: building ${harnesses[*]}"
cmake --build build-fuzz -j "$jobs" --target "${harnesses[@]}"

final_stat() { sed -n "s/^stat::$1: *//p" "$work/$h/log" | tail -1; }  # libFuzzer's -print_final_stats

work=$(mktemp -d "${TMPDIR:-/tmp}/proxbase_fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT
failed=()
rows=()
for h in "${harnesses[@]}"; do
  seeds=fuzz/corpus/$h
  [[ -d $seeds ]] || { echo "fuzz: no seed corpus $seeds" >&2; exit 2; }
  mkdir -p "$work/$h/corpus" "$work/$h/artifacts"
  cp -r "$seeds/." "$work/$h/corpus/"
  dict=()
  [[ -f fuzz/dict/$h.dict ]] && dict=(-dict="fuzz/dict/$h.dict")
  # -max_total_time=0 would mean "no limit": 0 runs each seed once instead (-runs=0).
  budget=(-max_total_time="$seconds")
  ((seconds > 0)) || budget=(-runs=0)
  echo "fuzz: $h $( ((seconds > 0)) && echo "for ${seconds}s" || echo "once") on" \
    "$(find "$seeds" -type f | wc -l) seeds"
  status=0
  # -timeout: one input running 10 s is a hang, reported like a crash. -rss_limit_mb: libFuzzer's
  # default, stated. The log is shown only when the harness fails (it is long).
  build-fuzz/fuzz/"$h" "${budget[@]}" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$work/$h/artifacts/" "${dict[@]}" "$work/$h/corpus" \
    >"$work/$h/log" 2>&1 || status=$?
  runs=$(final_stat number_of_executed_units)
  result=ok
  [[ $status == 0 ]] || result="FAILED ($status)"
  rows+=("$(printf '%-20s %10s %8s %6s %6s  %s' "$h" "${runs:-?}" \
    "$(final_stat average_exec_per_sec)" "$(final_stat new_units_added)" \
    "$(final_stat peak_rss_mb)" "$result")")
  if [[ $status != 0 ]]; then
    failed+=("$h")
    tail -n 60 "$work/$h/log" | cat -v | sed "s/^/  $h: /" >&2  # cat -v: inputs are binary
    mkdir -p build-fuzz/artifacts/"$h"
    cp -r "$work/$h/artifacts/." build-fuzz/artifacts/"$h"/
    echo "fuzz: $h crashed; inputs in build-fuzz/artifacts/$h/" >&2
  fi
done

echo
printf '%-20s %10s %8s %6s %6s  %s\n' harness executions exec/s new rss_mb result
printf '%s\n' "${rows[@]}"
if ((${#failed[@]} > 0)); then
  echo "fuzz: FAILED: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz: ${#harnesses[@]} harnesses, ${seconds}s each, no crash"
