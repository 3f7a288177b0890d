#!/usr/bin/env bash
# The main job: install what is missing, build in Release, run the default case and write its
# outputs into out/<case>/. Extra arguments go to `surge run` (e.g. --threads 2, --no-render).
set -euo pipefail
cd "$(dirname "$0")"
bash scripts/build.sh
DEFAULT_CASE=${SURGE_CASE:-cases/debris_surge}
exec build/cli/surge run "$DEFAULT_CASE" --threads "$(nproc)" "$@"
