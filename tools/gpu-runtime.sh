#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Downloads (does not install) the Debian 12 runtime packages that a gbgi binary built here
# needs, into .gpu-runtime/debs (ignored by git), so that the binary can run on a GPU machine
# that has a driver but no package registry: take .gpu-runtime and the build folder along, and
# tools/gpu-check.sh unpacks them there into /tmp/gbgi-rt.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p .gpu-runtime/debs
cd .gpu-runtime/debs
# The packages of the libraries `ldd build/gbgi` names outside libc/libstdc++, and clinfo.
pkgs="ocl-icd-libopencl1 clinfo libembree3-3 libtbb12 libopenexr-3-1-30 libimath-3-1-29 libtinygltf2d libstb0 libgomp1"
apt-get download $pkgs
ls -l
