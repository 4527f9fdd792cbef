#!/usr/bin/env bash
# Headless Chromium and chromedriver (Debian `chromium`, `chromium-driver`)
# for the test of the web page (tests/api/browser.rs). Idempotent and quick
# when present; `make test` runs it in the background while it lints and
# builds, `make check` before its tests. Run after scripts/setup.sh (one
# apt-get at a time).
set -euo pipefail

packages=(chromium chromium-driver)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "setup-browser: installing ${missing[*]}" >&2
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
