#!/usr/bin/env bash
# The Arduino Uno player of the compact tables (examples/arduino/spider_player),
# built with the real Arduino AVR core and run in simavr.
#
#   scripts/arduino.sh TABLES_DIR UART_OUT
#
# TABLES_DIR is a folder written by `spider-gait export --format keys-h,...
# --out TABLES_DIR` (NAME.keys.h, transitions/A-to-B.keys.h, spider_keys.h).
# Steps:
#   (a) builds the sketch for arduino:avr:uno (arduino-builder, -Wall
#       -Wextra); any warning from the sketch's own files or the table
#       headers fails;
#   (b) avr-size: flash at most 32256 bytes, static SRAM (data + bss) at
#       most 1536 bytes (512 of the 2048 left for the stack);
#   (c) builds the simulation firmware (-DSPIDER_SIM) for the ATmega328P and
#       runs it in simavr (examples/arduino/sim/uart_dump.c, which also
#       plays the PCA9685): its UART output goes to UART_OUT;
#   (d) compiles the player core (spider_player.c, spider_tables.c and the
#       decoder header) for a Cortex-M4 with arm-none-eabi-gcc -Werror.
# Build products go to target/arduino/ (SPIDER_ARDUINO_WORK overrides).
#
# Installs what is missing with apt-get (as root, or through sudo):
#   arduino-builder arduino-ctags arduino-core-avr gcc-avr avr-libc
#   binutils-avr libsimavr-dev gcc gcc-arm-none-eabi libnewlib-arm-none-eabi
set -euo pipefail

