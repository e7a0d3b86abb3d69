#!/usr/bin/env bash
# Memory and timing of one or more builds of ciberrato, side by side in one sitting (round by
# round, the builds taking turns), with the figures of the README's table:
#
#   rss      peak RSS of `run --robots 5 --quiet` (team + embedded simulator), /usr/bin/time -v
#   lockstep steps/s of `stress --lockstep --robots 5 --cycles 10000` (5 Link clients; again
#            with `--agent full`)
#   reaction p99 per robot and for the team of `stress --robots 5 --start` against
#            `sim --cycle-ms 5` in real time while `yes` keeps one core busy
#
#   scripts/measure.sh [BIN...]            default: $CARGO_TARGET_DIR or target, release build
#   ROUNDS=5 CYCLES=2000 scripts/measure.sh /tmp/old/ciberrato target/release/ciberrato
#   SIM=/tmp/old/ciberrato scripts/measure.sh ...   one simulator for every build's reaction
#
# Prints one line per build, round and figure (`rss_kib`, `lockstep_steps_s`,
# `lockstep_full_steps_s`, `reaction_p99_us` with the team's then each robot's), for
# comparing builds in the same sitting; needs python3 to read the stress JSON.
set -euo pipefail
cd "$(dirname "$0")/.."

rounds=${ROUNDS:-3}
cycles=${CYCLES:-2000}
bins=("$@")
if [[ ${#bins[@]} -eq 0 ]]; then
    bins=("${CARGO_TARGET_DIR:-target}/release/ciberrato")
fi
map=maps/default
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# A figure of the stress JSON $1: `reaction` (p99 of the team, then of each robot) or `steps`.
stress_figure() {
    python3 - "$@" <<'EOF'
import json, sys
report = json.load(open(sys.argv[1]))
if sys.argv[2] == "reaction":
    team = report["team"]["reaction_us"]["p99"]
    robots = [r["reaction_us"]["p99"] for r in report["robots"]]
    print(f"team {team:.0f} robots " + " ".join(f"{p:.0f}" for p in robots))
else:
    print(f"{report['team']['steps_per_s']:.0f}")
EOF
}

rss() {
    /usr/bin/time -v "$1" run --robots 5 --quiet 2>&1 >/dev/null |
        awk '/Maximum resident set size/ {print $6}'
}

lockstep() {
    "$1" stress --lockstep --robots 5 --cycles 10000 "${@:2}" --json "$scratch/lockstep.json" >/dev/null
    stress_figure "$scratch/lockstep.json" steps
}

reaction() {
    local port=$((20000 + RANDOM % 20000))
    "${SIM:-$1}" sim --cycle-ms 5 --sim-time 0 --port "$port" --lab $map/lab.xml --grid $map/grid.xml \
        --param $map/params.xml >"$scratch/sim.out" &
    local sim=$!
    yes >/dev/null &
    local load=$!
    until grep -q "embedded simulator" "$scratch/sim.out"; do sleep 0.05; done
    "$1" stress --robots 5 --host 127.0.0.1 --port "$port" --start --cycles "$cycles" \
        --json "$scratch/reaction.json" >/dev/null
    kill "$load" && kill -TERM "$sim" && wait "$sim" || true
    stress_figure "$scratch/reaction.json" reaction
}

for round in $(seq "$rounds"); do
    for bin in "${bins[@]}"; do
        echo "$bin round $round rss_kib $(rss "$bin")"
        echo "$bin round $round lockstep_steps_s $(lockstep "$bin")"
        echo "$bin round $round lockstep_full_steps_s $(lockstep "$bin" --agent full)"
        echo "$bin round $round reaction_p99_us $(reaction "$bin")"
    done
done
