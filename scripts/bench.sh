#!/usr/bin/env bash
# Runs the criterion benches (codec, simulator step, decision step, in-process episode, recorded
# decisions) and the throughput measurements: lockstep over UDP (`ciberrato stress --lockstep`)
# and the acceptance eval (every shared lab x start x 3 seeds, 1 robot, in-process).
#
#   scripts/bench.sh            all of it
#   QUICK=1 scripts/bench.sh    shorter criterion runs (1 s warm-up, 3 s measurement)
#
# The shared material is found like the tests find it: $CIBERRATO_SHARED, else ../shared beside
# the crate, else /work/shared.
set -euo pipefail
cd "$(dirname "$0")/.."

if [[ -n "${CIBERRATO_SHARED:-}" ]]; then
    shared="$CIBERRATO_SHARED"
elif [[ -d ../shared ]]; then
    shared="$(cd ../shared && pwd)"
else
    shared=/work/shared
fi
export CIBERRATO_SHARED="$shared"

criterion_args=()
if [[ -n "${QUICK:-}" ]]; then
    criterion_args=(--warm-up-time 1 --measurement-time 3)
fi

echo "== criterion benches"
for bench in codec sim_step decision episode; do
    cargo bench --bench "$bench" -- "${criterion_args[@]}"
done

cargo build --release --quiet
bin=target/release/ciberrato

echo "== lockstep throughput over UDP (ciberrato stress --lockstep)"
if ! "$bin" stress --lockstep --robots 5 --cycles 2000 --agent full; then
    echo "(ciberrato stress --lockstep is not available in this build)"
fi

echo "== eval: $shared/labs/INDEX.tsv, 3 seeds, 1 robot, in-process"
time "$bin" eval --labs "$shared/labs/INDEX.tsv" --seeds 3 --robots 1 --json target/eval-bench.json
