#!/usr/bin/env bash
# The whole default test suite: build (installing what is missing), then ctest. Long studies
# are behind labels (`ctest -L stress`, `ctest -L slow`) and not run here.
set -euo pipefail
cd "$(dirname "$0")"
bash scripts/build.sh
cd build
export OMP_WAIT_POLICY=PASSIVE
# The image tests compare with media/reference/; this variable would rewrite the references
# and pass instead of comparing (tests/render/image_compare.hpp), so the suite never has it.
unset SURGE_UPDATE_REFERENCES
ctest --output-on-failure --parallel 2 -LE "stress|slow" "$@"
