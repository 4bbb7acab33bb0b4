#!/usr/bin/env bash
# Builds the case-loader fuzzer (clang-14, ASan + UBSan + libFuzzer) in build-fuzz/ and runs it for SECONDS
# (default 60) in one process (one job), from a corpus seeded with cases/*.toml. Crashes land in build-fuzz/crashes/;
# the exit status is libFuzzer's (0: no finding).
#   tests/fuzz/run.sh 600
set -euo pipefail
seconds=${1:-60}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${MASSLAB_FUZZ_BUILD:-$root/build-fuzz}
cmake -S "$root/tests/fuzz" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 >/dev/null
ninja -C "$build" -j "${MASSLAB_FUZZ_JOBS:-2}" fuzz_case_loader
corpus=$build/corpus
mkdir -p "$corpus" "$build/crashes"
cp -n "$root"/cases/*.toml "$corpus"/
# One thread: a case's expressions are evaluated on OpenMP threads otherwise, and the machine is shared.
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:print_stacktrace=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
exec "$build/fuzz_case_loader" "$corpus" -dict="$root/tests/fuzz/case_loader.dict" -max_total_time="$seconds" \
  -max_len=8192 -timeout=10 -rss_limit_mb=2048 -artifact_prefix="$build/crashes/" \
  -print_final_stats=1
