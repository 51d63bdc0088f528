#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# gbgi on a GPU: lists the OpenCL platforms, runs every `opencl` test on the GPU
# (GBGI_DEVICE=gpu), `gbgi bench kernels --device gpu --json` and a 512x512 gbgi render, and
# writes the figures, with the device's name, to one file (REPORT, default $OUT/gpu-check.txt
# when $OUT is set, else BUILD_DIR/gpu-check.txt). Fits in 10 minutes.
#
#   tools/gpu-check.sh [BUILD_DIR] [REPORT]
#
# BUILD_DIR holding a built gbgi (default build/) is used as it is; without one the script
# builds it with the release preset. On a machine without gbgi's runtime libraries (a bare GPU
# node: NVIDIA's driver but no ocl-icd, Embree or OpenEXR), prepare them here first with
# tools/gpu-runtime.sh, which downloads the Debian packages into .gpu-runtime/, and take that
# folder (and the build folder) along: this script unpacks them into /tmp/gbgi-rt and points
# LD_LIBRARY_PATH there. When the ICD loader finds no platform, it registers NVIDIA's
# libnvidia-opencl.so.1 (or AMD's libamdocl64.so) through OCL_ICD_VENDORS.
set -uo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
report="${2:-${OUT:+$OUT/gpu-check.txt}}"
report="${report:-$build/gpu-check.txt}"
mkdir -p "$(dirname "$report")"
: >"$report"
say() { printf '%s\n' "$*" | tee -a "$report"; }
run() { # run LIMIT_S CMD...: output into the report, exit status noted
  local limit="$1"; shift
  say "\$ $*"
  timeout "$limit" "$@" >>"$report" 2>&1
  local rc=$?
  say "(exit $rc)"
  return $rc
}
t_start=$(date +%s)

if [ -d .gpu-runtime/debs ]; then
  rt=/tmp/gbgi-rt
  mkdir -p "$rt"
  for f in .gpu-runtime/debs/*.deb; do dpkg -x "$f" "$rt"; done
  export LD_LIBRARY_PATH="$rt/usr/lib/x86_64-linux-gnu:$rt/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  export PATH="$rt/usr/bin:$PATH"
  say "runtime libraries from .gpu-runtime/debs unpacked into $rt"
fi

# The ICD loader reads /etc/OpenCL/vendors; a container with the driver's libraries but no
# vendor file sees no platform.
if ! ls /etc/OpenCL/vendors/*.icd >/dev/null 2>&1 && [ -z "${OCL_ICD_VENDORS:-}" ]; then
  icd=/tmp/gbgi-icd
  mkdir -p "$icd"
  for lib in libnvidia-opencl.so.1 libamdocl64.so; do
    path=$(ldconfig -p 2>/dev/null | awk -v l="$lib" '$1 == l {print $NF; exit}')
    [ -n "$path" ] || path=$(find /usr/local/nvidia /usr/lib/x86_64-linux-gnu /opt -name "$lib" 2>/dev/null | head -1)
    [ -n "$path" ] && echo "$path" >"$icd/${lib%%.*}.icd"
  done
  if ls "$icd"/*.icd >/dev/null 2>&1; then
    export OCL_ICD_VENDORS="$icd"
    say "OCL_ICD_VENDORS=$icd: $(cat "$icd"/*.icd | tr '\n' ' ')"
  fi
fi

if [ ! -x "$build/gbgi" ]; then
  say "building gbgi in $build"
  run 300 cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release || exit 1
  run 300 cmake --build "$build" -j "$(nproc)" || exit 1
fi
gbgi="$build/gbgi"

say "== host: $(uname -srm), $(nproc) threads"
command -v nvidia-smi >/dev/null && run 20 nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv
command -v clinfo >/dev/null && run 30 clinfo -l
run 30 "$gbgi" devices || { say "gpu-check: no OpenCL device: nothing to check"; exit 1; }
# GBGI_DEVICE=cpu makes a dry run of this script on a machine without a GPU.
export GBGI_DEVICE="${GBGI_DEVICE:-gpu}" GBGI_REQUIRE_DEVICE=1 GBGI_CL_WERROR=1
device=$("$gbgi" devices 2>/dev/null | awk -v t=" $GBGI_DEVICE " 'index($0, t) {print; exit}')
if [ -z "$device" ]; then
  say "gpu-check: the OpenCL platforms list no device of type $GBGI_DEVICE"
  exit 1
fi
say "== device: $device"

export XDG_CACHE_HOME="${XDG_CACHE_HOME:-/tmp/gbgi-gpu-cache}"
status=0
# The tests labelled opencl (tests/*.cmake), run as binaries: a GPU node may have no ctest.
tests=$(grep -ho 'gb_add_test([a-z_0-9]* SOURCES [^)]*LABELS opencl' tests/*.cmake | awk '{print $1}' | sed 's/gb_add_test(//')
for t in $tests; do
  bin="$build/tests/test_$t"
  [ -x "$bin" ] || { say "missing $bin"; status=1; continue; }
  t0=$(date +%s%N)
  (cd "$build/tests" && GBGI_SOURCE_DIR="$PWD/../.." GBGI_BINARY="$PWD/../gbgi" timeout 240 "./test_$t") >>"$report" 2>&1
  rc=$?
  say "test $t: exit $rc, $(( ($(date +%s%N) - t0) / 1000000 )) ms"
  [ $rc -eq 0 ] || status=1
done

json="$(dirname "$report")/gpu-bench-kernels.json"
run 180 "$gbgi" bench kernels --device "$GBGI_DEVICE" --n 16777216 --reps 5 --json "$json" || status=1
[ -f "$json" ] && cat "$json" >>"$report"
exr="$(dirname "$report")/gpu-cornell-512.exr"
# Twice: the first includes the driver's kernel compiles, the second is warm.
for pass in cold warm; do
  say "-- 512x512 render, $pass"
  run 120 "$gbgi" render -o "$exr" --width 512 --height 512 --spp 64 --device "$GBGI_DEVICE" --quiet \
    --stats "$exr.$pass.json" || status=1
  [ -f "$exr.$pass.json" ] && cat "$exr.$pass.json" >>"$report" && echo >>"$report"
done
run 120 "$gbgi" render -o "$exr.pt.exr" --width 512 --height 512 --spp 64 --mode pt --quiet --stats "$exr.pt.json"
[ -f "$exr.pt.json" ] && cat "$exr.pt.json" >>"$report" && echo >>"$report"
say "== gpu-check done in $(( $(date +%s) - t_start )) s, status $status; report: $report"
exit $status
