#!/usr/bin/env bash
# Instructions a W1 frame executes, per filter (callgrind, one thread): a
# count that does not drift with the machine, for A/B runs of a change.
# Instructions are not time (memset's `rep stos` counts a byte each), so
# confirm a gain with alternated timings (examples/w1_frames.rs,
# scripts/w1_side_by_side.sh). Needs valgrind.
# Usage: scripts/w1_instructions.sh [filter ...]   (default: trilinear aniso)
# DERIVATIVES=quad in the environment counts the quad-derivative frames.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "needs valgrind (apt-get install valgrind)" >&2; exit 1; }
cargo build --release -p texkit --example w1_frames 2>/dev/null
bin=target/release/examples/w1_frames
count() {
  RAYON_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" "${DERIVATIVES:-exact}" 2>&1 |
    awk '/refs:/ { gsub(",", "", $4); print $4 }'
}
for filter in "${@:-trilinear aniso}"; do
  for f in $filter; do
    # Two runs that differ by one frame: their difference is one frame.
    one=$(count "$f" 1)
    two=$(count "$f" 2)
    echo "w1 $f (${DERIVATIVES:-exact}): $(( (two - one) / 1000000 ))M instructions a frame"
  done
done
