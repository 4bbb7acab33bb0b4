#!/usr/bin/env bash
# Installs the build tree into a scratch prefix, builds the consumer project against it and runs it; then the
# installed masslab, which must find its libmasslab_openmp_policy.so in ../lib and start once, passive.
set -euo pipefail
build=$1; source=$2
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
cmake --install "$build" --prefix "$scratch/prefix" >/dev/null
cmake -S "$source/tests/install" -B "$scratch/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$scratch/prefix" >/dev/null
cmake --build "$scratch/consumer" >/dev/null
"$scratch/consumer/consumer" "$scratch/prefix/share/masslab/cases/sine_1d.toml"
# libgomp shows its settings once a start (OMP_DISPLAY_ENV): one start, waiting passively (spin count 0).
env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT OMP_DISPLAY_ENV=verbose "$scratch/prefix/bin/masslab" cases \
  --dir "$scratch/prefix/share/masslab/cases" >"$scratch/out" 2>"$scratch/err"
[ "$(grep -c 'OPENMP DISPLAY ENVIRONMENT BEGIN' "$scratch/err")" -eq 1 ]
grep -q "GOMP_SPINCOUNT = '0'" "$scratch/err"
