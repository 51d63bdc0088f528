#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# tools/oclgrind-check.sh BUILD_DIR [TEST...]: runs every test labelled opencl of BUILD_DIR (a
# configured and built preset), or the named ones, on Oclgrind, a simulated OpenCL 1.2 device
# that reports data races, uninitialised values, out-of-bounds accesses and barrier divergence:
# what a GPU punishes and a CPU forgives. Each test runs under
#   oclgrind --data-races --uninitialized --build-options -DGB_OCLGRIND=1
# and sees one platform, "Oclgrind", where it chooses smaller sizes (gb_cl_fixture_simulated).
# Prints a line per test (seconds, Oclgrind's reports, exit status) and exits non-zero when a
# test fails, when Oclgrind reports anything, or when the run passes 10 minutes in all.
# Installs nothing (tools/install-deps.sh installs oclgrind).
#
# -DGB_OCLGRIND=1: see kernels/common/compat.h. Preloaded: tools/oclgrind-shadow.c (compiled
# into BUILD_DIR/oclgrind/), without which Oclgrind 21.10's uninitialised-value check loses
# track of the bytes that fills, device copies and reused buffers define, and reports their
# reads (the file says how). Not --check-api: test_cl_device provokes API errors on purpose.
set -euo pipefail

if [ $# -lt 1 ] || [ ! -d "$1" ]; then
  echo "usage: $0 BUILD_DIR [TEST...] (BUILD_DIR a configured and built preset, e.g. build)" >&2
  exit 2
fi
build="$(cd "$1" && pwd)"
shift
src="$(cd "$(dirname "$0")/.." && pwd)"
for tool in oclgrind ctest cc; do
  if ! command -v "$tool" >/dev/null; then
    echo "oclgrind-check: $tool not found (tools/install-deps.sh installs it)" >&2
    exit 2
  fi
done

tests=$(ctest --test-dir "$build" -N -L opencl | sed -n 's/^ *Test *#[0-9]*: *//p')
if [ $# -gt 0 ]; then
  for t in "$@"; do
    if ! printf '%s\n' $tests | grep -qx -- "$t"; then
      echo "oclgrind-check: $t is not a test labelled opencl in $build" >&2
      exit 2
    fi
  done
  tests="$*"
fi
if [ -z "$tests" ]; then
  echo "oclgrind-check: no test labelled opencl in $build" >&2
  exit 2
fi

mkdir -p "$build/oclgrind"
shadow="$build/oclgrind/shadow.so"
cc -std=c11 -O1 -Wall -Wextra -Werror -shared -fPIC -o "$shadow" "$src/tools/oclgrind-shadow.c" -ldl -lpthread
# Programs are built once per run of this script (a fresh gbgi binary cache: Oclgrind's own
# build options are not part of gbgi's cache key), then loaded from the cache.
cache="$(mktemp -d)"
trap 'rm -rf "$cache"' EXIT
export XDG_CACHE_HOME="$cache"
export GBGI_REQUIRE_DEVICE=1 GBGI_CL_WERROR=1 GBGI_SOURCE_DIR="$src" GBGI_BINARY="$build/gbgi"
unset GBGI_DEVICE

status=0
start=$SECONDS
limit=600
for t in $tests; do
  bin="$build/tests/test_$t"
  log="$build/oclgrind/$t.log"
  out="$build/oclgrind/$t.out"
  rm -f "$log" "$out"
  left=$((limit - (SECONDS - start)))
  if [ ! -x "$bin" ] || [ "$left" -le 0 ]; then
    printf 'oclgrind-check: %-14s not run: %s\n' "$t" "$([ -x "$bin" ] && echo "past $limit s in all" || echo "no $bin")"
    status=1
    continue
  fi
  t0=$SECONDS
  rc=0
  # The shadow library goes in front of Oclgrind's runtime, which oclgrind puts first.
  (cd "$build/tests" &&
   timeout "$left" oclgrind --data-races --uninitialized --build-options -DGB_OCLGRIND=1 --log "$log" \
     sh -c 'LD_PRELOAD="$0${LD_PRELOAD:+:$LD_PRELOAD}" exec "$@"' "$shadow" "$bin") >"$out" 2>&1 || rc=$?
  # Every Oclgrind report starts with an unindented line, its details indented; a kernel it
  # cannot load says so on stderr.
  reports=0
  [ -f "$log" ] && reports=$(grep -c -v -e '^	' -e '^$' "$log" || true)
  fatal=$(grep -c 'OCLGRIND FATAL ERROR' "$out" || true)
  reports=$((reports + fatal))
  verdict=ok
  if [ "$rc" -ne 0 ] || [ "$reports" -ne 0 ]; then
    verdict=FAILED
    status=1
  fi
  printf 'oclgrind-check: %-14s %5d s  %4d report(s)  exit %3d  %s\n' "$t" $((SECONDS - t0)) "$reports" "$rc" "$verdict"
  if [ "$verdict" = FAILED ]; then
    tail -n 30 "$out" | sed 's/^/    /'
    if [ -s "$log" ]; then head -n 40 "$log" | sed 's/^/    /'; fi
    echo "    (full output: $out, Oclgrind's log: $log)"
  fi
done
printf 'oclgrind-check: %d s in all, %s\n' $((SECONDS - start)) "$([ $status -eq 0 ] && echo 'no report, every test passed' || echo FAILED)"
exit $status
