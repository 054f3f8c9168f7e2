#!/usr/bin/env bash
# W1 side by side: llvmpipe, texkit's real-time filters, OpenImageIO, each
# twice, alternated so that the machine's drift hits every system alike.
# Needs the peers (../shared/bench/peers/setup.sh, into PEERS_DIR, default
# /tmp/texkit-peers, with w1.tx made as docs/PERFORMANCE.md shows).
set -euo pipefail
cd "$(dirname "$0")/.."
peers_dir="${PEERS_DIR:-/tmp/texkit-peers}"
bench_dir="$(pwd)/../shared/bench/peers"
cargo bench -p texkit --bench render --no-run 2>/dev/null
bench="$(ls -t target/release/deps/render-* | grep -v '\.d$' | head -1)"
times() { "$bench" --bench "$1" 2>&1 | grep -E "time:" | grep -v "%"; }
for run in 1 2; do
  echo "== run $run"
  (cd "$bench_dir" && LP_NUM_THREADS=2 "$peers_dir/venv/bin/python" llvmpipe_plane.py trilinear 30 | tail -1)
  times 'w1_1024/(nearest|bilinear|trilinear)(_quad)?$'
  (cd "$peers_dir" && ./oiio_plane w1.tx aniso 2 /tmp/oiio_aniso.raw | tail -1)
  times 'w1_1024/(aniso|ewa|sat)(_quad)?$'
  (cd "$peers_dir" && ./oiio_plane w1.tx trilinear 2 /tmp/oiio_tri.raw | tail -1)
done
