#!/usr/bin/env bash
# The main job: install what is missing, build in Release, run the default case and write its
# outputs into out/<case>/. Extra arguments go to `surge run` (e.g. --threads 2, --no-render).
set -euo pipefail
cd "$(dirname "$0")"
bash scripts/build.sh
DEFAULT_CASE=${SURGE_CASE:-cases/debris_surge}
# No --threads of its own: surge takes OMP_NUM_THREADS, else the core count, and a --threads
# among the arguments wins.
exec build/cli/surge run "$DEFAULT_CASE" "$@"