if [ $# -ne 2 ]; then
  echo "usage: scripts/arduino.sh TABLES_DIR UART_OUT" >&2
  exit 2
fi
root=$(cd "$(dirname "$0")/.." && pwd)
tables=$(cd "$1" && pwd)
out=$2
work=${SPIDER_ARDUINO_WORK:-$root/target/arduino}
sketch_src=$root/examples/arduino/spider_player
harness_src=$root/examples/arduino/sim/uart_dump.c
start=$(date +%s)

# ---------------------------------------------------------------- packages
missing=()
command -v arduino-builder >/dev/null 2>&1 || missing+=(arduino-builder)
command -v arduino-ctags >/dev/null 2>&1 || missing+=(arduino-ctags)
[ -f /usr/share/arduino/hardware/arduino/avr/platform.txt ] || missing+=(arduino-core-avr)
command -v avr-gcc >/dev/null 2>&1 || missing+=(gcc-avr)
[ -f /usr/lib/avr/include/avr/io.h ] || missing+=(avr-libc)
command -v avr-size >/dev/null 2>&1 || missing+=(binutils-avr)
[ -f /usr/include/simavr/sim_avr.h ] || missing+=(libsimavr-dev)
command -v cc >/dev/null 2>&1 || missing+=(gcc)
command -v arm-none-eabi-gcc >/dev/null 2>&1 || missing+=(gcc-arm-none-eabi)
[ -f /usr/lib/arm-none-eabi/include/stdint.h ] || missing+=(libnewlib-arm-none-eabi)
if [ ${#missing[@]} -gt 0 ]; then
  sudo=()
  [ "$(id -u)" -eq 0 ] || sudo=(sudo)
  if ! command -v apt-get >/dev/null 2>&1; then
    echo "arduino.sh: needs ${missing[*]} (not found, and no apt-get to install them)" >&2
    exit 2
  fi
  echo "arduino.sh: installing ${missing[*]}"
  "${sudo[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# ---------------------------------------------------------------- staging
# arduino-builder wants the sketch in a folder of its own name; the
# generated headers join it there (flat: spider_tables.c includes
# "forward-to-left.keys.h").
stage() { # stage DIR: a fresh copy of the sketch and the tables in DIR/spider_player
  rm -rf "$1"
  mkdir -p "$1/spider_player"
  cp "$sketch_src"/*.ino "$sketch_src"/*.c "$sketch_src"/*.h "$1/spider_player/"
  cp "$tables"/spider_keys.h "$tables"/*.keys.h "$tables"/transitions/*.keys.h "$1/spider_player/"
}
for f in spider_keys.h forward.keys.h transitions/forward-to-left.keys.h; do
  [ -f "$tables/$f" ] || { echo "arduino.sh: $tables/$f is missing (export with --format keys-h, with the transitions)" >&2; exit 2; }
done
mkdir -p "$work/tools"

# build NAME EXTRA_DEFINES: the sketch staged in $work/NAME, built into $work/NAME/build
build() {
  local name=$1 defines=$2
  local dir=$work/$name
  stage "$dir/src"
  mkdir -p "$dir/build"
  # DECIMAL_DIG: the Debian core's WString.cpp needs it with gcc-avr 5.4.
  if ! nice arduino-builder -hardware /usr/share/arduino/hardware -hardware /usr/share/arduino-builder \
      -tools "$work/tools" -fqbn arduino:avr:uno -warnings all \
      -prefs "compiler.cpp.extra_flags=-DDECIMAL_DIG=9 $defines" \
      -prefs "compiler.c.extra_flags=$defines" \
      -build-path "$dir/build" -compile "$dir/src/spider_player/spider_player.ino" >"$dir/build.log" 2>&1; then
    cat "$dir/build.log" >&2
    echo "arduino.sh: the $name build failed (log: $dir/build.log)" >&2
    exit 1
  fi
  # Warnings from the sketch's own files and the table headers (the
  # Arduino core's and Wire's own warnings are not ours).
  local ours
  ours=$(grep -E "warning" "$dir/build.log" | grep -E "$dir/src/spider_player/|$dir/build/sketch/" || true)
  if [ -n "$ours" ]; then
    echo "$ours" | sed "s#$dir/src/spider_player/#examples/arduino/spider_player/#g; s#$dir/build/sketch/#examples/arduino/spider_player/#g" >&2
    echo "arduino.sh: the $name build has warnings in the sketch (log: $dir/build.log)" >&2
    exit 1
  fi
  elf=$dir/build/spider_player.ino.elf
}

# ---------------------------------------------------------------- (a) Uno
echo "== (a) sketch for arduino:avr:uno"
build uno ""
uno_elf=$elf

# ---------------------------------------------------------------- (b) size
echo "== (b) avr-size"
sizes=$(avr-size -A "$uno_elf")
text=$(echo "$sizes" | awk '$1 == ".text" {print $2}')
data=$(echo "$sizes" | awk '$1 == ".data" {print $2}')
bss=$(echo "$sizes" | awk '$1 == ".bss" {print $2}')
noinit=$(echo "$sizes" | awk '$1 == ".noinit" {print $2}')
flash=$((text + data))
sram=$((data + bss + ${noinit:-0}))
echo "flash: $flash bytes of 32256 (.text $text + .data $data)"
echo "static SRAM: $sram bytes of 2048 (.data $data + .bss $bss${noinit:+ + .noinit $noinit}), $((2048 - sram)) left for the stack"
if [ "$flash" -gt 32256 ]; then
  echo "arduino.sh: the sketch does not fit the Uno's flash (32256 bytes without the bootloader)" >&2
  exit 1
fi
if [ "$sram" -gt 1536 ]; then
  echo "arduino.sh: static SRAM leaves less than 512 bytes for the stack" >&2
  exit 1
fi

# ---------------------------------------------------------------- (c) simavr
echo "== (c) simulation build (-DSPIDER_SIM) in simavr"
build sim "-DSPIDER_SIM"
sim_elf=$elf
cc -O2 -Wall -Wextra -Werror -I/usr/include/simavr "$harness_src" -lsimavr -o "$work/uart_dump"
sim_start=$(date +%s)
# 600 simulated seconds at most (the run takes about 10).
status=0
timeout 600 "$work/uart_dump" -m atmega328p -f 16000000 -c 9600000000 "$sim_elf" >"$out" 2>"$work/sim.log" || status=$?
if [ "$status" -ne 0 ]; then
  cat "$work/sim.log" >&2
  tail -n 5 "$out" >&2
  echo "arduino.sh: the simulation failed (exit $status)" >&2
  exit 1
fi
if grep -q '^ERROR' "$out"; then
  grep '^ERROR' "$out" >&2
  echo "arduino.sh: the firmware stopped on an error" >&2
  exit 1
fi
echo "simulation: $(grep -c '^F ' "$out") frames, $(grep -c '^# .* via ' "$out" || true) gait changes in $(($(date +%s) - sim_start)) s; UART output in $out"
grep '^T ' "$out" | awk '{print "  longest player step " $2 " us (the sketch keeps " $4 " us for it), longest I2C frame write " $3 " us"}'
grep '^M ' "$out" | awk '{print "  SRAM of the simulation build: " $2 " bytes static, " 2048 - $2 - $3 " bytes of stack at the deepest, " $3 " bytes never used"}'

# ---------------------------------------------------------------- (d) Cortex-M4
echo "== (d) player core for a Cortex-M4 (arm-none-eabi-gcc -Werror)"
stage "$work/arm/src"
for f in spider_player spider_tables; do
  arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -std=c99 -Wall -Wextra -Werror -Os \
    -I"$work/arm/src/spider_player" -c "$work/arm/src/spider_player/$f.c" -o "$work/arm/$f.o"
done
arm-none-eabi-size "$work/arm/spider_player.o" "$work/arm/spider_tables.o"

echo "arduino.sh: all steps passed in $(($(date +%s) - start)) s"
