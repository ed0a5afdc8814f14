# Shared by ./scripts/demo and ./scripts/test: install what is missing, build.
# Sourced, not run.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

# Debian packages the build and the tests need.
apt_packages=(g++ make cmake pkg-config libeigen3-dev libcpp-httplib-dev nlohmann-json3-dev
              libosmesa6-dev libgtest-dev libbenchmark-dev libpng-dev libcurl4-openssl-dev)

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

install_missing() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing ${missing[*]}"
    as_root apt-get update -qq
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
}

# Debian's nginx for the deploy test (tests/deploy/nginx_test.sh runs its own
# on loopback). Installed without starting the package's service: the test
# needs only the binary, and a fresh machine should not start serving port 80.
ensure_nginx() {
  [ -x /usr/sbin/nginx ] && return
  if [ -e /usr/sbin/policy-rc.d ]; then
    install_missing nginx-core
  else
    printf '#!/bin/sh\nexit 101\n' | as_root tee /usr/sbin/policy-rc.d >/dev/null
    as_root chmod +x /usr/sbin/policy-rc.d
    install_missing nginx-core || { as_root rm -f /usr/sbin/policy-rc.d; return 1; }
    as_root rm -f /usr/sbin/policy-rc.d
  fi
}

# Node.js and npm for the dashboard's libraries and the browser tests: the
# machine's own if present, else Debian's (Node 18 on Debian 12).
ensure_node() {
  if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    install_missing nodejs npm
  fi
}

# Debian's Chromium for the browser tests (playwright-core drives it; no
# browser is ever downloaded).
ensure_chromium() {
  [ -x /usr/bin/chromium ] || install_missing chromium
}

# Installs the dashboard's npm packages from the lock file (no browser download).
npm_install() {
  ensure_node
  if [ ! -d "$repo/web/node_modules" ] || [ "$repo/web/package-lock.json" -nt "$repo/web/node_modules" ]; then
    (cd "$repo/web" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
    touch "$repo/web/node_modules"
  fi
}

# build DIR [cmake args...] [-- targets...]: configure once, then build
# everything, or only the targets after --.
build() {
  local dir=$1
  shift
  local configure=() targets=()
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do configure+=("$1"); shift; done
  [ $# -gt 0 ] && shift && targets=("$@")
  if [ ! -f "$dir/CMakeCache.txt" ]; then
    cmake -S "$repo" -B "$dir" "${configure[@]}" >/dev/null
  fi
  if [ ${#targets[@]} -gt 0 ]; then
    cmake --build "$dir" -j "$(nproc)" --target "${targets[@]}"
  else
    cmake --build "$dir" -j "$(nproc)"
  fi
}
