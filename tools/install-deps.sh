#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs what gbgi needs to build, test and fuzz on Debian 12 (as root, or through sudo);
# groff-base lets the tests read the manual page (tests/support/cli_docs_check.cmake).
set -euo pipefail
SUDO=""
[ "$(id -u)" = 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends \
  build-essential cmake pkg-config clang libclang-rt-14-dev \
  pocl-opencl-icd ocl-icd-opencl-dev opencl-headers clinfo oclgrind \
  libembree-dev libopenexr-dev libtinygltf-dev libstb-dev libcmocka-dev groff-base \
  openmpi-bin libopenmpi-dev >/dev/null
echo "gbgi: dependencies installed"
