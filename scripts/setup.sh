# Shared by ./scripts/demo and ./scripts/test: install what is missing, build.
# Sourced, not run. Covered systems: Debian 12 (bookworm) and Debian 13
# (trixie), as root or as a user with sudo; elsewhere the scripts stop and
# name the Debian packages to find.
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

# Debian packages the server and the dashboard need (./scripts/demo).
# OSMesa where the release still has it (Mesa 25.1 removed it); EGL always.
apt_build=(g++ make cmake pkg-config libeigen3-dev nlohmann-json3-dev libpng-dev libegl-dev libegl-mesa0 libsqlite3-dev libssl-dev libarchive-dev)
# What the whole test suite needs beyond that (./scripts/test): the test and
# benchmark libraries, cpp-httplib (the tests' HTTP client), libcurl
# (usv-load), and curl (tests/deploy/nginx_test.sh).
apt_test=(libgtest-dev libbenchmark-dev libcpp-httplib-dev libcurl4-openssl-dev curl)

die() {
  echo "setup: $*" >&2
  exit 1
}

as_root() {
  if [ "$(id -u)" -eq 0 ]; then
    "$@"
  elif command -v sudo >/dev/null; then
    sudo "$@"
  else
    die "installing packages needs root: run this as root, or install sudo (as root: apt-get install sudo) and add yourself to the sudo group."
  fi
}

# A package the release has (apt knows a version of it to install). Read
# whole before matching: grep -q would close the pipe early, and pipefail
# would take apt-cache's SIGPIPE for a no.
apt_has() {
  local policy
  policy=$(apt-cache policy "$1" 2>/dev/null) || return 1
  [[ $policy == *"Candidate: "[0-9]* ]]
}

installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }

apt_update_once() {
  [ -n "$apt_updated" ] && return
  as_root apt-get update -qq || die "apt-get update failed: check the network and apt's sources, then run this again."
  apt_updated=1
}

apt_updated=
install_missing() {
  command -v dpkg-query >/dev/null && command -v apt-get >/dev/null ||
    die "this is not a Debian system (no apt-get); install these Debian packages' equivalents by hand: $*"
  local missing=()
  for p in "$@"; do installed "$p" || missing+=("$p"); done
  [ ${#missing[@]} -gt 0 ] || return 0
  echo "setup: installing ${missing[*]}"
  apt_update_once
  local log
  log=$(mktemp)
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >"$log" 2>&1 || {
    tail -n 20 "$log" >&2
    die "apt-get could not install ${missing[*]}; install them by hand (apt-get install ${missing[*]}) and run this again."
  }
  rm -f "$log"
}

# The build's packages (and any more given) in one apt run, with OSMesa where
# the release has it; a build folder already configured has made that choice.
install_build_packages() {
  local want=("${apt_build[@]}" "$@")
  if [ ! -f "$repo/build/CMakeCache.txt" ] && ! installed libosmesa6-dev; then
    apt_update_once
    if apt_has libosmesa6-dev; then want+=(libosmesa6-dev); else echo "setup: this release has no OSMesa; frames use EGL"; fi
  fi
  install_missing "${want[@]}"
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
# machine's own if present, else Debian's (Node 18 on Debian 12, 20 on 13).
# The packages to install: "node" (the demo, which needs no npm) or "npm"
# (the tests).
node_packages() {
  local want=()
  command -v node >/dev/null || want+=(nodejs)
  [ "$1" = npm ] && ! command -v npm >/dev/null && want+=(npm)
  echo "${want[@]}"
}

# Debian's Chromium for the browser tests (playwright-core drives it; no
# browser is ever downloaded): the package to install, if it is missing.
chromium_package() { [ -x /usr/bin/chromium ] || echo chromium; }

# npm_install [dev]: the dashboard's npm packages from the lock file; with
# "dev" also the test tools (playwright-core, axe-core). Never a browser.
# Without npm on the machine, the runtime packages alone come straight from
# the registry, checked against the lock file (scripts/fetch-web-libs.mjs).
npm_install() {
  local web=$repo/web marker=uplot flags=(--omit=dev)
  if [ "${1:-}" = dev ]; then marker=playwright-core; flags=(); fi
  [ ! -d "$web/node_modules/$marker" ] || [ "$web/package-lock.json" -nt "$web/node_modules" ] || return 0
  command -v node >/dev/null || die "Node.js is missing: install Debian's nodejs (apt-get install nodejs) and run this again."
  [ "$(node -p 'parseInt(process.versions.node)')" -ge 18 ] ||
    die "Node.js $(node --version) is too old: the dashboard's tools need 18 or later (Debian 12's nodejs is 18)."
  if command -v npm >/dev/null; then
    (cd "$web" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error "${flags[@]}") ||
      die "npm ci failed in web/ (it needs the npm registry); the dashboard's libraries are missing."
  elif [ "${1:-}" = dev ]; then
    die "npm is missing: install Debian's npm (apt-get install npm) and run this again."
  else
    node --no-warnings "$repo/scripts/fetch-web-libs.mjs" "$web" ||
      die "the dashboard's libraries could not be fetched from the npm registry (see above)."
  fi
  touch "$web/node_modules"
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
