#!/usr/bin/env bash
# Mutation testing of spider-kit's core modules with cargo-mutants
# (docs/testing.md says what was run, when, and what it found).
#
#   scripts/mutants.sh [GROUP...]     groups: table calibrate kinematics
#                                     gait export runtime (default: all)
#
# Each group mutates its files and runs only the test targets that exercise
# them, so that a mutant costs seconds rather than the whole suite. A
# mutant that a group's tests miss is then retried against the whole
# suite (`--iterate`), so "missed" in the end means missed by every test.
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

common=(--in-place --profile mutants --timeout 120 --build-timeout 300 --no-shuffle)
report=target/mutants-report

group_args() {
  case "$1" in
    table) echo "-p spider-table" ;;
    calibrate) echo "--file src/calibrate/mod.rs -- --lib --test calibrate" ;;
    kinematics)
      echo "--file src/kinematics/*.rs --file src/reach.rs" \
        "-- --lib --test kinematics --test gait --test urdf --test hostile" ;;
    gait)
      echo "--file src/geometry.rs --file src/gait/plan.rs --file src/gait/check.rs" \
        "--file src/gait/stability.rs --file src/gait/sway.rs --file src/gait/transition.rs" \
        "-- --lib --test gait --test independent_check --test runtime" ;;
    export)
      echo "--file src/table/mod.rs --file src/export/*.rs" \
        "-- --lib --test export --test independent_check" ;;
    runtime)
      echo "--file src/runtime/controller.rs --file src/runtime/policy.rs" \
        "--file src/runtime/tables.rs --file src/runtime/mod.rs --file src/runtime/run.rs" \
        "-- --lib --test runtime" ;;
    *) echo "mutants.sh: unknown group $1" >&2; exit 2 ;;
  esac
}

groups=("$@")
[ ${#groups[@]} -gt 0 ] || groups=(table calibrate kinematics gait export runtime)
for g in "${groups[@]}"; do
  args=$(group_args "$g")
  out="$report/$g"
  mkdir -p "$out"
  echo "== $g: cargo mutants ${common[*]} $args"
  # shellcheck disable=SC2086 # the group's arguments are words
  cargo mutants "${common[@]}" --output "$out" $args || true
  rm -rf "$out/first"
  cp -r "$out/mutants.out" "$out/first"
  if [ -s "$out/first/missed.txt" ] || [ -s "$out/first/timeout.txt" ]; then
    # The survivors, against every test of the workspace.
    files=${args%% -- *}
    echo "== $g: retrying the missed and timed-out mutants with the whole suite"
    # shellcheck disable=SC2086
    cargo mutants "${common[@]}" --output "$out" --iterate $files -- --workspace || true
  else
    : >"$out/mutants.out/caught.txt" # all counted in first/
  fi
done
# Totals: the first pass, plus what the retry caught; missed and timed out
# are what is left after the retry.
n() { if [ -f "$1" ]; then wc -l <"$1"; else echo 0; fi; }
for g in "${groups[@]}"; do
  f="$report/$g/first" o="$report/$g/mutants.out"
  printf '%-11s caught %4s  missed %3s  timeout %3s  unviable %3s\n' "$g" \
    "$(($(n "$f/caught.txt") + $(n "$o/caught.txt")))" "$(n "$o/missed.txt")" \
    "$(n "$o/timeout.txt")" "$(n "$f/unviable.txt")"
done
