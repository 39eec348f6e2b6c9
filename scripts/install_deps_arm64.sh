#!/usr/bin/env bash
# The arm64 cross build's packages (scripts/install_deps.sh --arm64 runs it; idempotent, root):
# Debian's cross compiler (crossbuild-essential-arm64), qemu-user-static for the tests, and every
# library proxbase builds against as its :arm64 multiarch package. The header-only and
# architecture-independent ones (Eigen, nlohmann-json, CLI11) and the code generator (idlc, from
# cyclonedds-tools: Multi-Arch foreign) are the native packages that install_deps.sh installs.
#
# Two -dev packages are not Multi-Arch: same in Debian 12 (libyaml-cpp-dev, libpagmo-dev: their
# headers and docs are one file set per architecture), so their :arm64 package cannot sit beside
# the native one. What they add for arm64 is only under /usr/lib/aarch64-linux-gnu (the CMake
# config, the .so link, the static library, the .pc file); that part of Debian's own arm64 .deb is
# repacked as proxbase-arm64-<name> (same version, same dependencies, resolved as :arm64) and
# installed through apt, so dpkg owns every file; the headers are the native package's (checked:
# the same upstream version).
set -euo pipefail

SUDO=""
[[ $(id -u) -eq 0 ]] || SUDO=sudo
export DEBIAN_FRONTEND=noninteractive

arm64_packages=(
  crossbuild-essential-arm64 qemu-user-static
  libddsc0debian:arm64 cyclonedds-dev:arm64
  libssl-dev:arm64
  libgtest-dev:arm64 libgmock-dev:arm64 libbenchmark-dev:arm64
  libyaml-cpp0.7:arm64
  libsqlite3-dev:arm64
  libboost-math-dev:arm64 libboost-dev:arm64 libqrencode-dev:arm64
  libsystemd-dev:arm64
  libpagmo8:arm64 libtbb-dev:arm64 libboost-serialization-dev:arm64
)
# Repacked from Debian's arm64 .deb (see above): the native -dev package of the same name and
# upstream version provides the headers.
repacked=(libyaml-cpp-dev libpagmo-dev)

if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  echo "install_deps_arm64: dpkg --add-architecture arm64"
  $SUDO dpkg --add-architecture arm64
  $SUDO apt-get update -qq
fi

missing=()
for p in "${arm64_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} > 0)); then
  echo "install_deps_arm64: installing ${missing[*]}"
  if ! $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"; then
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
fi

upstream() { sed -E 's/\+b[0-9]+$//' <<<"$1"; }  # a binNMU (+bN) rebuilds the same sources

for name in "${repacked[@]}"; do
  want=$(apt-cache policy "$name:arm64" | awk '/Candidate:/ {print $2}')
  [[ -n $want && $want != "(none)" ]] || { echo "install_deps_arm64: no $name:arm64 in apt" >&2; exit 1; }
  native=$(dpkg-query -W -f='${Version}' "$name" 2>/dev/null || true)
  if [[ $(upstream "$native") != $(upstream "$want") ]]; then
    echo "install_deps_arm64: native $name is '$native', arm64 is $want: the headers would not match" >&2
    exit 1
  fi
  have=$(dpkg-query -W -f='${Version}' "proxbase-arm64-$name:arm64" 2>/dev/null || true)
  [[ $have == "$want" ]] && continue
  echo "install_deps_arm64: proxbase-arm64-$name $want (the arm64 part of Debian's $name:arm64)"
  work=$(mktemp -d)
  chmod 755 "$work"; chown _apt "$work" 2>/dev/null || true  # apt downloads as _apt
  (cd "$work" && apt-get download -qq "$name:arm64=$want")
  deb=$(ls "$work"/*.deb)
  dpkg-deb -R "$deb" "$work/root"
  # Keep /usr/lib/aarch64-linux-gnu only (headers and docs: the native package).
  find "$work/root" -mindepth 1 -maxdepth 1 ! -name DEBIAN -exec rm -rf {} +
  dpkg-deb -x "$deb" "$work/all"
  mkdir -p "$work/root/usr/lib"
  cp -a "$work/all/usr/lib/aarch64-linux-gnu" "$work/root/usr/lib/"
  rm -f "$work/root/DEBIAN/md5sums"
  depends=$(awk -F': ' '/^Depends:/ {print $2}' "$work/root/DEBIAN/control")
  cat >"$work/root/DEBIAN/control" <<EOF
Package: proxbase-arm64-$name
Version: $want
Architecture: arm64
Multi-Arch: same
Maintainer: proxbase developers <proxbase@example.invalid>
Depends: $depends
Section: libdevel
Priority: optional
Description: arm64 part of Debian's $name for proxbase's cross build
 The files of Debian's $name $want (arm64) under /usr/lib/aarch64-linux-gnu
 (CMake configuration, libraries); the headers are the native $name's.
 Made by proxbase's scripts/install_deps_arm64.sh.
EOF
  dpkg-deb --root-owner-group -b "$work/root" "$work/proxbase-arm64-$name.deb" >/dev/null
  $SUDO apt-get install -y -qq --no-install-recommends "$work/proxbase-arm64-$name.deb"
  rm -rf "$work"
done
echo "install_deps_arm64: arm64 cross packages present"
