#!/usr/bin/env bash
# Mutation testing of spider-kit's core modules with cargo-mutants
# (docs/testing.md says what was run, when, and what it found).
#
#   scripts/mutants.sh [--iterate] [GROUP...]     groups: table calibrate kinematics
#                                     gait export runtime (default: all)
#
# Each group mutates its files and runs only the test targets that exercise
# them (the library-level tests of that part), so that a mutant costs
# seconds rather than the whole suite; a mutant only the command-line
# tests would catch counts as missed, and gets a library-level test.
# After adding tests, `scripts/mutants.sh --iterate GROUP` retests only the
# mutants not caught before.
#
# It mutates the working tree in place (no copy, no rebuild from scratch
# per group), so run it in a clean, dedicated clone:
#   git clone . /tmp/spider-mut && cd /tmp/spider-mut && scripts/mutants.sh
# Results: target/mutants-report/GROUP/mutants.out/{caught,missed,timeout,unviable}.txt
set -euo pipefail
set -f # globs go to cargo-mutants as they are
cd "$(dirname "$0")/.."

if ! git diff --quiet HEAD; then
  echo "mutants.sh: the working tree has changes; run it in a clean clone" >&2
  exit 2
fi
command -v cargo-mutants >/dev/null || cargo install --locked cargo-mutants

common=(--in-place --profile mutants --timeout-multiplier 3 --minimum-test-timeout 30 --build-timeout 300 --no-shuffle)
report=target/mutants-report

# The library's unit tests and the named integration test targets, given to
# every cargo command cargo-mutants runs (`--cargo-arg`), so that each
# mutant's build compiles only those targets. After `--` they would reach
# the test run alone, and every build would compile every test target (the
# planner's runs of 2026-12-22: 13-21 s a build with `-- --lib`, 6 s with
# `--cargo-arg=--lib`).
targets() {
  local t out="--cargo-arg=--lib"
  for t in "$@"; do out="$out --cargo-arg=--test=$t"; done
  echo "$out"
}

group_args() {
  case "$1" in
    table) echo "-p spider-table" ;;
    calibrate) echo "--file src/calibrate/mod.rs $(targets calibrate)" ;;
    kinematics)
      echo "--file src/kinematics/*.rs --file src/reach.rs" \
        "$(targets kinematics batch gait urdf hostile)" ;;
    gait)
      echo "--file src/geometry.rs --file src/gait/plan.rs --file src/gait/check.rs" \
        "--file src/gait/stability.rs --file src/gait/sway.rs --file src/gait/transition.rs" \
        "--file src/gait/statics.rs --file src/gait/zmp.rs --file src/gait/sag.rs --file src/gait/turn.rs" \
        "$(targets gait independent_check runtime)" ;;
    export)
      echo "--file src/table/mod.rs --file src/export/*.rs" \
        "$(targets export keys independent_check)" ;;
    runtime)
      echo "--file src/runtime/controller.rs --file src/runtime/policy.rs" \
        "--file src/runtime/tables.rs --file src/runtime/mod.rs --file src/runtime/run.rs" \
        "$(targets runtime)" ;;
    *) echo "mutants.sh: unknown group $1" >&2; exit 2 ;;
  esac
}

extra=()
if [ "${1:-}" = --iterate ]; then extra=(--iterate); shift; fi
groups=("$@")
[ ${#groups[@]} -gt 0 ] || groups=(table calibrate kinematics gait export runtime)
for g in "${groups[@]}"; do
  args=$(group_args "$g")
  out="$report/$g"
  mkdir -p "$out"
  echo "== $g: cargo mutants ${common[*]} $args"
  # shellcheck disable=SC2086 # the group's arguments are words
  cargo mutants "${common[@]}" "${extra[@]}" --output "$out" $args || true
done
# With --iterate, the counts are those of the mutants retested.
for g in "${groups[@]}"; do
  o="$report/$g/mutants.out"
  printf '%-11s caught %4s  missed %3s  timeout %3s  unviable %3s\n' "$g" \
    "$(wc -l <"$o/caught.txt")" "$(wc -l <"$o/missed.txt")" \
    "$(wc -l <"$o/timeout.txt")" "$(wc -l <"$o/unviable.txt")"
done
