#!/usr/bin/env bash
# Installs every Debian package proxbase needs to build, test and run its HIL demo.
# Idempotent: packages already present are skipped by apt. Run as root on Debian 12.
# --arm64 (or PROXBASE_ARM64=1): also the arm64 cross build's packages (install_deps_arm64.sh:
# Debian's cross compiler, qemu-user-static, every dependency as :arm64).
set -euo pipefail
arm64=${PROXBASE_ARM64:-0}
for arg in "$@"; do
  case $arg in
    --arm64) arm64=1 ;;
    *) echo "install_deps: unknown argument $arg (usage: install_deps.sh [--arm64])" >&2; exit 2 ;;
  esac
done

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev
  cyclonedds-dev cyclonedds-tools libddsc0debian
  libssl-dev openssl
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libyaml-cpp-dev
  libsqlite3-dev sqlite3
  libboost-math-dev libboost-dev libqrencode-dev
  libsystemd-dev libpagmo-dev
  dpkg-dev file lintian systemd
  chromium nodejs
  stress-ng python3
  clang libclang-rt-14-dev
  can-utils iproute2 kmod
  user-mode-linux
)

SUDO=""
[[ $(id -u) -eq 0 ]] || SUDO=sudo

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  echo "install_deps: all ${#packages[@]} packages present"
else
  echo "install_deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Debian's nodejs comes without npm (a package of its own); a NodeSource nodejs bundles it and
# conflicts with Debian's npm, so npm is installed only when no npm is there.
if ! command -v npm >/dev/null; then
  echo "install_deps: installing npm"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends npm ||
    { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends npm; }
fi

# The companion's browser test: playwright-core, axe-core and iwer from npm, pinned by the lock
# file (no browser download: the test drives Debian's /usr/bin/chromium). npm ci again whenever a
# dependency of package.json is missing from node_modules (an older checkout's node_modules).
web_test="$(cd "$(dirname "$0")/.." && pwd)/companion/web_test"
missing_module=""
for m in $(node -e 'const p=require(process.argv[1]);console.log(Object.keys({...p.dependencies,...p.devDependencies}).join(" "))' "$web_test/package.json"); do
  [[ -d $web_test/node_modules/$m ]] || missing_module=$m
done
if [[ -n $missing_module ]]; then
  echo "install_deps: npm ci in companion/web_test"
  (cd "$web_test" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund)
fi

if [[ $arm64 == 1 ]]; then
  bash "$(dirname "$0")/install_deps_arm64.sh"
fi
