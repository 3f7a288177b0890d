#!/usr/bin/env bash
# The simulator built without render/ (-DSURGE_BUILD_RENDER=OFF: no VTK, OSMesa or FFmpeg), as
# the README offers it: it must build, run a case without pictures, and refuse pictures with a
# message. Called by .ci/run after the tests; builds into build-no-render/.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-no-render -G Ninja -DCMAKE_BUILD_TYPE=Release -DSURGE_BUILD_RENDER=OFF \
    >/dev/null
cmake --build build-no-render --parallel "$(nproc)" --target surge
exe=build-no-render/cli/surge
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$exe" run cases/dam_break --no-render --end-time 0.02 --out "$out/run" 2>/dev/null
test -s "$out/run/load.csv"
set +e
"$exe" run cases/dam_break --end-time 0.02 --out "$out/pictures" 2>"$out/err"
code=$?
set -e
if [ "$code" != 2 ] || ! grep -q "built without render/" "$out/err"; then
    echo "check_no_render_build: a run asking for pictures should be refused (exit 2), got $code:"
    cat "$out/err"
    exit 1
fi
echo "check_no_render_build: the build without render/ builds, runs and refuses pictures"
