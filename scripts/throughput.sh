#!/bin/bash
# Throughput of the fluid step (issue: particle-steps per second with 1 and 2 threads): the dam
# break (2,048 fluid particles) and the still-water tank (1,600), each run ROUNDS times with 1
# and with 2 threads in turn, without rendering. Prints, per run, steps/s and particle-steps/s
# over Solver::step (summary.json), the CG iterations per step and ms per step by stage.
# The machine is shared: compare figures of one invocation only, and read the best and the
# spread, not one run.
#   scripts/throughput.sh [ROUNDS (default 3)] [SURGE binary (default build/cli/surge)]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
rounds="${1:-3}"
surge="${2:-$root/build/cli/surge}"
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || { echo "throughput.sh: ROUNDS '$rounds': expected a whole number >= 1" >&2; exit 2; }
[[ -x "$surge" ]] || { echo "throughput.sh: $surge: no surge binary there (build first: scripts/build.sh)" >&2; exit 2; }
command -v python3 >/dev/null || { echo "throughput.sh: needs python3 to read summary.json" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for ((r = 1; r <= rounds; r++)); do
    for c in dam_break hydrostatic; do
        for th in 1 2; do
            "$surge" run "$root/cases/$c" --no-render --threads "$th" --out "$work/${c}_t${th}_r$r" \
                >/dev/null 2>"$work/${c}_t${th}_r$r.log" ||
                { echo "throughput.sh: $c with $th thread(s) failed:" >&2; cat "$work/${c}_t${th}_r$r.log" >&2; exit 1; }
        done
    done
done
python3 - "$work" "$rounds" <<'PY'
import json, sys
work, rounds = sys.argv[1], int(sys.argv[2])
for case in ("dam_break", "hydrostatic"):
    for th in (1, 2):
        runs = [json.load(open(f"{work}/{case}_t{th}_r{r}/summary.json")) for r in range(1, rounds + 1)]
        sps = [s["steps_per_second"] for s in runs]
        psps = [s["particle_steps_per_second"] for s in runs]
        print(f"{case}, {th} thread(s): {min(sps):.0f}-{max(sps):.0f} steps/s, "
              f"{min(psps):.3g}-{max(psps):.3g} particle-steps/s, "
              f"{runs[0]['solver']['ppe_iterations_mean']:.2f} CG iterations per step")
        best = runs[max(range(rounds), key=lambda i: sps[i])]
        stages = ", ".join(f"{k} {1e3 * v / best['steps']:.3f}" for k, v in best["stages_s"].items() if v > 0)
        print(f"  ms per step in the fastest run: {stages}")
PY
