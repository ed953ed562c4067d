#!/usr/bin/env bash
# The test command of README.md: installs what is missing, builds, and runs every test
# (unit, gradient checks, learning, command line) through CTest.
#   scripts/test.sh              release build in build/
#   scripts/test.sh --sanitize   AddressSanitizer + UndefinedBehaviorSanitizer build in build-sanitize/
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--sanitize" ]; then
  scripts/setup.sh --all --no-build  # the packages and web/node_modules every test needs
  cmake -S . -B build-sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DEDAC_SANITIZE=ON -DEDAC_WERROR=ON
  cmake --build build-sanitize
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
    LSAN_OPTIONS="suppressions=$PWD/tests/lsan-suppressions.txt:print_suppressions=0" \
    ctest --test-dir build-sanitize --output-on-failure -j2
else
  scripts/setup.sh --all  # the main job's configuration: its objects are reused
  ctest --test-dir build --output-on-failure -j2
fi
