#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine and runs every test: format check, the Release build with
# warnings as errors and its tests, the address+undefined sanitizer build of the tests, and a
# bounded fuzz run of the log reader. SEMEXP_FUZZ_SECONDS (default 60) bounds each fuzz target.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
# ccache keys on paths relative to the clone, so a fresh clone reuses earlier builds' objects.
export CCACHE_BASEDIR="$PWD"

bash scripts/install-deps.sh
# npm packages: @mcap/core and @foxglove/schemas for the interop tests, three.js for the viewer.
for dir in tests/node viewer-export/web; do
  if [[ -f $dir/package-lock.json ]]; then
    npm ci --prefix "$dir" --no-audit --no-fund --silent
  fi
done

echo "== format check"
git ls-files '*.cpp' '*.hpp' '*.h' '*.cc' | xargs -r clang-format --dry-run -Werror

echo "== release build (-Werror) and tests"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSEMEXP_WERROR=ON -DSEMEXP_BUILD_BENCH=OFF >/dev/null
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs"

echo "== address+undefined sanitizer build and tests"
# -O1 -g1: quick to build on 2 cores, fast enough to run, line numbers in reports, asserts on.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" -DSEMEXP_WERROR=ON \
  -DSEMEXP_SANITIZE=ON -DSEMEXP_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan -j"$jobs"
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE no_sanitizer

echo "== fuzz (bounded)"
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_COMPILER=clang++ -DSEMEXP_FUZZ=ON -DSEMEXP_BUILD_TESTS=OFF \
  -DSEMEXP_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j"$jobs" --target fuzz_all
for f in build-fuzz/fuzz/fuzz_*; do
  [[ -x "$f" ]] || continue
  name=$(basename "$f")
  corpus=$(mktemp -d)
  seeds="fuzz/seeds/${name#fuzz_}"
  echo "-- $name for ${SEMEXP_FUZZ_SECONDS:-60} s"
  "$f" -max_total_time="${SEMEXP_FUZZ_SECONDS:-60}" -rss_limit_mb=2048 -print_final_stats=1 \
    "$corpus" $( [[ -d "$seeds" ]] && echo "$seeds" ) 2>&1 | tail -n 3
done
echo "== all tests passed"
