#!/usr/bin/env bash
# Runs the criterion benches (codec, simulator step, decision step, in-process episode, recorded
# decisions) and the throughput measurements: lockstep over UDP (`ciberrato stress --lockstep`)
# and the acceptance eval (every competition lab x start x 3 seeds, 1 robot, in-process).
#
#   scripts/bench.sh            all of it
#   QUICK=1 scripts/bench.sh    shorter criterion runs (1 s warm-up, 3 s measurement)
#
# Everything it reads is in the repository: the labs and datagrams of tests/fixtures/ and maps/.
set -euo pipefail
cd "$(dirname "$0")/.."

labs=tests/fixtures/labs

criterion_args=()
if [[ -n "${QUICK:-}" ]]; then
    criterion_args=(--warm-up-time 1 --measurement-time 3)
fi

echo "== criterion benches"
for bench in codec sim_step decision episode hot_path; do
    cargo bench --bench "$bench" -- "${criterion_args[@]}"
done

cargo build --release --quiet
bin=target/release/ciberrato

echo "== lockstep throughput over UDP (ciberrato stress --lockstep)"
if ! "$bin" stress --lockstep --robots 5 --cycles 2000 --agent full; then
    echo "(ciberrato stress --lockstep is not available in this build)"
fi

echo "== eval: $labs/INDEX.tsv, 3 seeds, 1 robot, in-process"
time "$bin" eval --labs "$labs/INDEX.tsv" --seeds 3 --robots 1 --json target/eval-bench.json
