#!/usr/bin/env bash
# package_checks.sh PACKAGE_DIR: the robot package's files, control data, lintian's verdict
# (no errors) and systemd-analyze verify on its units, extracted into a temporary root.
# A cross build's package (arm64): PROXBASE_DEB_ARCH names its architecture (checked in the
# control data and on the executables) and PROXBASE_RUN_TARGET how to run its programs here
# (qemu-aarch64-static; tests/package/CMakeLists.txt sets both).
set -euo pipefail
dir=$1
arch=${PROXBASE_DEB_ARCH:-$(dpkg --print-architecture)}
read -r -a run_target <<<"${PROXBASE_RUN_TARGET:-}"
deb=$(ls "$dir"/proxbase_*_"$arch".deb | head -n1)
[[ -f $deb ]] || { echo "no proxbase_*.deb in $dir"; exit 1; }
echo "package: $deb ($(stat -c %s "$deb") bytes)"
fail=0
contents=$(dpkg-deb -c "$deb")
for f in ./usr/bin/proxbased ./usr/bin/proxbase ./usr/bin/proxbase-companion \
         ./usr/libexec/proxbase/proxbase-can-setup \
         ./usr/share/proxbase/models/default.pxbm ./usr/share/proxbase/data/questions.json \
         ./usr/share/proxbase/data/atl_training_domain.csv ./usr/share/proxbase/web/index.html ./usr/share/proxbase/web/ar.js \
         ./etc/proxbase/robot.yaml ./etc/proxbase/cyclonedds.xml ./etc/default/proxbase \
         ./lib/systemd/system/proxbased.service ./lib/systemd/system/proxbase-companion.service \
         ./usr/share/doc/proxbase/copyright ./usr/share/doc/proxbase/changelog.gz; do
  grep -q " $f\$" <<<"$contents" || { echo "FAIL: $f is not in the package"; fail=1; }
done
# Not on a robot: the simulator, the training tools, tests, benchmarks.
if grep -E 'proxbase-sim|proxbase-lab|proxbase_hil_sim|_test$|_bench$|socnav' <<<"$contents"; then
  echo "FAIL: the package carries the simulator, the training tools or tests"; fail=1
fi
control=$(dpkg-deb -f "$deb")
echo "$control" | sed 's/^/  /'
grep -qx "Architecture: $arch" <<<"$control" || { echo "FAIL: the package is not Architecture: $arch"; fail=1; }
for dep in libddsc0debian adduser iproute2 libsqlite3 libyaml-cpp libsystemd0; do
  grep -q "^Depends:.*$dep" <<<"$control" || { echo "FAIL: Depends lacks $dep"; fail=1; }
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
dpkg-deb -e "$deb" "$tmp/DEBIAN"
for c in /etc/proxbase/robot.yaml /etc/proxbase/cyclonedds.xml /etc/default/proxbase; do
  grep -qx "$c" "$tmp/DEBIAN/conffiles" || { echo "FAIL: $c is not a conffile"; fail=1; }
done
dpkg-deb -x "$deb" "$tmp/root"
grep -q '^  interface: can0' "$tmp/root/etc/proxbase/robot.yaml" || { echo "FAIL: the robot's config does not name can0"; fail=1; }
grep -q 'people_dir: /var/lib/proxbase/people' "$tmp/root/etc/proxbase/robot.yaml" || { echo "FAIL: no per-person models"; fail=1; }
if grep -q '<NetworkInterface name="lo"' "$tmp/root/etc/proxbase/cyclonedds.xml"; then
  echo "FAIL: the robot's DDS configuration binds loopback"; fail=1
fi
# The executables are the package architecture's.
case $arch in
  amd64) machine="x86-64" ;;
  arm64) machine="ARM aarch64" ;;
  *) machine="" ;;
esac
for exe in proxbased proxbase proxbase-companion; do
  kind=$(file -b "$tmp/root/usr/bin/$exe")
  echo "usr/bin/$exe: $kind"
  grep -q "ELF 64-bit LSB .*$machine" <<<"$kind" || { echo "FAIL: usr/bin/$exe is not a $arch ELF executable"; fail=1; }
done
# The installed configuration is valid as shipped (apart from its PKI, made by postinst).
"${run_target[@]}" "$tmp/root/usr/bin/proxbase" config check "$tmp/root/etc/proxbase/robot.yaml" \
  --set dds.security=off --set "model.path=$tmp/root/usr/share/proxbase/models/default.pxbm" \
  --set "model.people_dir=$tmp/root/etc" || { echo "FAIL: the shipped robot.yaml does not pass config check"; fail=1; }

# The robot's DDS configuration binds the interface /etc/default/proxbase names: Cyclone itself
# (ddsperf, 1 s) on this machine's first non-loopback interface that is up, if it has one.
iface=$(ip -br link 2>/dev/null | awk '$1 != "lo" && $2 == "UP" {sub(/@.*/, "", $1); print $1; exit}')
if [[ -n $iface ]] && command -v ddsperf >/dev/null; then
  trace=$tmp/dds_trace.log
  CYCLONEDDS_URI="file://$tmp/root/etc/proxbase/cyclonedds.xml,<Tracing><Verbosity>config</Verbosity><OutputFile>$trace</OutputFile></Tracing>" \
    PROXBASE_DDS_INTERFACE=$iface timeout 10 ddsperf -D 1 ping >/dev/null 2>&1 || true
  if grep -q "selected interfaces: $iface " "$trace"; then
    echo "DDS: the robot's configuration selected $iface ($(grep -o 'ownip: .*' "$trace" | head -n1))"
  else
    echo "FAIL: the robot's DDS configuration did not select $iface:"; grep -i 'interface' "$trace" | head -5; fail=1
  fi
else
  echo "DDS interface check skipped: no non-loopback interface up (or no ddsperf)"
fi

if command -v lintian >/dev/null; then
  # Errors fail; warnings and informational tags are printed for the record.
  lintian_out=$(lintian --tag-display-limit 0 "$deb" 2>&1 || true)
  echo "lintian:"; echo "${lintian_out:-  (no tags)}" | sed 's/^/  /'
  if grep -q '^E: ' <<<"$lintian_out"; then echo "FAIL: lintian reports errors"; fail=1; fi
else
  echo "lintian not installed: skipped (scripts/install_deps.sh installs it)"
fi
if command -v systemd-analyze >/dev/null; then
  # Verified against the extracted root, with this machine's own systemd units (targets, slices)
  # beside the package's so the dependencies resolve; the package's ExecStart= binaries are the
  # extracted ones.
  for f in /lib/systemd/system/*.target /lib/systemd/system/*.slice /lib/systemd/system/*.socket \
           /lib/systemd/system/*.service; do
    [[ -e $tmp/root/lib/systemd/system/$(basename "$f") ]] || cp -P "$f" "$tmp/root/lib/systemd/system/" 2>/dev/null || true
  done
  for unit in proxbased.service proxbase-companion.service; do
    if ! out=$(systemd-analyze verify --man=no --root="$tmp/root" "/lib/systemd/system/$unit" 2>&1); then
      echo "FAIL: systemd-analyze verify $unit:"; echo "$out" | sed 's/^/  /'; fail=1
    else
      echo "systemd-analyze verify $unit: ok${out:+ ($out)}"
    fi
  done
else
  echo "systemd-analyze not installed: skipped"
fi
exit $fail
