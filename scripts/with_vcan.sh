#!/usr/bin/env bash
# with_vcan.sh [--timeout SECONDS] [--net] [--] COMMAND [ARGS...]
#
# Runs COMMAND with real SocketCAN interfaces vcan0 and vcan1 up, and passes its output and exit
# code through. Two ways, chosen automatically and always announced on stderr:
#   native: the host kernel has vcan (modprobe vcan works, or the interfaces already exist);
#   uml:    otherwise, inside User-Mode Linux (Debian's user-mode-linux) booted on the host's root
#           filesystem as hostfs, so the project's binaries run unchanged on a real Linux CAN stack.
# Never hangs: the whole UML run (boot + command) is bounded by --timeout (default 900 s), after
# which the guest is killed and the exit code is 124. In UML the command's output is streamed as
# it runs.
# PROXBASE_VCAN_MODE=native|uml forces a way (uml is useful to test the harness itself).
# --net (UML only; needs root for the tap): the guest also gets an Ethernet link to the host,
# guest 10.203.0.2, host 10.203.0.1 (a tap, removed at the end), so that a browser on the host
# can reach a server in the guest (the companion on the rig). The command sees
# PROXBASE_GUEST_ADDR=10.203.0.2 (native: 127.0.0.1).
set -uo pipefail

timeout_s=900
net=0
while (($#)); do
  case "$1" in
    --timeout) timeout_s="$2"; shift 2 ;;
    --net) net=1; shift ;;
    --) shift; break ;;
    *) break ;;
  esac
done
(($#)) || { echo "usage: with_vcan.sh [--timeout S] [--] COMMAND [ARGS...]" >&2; exit 2; }

interfaces=(vcan0 vcan1)

native_possible() {
  [[ "${PROXBASE_VCAN_MODE:-}" == uml ]] && return 1
  if ip link show vcan0 >/dev/null 2>&1 && ip link show vcan1 >/dev/null 2>&1; then return 0; fi
  modprobe vcan >/dev/null 2>&1 || return 1
  for i in "${interfaces[@]}"; do
    ip link show "$i" >/dev/null 2>&1 || ip link add dev "$i" type vcan 2>/dev/null || return 1
    ip link set up "$i" 2>/dev/null || return 1
  done
  return 0
}

if native_possible; then
  echo "with_vcan: mode=native (host kernel has vcan: ${interfaces[*]})" >&2
  export PROXBASE_GUEST_ADDR=127.0.0.1
  exec "$@"
fi
if [[ "${PROXBASE_VCAN_MODE:-}" == native ]]; then
  echo "with_vcan: PROXBASE_VCAN_MODE=native but the host kernel has no vcan" >&2; exit 3
fi

uml=$(command -v linux.uml || true)
kver=$(ls /usr/lib/uml/modules 2>/dev/null | head -n1)
if [[ -z "$uml" || -z "$kver" ]]; then
  echo "with_vcan: host kernel has no vcan and user-mode-linux is not installed (scripts/install_deps.sh)" >&2
  exit 3
fi
mods=/usr/lib/uml/modules/$kver/kernel

work=$(mktemp -d "${TMPDIR:-/tmp}/with_vcan.XXXXXX")
chmod 755 "$work"
trap 'rm -rf "$work"' EXIT

uml_net=()
guest_net=""
if ((net)); then
  tap=pxbtap$$
  tap=${tap:0:15}
  if ! { ip tuntap add dev "$tap" mode tap && ip addr add 10.203.0.1/30 dev "$tap" && ip link set "$tap" up; } 2>"$work/tap.err"; then
    echo "with_vcan: --net: could not make the tap $tap ($(cat "$work/tap.err")); run as root" >&2
    ip link del "$tap" 2>/dev/null
    exit 3
  fi
  trap 'ip link del "$tap" 2>/dev/null; rm -rf "$work"' EXIT
  uml_net=("eth0=tuntap,$tap")
  guest_net="ip addr add 10.203.0.2/30 dev eth0 && ip link set eth0 up || echo 'with_vcan(uml): no eth0' >&2
export PROXBASE_GUEST_ADDR=10.203.0.2"
  echo "with_vcan: --net: the guest is 10.203.0.2, this host 10.203.0.1 (tap $tap)" >&2
fi

# The guest starts with an empty environment: carry the caller's over (it is the same root fs).
export -p | grep -v -E '^declare -x (BASHOPTS|BASH_VERSINFO|EUID|PPID|SHELLOPTS|UID|TERM|OLDPWD)=' >"$work/env"
printf '%q ' "$@" >"$work/cmd"

cat >"$work/init" <<INIT
#!/bin/bash
# PID 1 inside User-Mode Linux.
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev 2>/dev/null
mkdir -p /dev/pts /dev/shm
mount -t devpts devpts /dev/pts 2>/dev/null
mount -t tmpfs tmpfs /dev/shm 2>/dev/null
for m in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko; do
  insmod $mods/\$m || echo "with_vcan(uml): insmod \$m failed" >&2
done
ip link set lo up
for i in ${interfaces[*]}; do ip link add dev \$i type vcan && ip link set up \$i; done
source $work/env
$guest_net
export TMPDIR=$work/tmp
mkdir -p \$TMPDIR
cd "$PWD"
bash -c "\$(cat $work/cmd)" >$work/out 2>&1 </dev/null
echo \$? >$work/rc
sync
poweroff -f
INIT
chmod +x "$work/init"
mkdir -p "$work/umltmp"

echo "with_vcan: mode=uml (host kernel $(uname -r) has no CAN; booting User-Mode Linux $kver with ${interfaces[*]})" >&2
start=$SECONDS
# The guest writes the command's output to a host file (hostfs): stream it while the guest runs,
# so long runs (the HIL study) show their progress.
: >"$work/out"
tail -n +1 -f --pid=$$ "$work/out" &  # --pid: never outlives this script, even when killed
tail_pid=$!
TMPDIR="$work/umltmp" timeout -k 5 "$timeout_s" "$uml" mem=1G rootfstype=hostfs rootflags=/ rw \
  init="$work/init" "${uml_net[@]}" con=null con0=null,fd:1 quiet </dev/null >"$work/console" 2>&1
uml_rc=$?
sleep 1.2  # tail polls once a second at most: let it print the last lines
kill "$tail_pid" 2>/dev/null
wait "$tail_pid" 2>/dev/null
if [[ ! -f "$work/rc" ]]; then
  echo "with_vcan: UML run did not finish (rc=$uml_rc, timeout ${timeout_s}s); console tail:" >&2
  tail -n 30 "$work/console" >&2
  [[ $uml_rc -eq 124 ]] && exit 124
  exit 125
fi
rc=$(cat "$work/rc")
echo "with_vcan: uml run finished in $((SECONDS - start)) s, command exit code $rc" >&2
exit "$rc"
