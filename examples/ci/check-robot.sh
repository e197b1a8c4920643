#!/usr/bin/env sh
# Fail when a committed generated folder has drifted from its robot description.
#   examples/ci/check-robot.sh URDF FOLDER [the options it was generated with ...]
# 1. regenerate in memory and diff against FOLDER (--check: exit 1 and a diff on drift);
# 2. compile FOLDER and compare every function with Pinocchio (verify: exit 1 on a miss).
# OSC_VERIFY_SAMPLES sets the number of random configurations (default 500).
set -eu
if [ "$#" -lt 2 ]; then
  echo "usage: $0 URDF FOLDER [generation options ...]" >&2
  exit 2
fi
urdf=$1
folder=$2
shift 2
osc-codegen "$urdf" --out "$folder" --check "$@"
osc-codegen verify "$folder" --urdf "$urdf" --samples "${OSC_VERIFY_SAMPLES:-500}"
