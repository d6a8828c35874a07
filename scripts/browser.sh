#!/usr/bin/env bash
# Headless Chromium for the report's browser test (tests/report.rs): prints
# the path of a Chromium binary on stdout, installing Debian's `chromium`
# package with apt-get (as root, or through sudo) where none is found.
#
#   scripts/browser.sh            the path of the browser, installing it if needed
#
# SPIDER_CHROMIUM=PATH names a browser to use instead (it must exist).
# Everything but the path goes to stderr. Exit status 2 when no browser can
# be found or installed.
set -euo pipefail

find_browser() {
  if [ -n "${SPIDER_CHROMIUM:-}" ]; then
    command -v "$SPIDER_CHROMIUM" && return 0
    echo "browser.sh: SPIDER_CHROMIUM=$SPIDER_CHROMIUM is not an executable" >&2
    exit 2
  fi
  local c
  for c in chromium chromium-browser google-chrome-stable google-chrome; do
    command -v "$c" 2>/dev/null && return 0
  done
  return 1
}

if find_browser; then
  exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
  echo "browser.sh: no Chromium found, and no apt-get to install it (install chromium, or set SPIDER_CHROMIUM)" >&2
  exit 2
fi
sudo=()
[ "$(id -u)" -eq 0 ] || sudo=(sudo)
start=$(date +%s)
echo "browser.sh: installing chromium" >&2
"${sudo[@]}" apt-get update -qq >&2
DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends chromium >&2
echo "browser.sh: installed chromium in $(($(date +%s) - start)) s" >&2
if ! find_browser; then
  echo "browser.sh: chromium was installed but is not on PATH" >&2
  exit 2
fi
