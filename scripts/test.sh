#!/usr/bin/env bash
# The whole test suite, on a fresh machine: installs what the tests need
# outside Cargo when it is missing, then runs `cargo test --locked` (extra
# arguments go to cargo test). README's quick start and .ci/run call it.
#
# Needed outside Cargo:
#   cc                           the C-header and controller-loop tests (gcc)
#   avr-gcc, avr-libc, avr-nm    the AVR flash test (gcc-avr, avr-libc, binutils-avr)
# On Debian and Ubuntu they are installed with apt-get (as root, or through
# sudo); elsewhere install them yourself and run this again.
set -euo pipefail
cd "$(dirname "$0")/.."

missing=()
command -v cc >/dev/null 2>&1 || missing+=(gcc)
command -v avr-gcc >/dev/null 2>&1 || missing+=(gcc-avr avr-libc)
command -v avr-nm >/dev/null 2>&1 || missing+=(binutils-avr)
if [ ${#missing[@]} -gt 0 ]; then
  sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  if command -v apt-get >/dev/null 2>&1; then
    echo "test.sh: installing ${missing[*]}"
    "${sudo[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq "${missing[@]}"
  else
    echo "test.sh: the tests need ${missing[*]} (not found, and no apt-get to install them)" >&2
    exit 2
  fi
fi

exec cargo test --locked "$@"
