#!/usr/bin/env bash
# The default test suite built with AddressSanitizer and UndefinedBehaviorSanitizer
# (-DSURGE_SANITIZE=ON, RelWithDebInfo), into build-sanitize/: out-of-bounds reads and writes,
# use after free, and undefined behaviour (signed overflow, misaligned or null accesses, bad
# shifts, invalid casts) fail the test that hits them. Not part of .ci/run (the instrumented
# suite takes several times as long); run it after changing memory handling. Arguments go to
# ctest, e.g. `scripts/check_sanitizers.sh -L sim`.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSURGE_SANITIZE=ON \
    >/dev/null
cmake --build build-sanitize --parallel "$(nproc)"
cd build-sanitize
export OMP_WAIT_POLICY=PASSIVE
unset SURGE_UPDATE_REFERENCES
# Leaks are not checked: VTK, Mesa and libgomp keep allocations to the process's end by design.
# A request too large to serve throws std::bad_alloc, as it does without the sanitizer (a damaged
# particle file's count, which surge render reports; ASan would otherwise abort the process).
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:strict_string_checks=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --output-on-failure --parallel 2 -LE "stress|slow" "$@"
