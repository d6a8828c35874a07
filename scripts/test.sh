#!/usr/bin/env bash
# The whole test suite, on a fresh machine: installs what the tests need
# outside Cargo when it is missing, then runs `cargo test --locked` (extra
# arguments go to cargo test). README's quick start and .ci/run call it.
#
# Needed outside Cargo:
#   cc                           the C-header and controller-loop tests (gcc)
#   avr-gcc, avr-libc, avr-nm    the AVR flash test (gcc-avr, avr-libc, binutils-avr)
#   the Arduino AVR core, arduino-builder, simavr, arm-none-eabi-gcc
#                                the Arduino player test (tests/arduino.rs);
#                                scripts/arduino.sh installs them itself
#   python3 with venv, mujoco    the MuJoCo cross-check of `spider-run physics`
#                                (python3-venv from apt; mujoco from PyPI into
#                                .venv-mujoco, pinned below)
#   chromium                     the report's browser test (tests/report.rs);
#                                scripts/browser.sh installs it (not with
#                                SPIDER_BROWSER=skip, which skips that test)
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

# The MuJoCo cross-check (docs/physics.md#cross-check) runs in a virtual
# environment of its own.
MUJOCO_VERSION=4.1.0
venv=.venv-mujoco
if ! "$venv/bin/python" -c "import mujoco, sys; sys.exit(mujoco.__version__ != '$MUJOCO_VERSION')" 2>/dev/null; then
  if ! python3 -m venv --help >/dev/null 2>&1 || ! python3 -c "import ensurepip" 2>/dev/null; then
    sudo=()
    [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    if command -v apt-get >/dev/null 2>&1; then
      echo "test.sh: installing python3-venv"
      "${sudo[@]}" apt-get update -qq
      DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq python3 python3-venv
    else
      echo "test.sh: the MuJoCo cross-check needs python3 with venv" >&2
      exit 2
    fi
  fi
  echo "test.sh: installing mujoco==$MUJOCO_VERSION into $venv"
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "mujoco==$MUJOCO_VERSION"
fi

# Headless Chromium for the report's browser test (docs/report.md).
if [ "${SPIDER_BROWSER:-}" != skip ]; then
  scripts/browser.sh >/dev/null
fi

exec cargo test --locked "$@"
