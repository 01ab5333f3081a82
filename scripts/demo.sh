#!/usr/bin/env bash
# The main job: build the FMUs and SSP archives, run the demo scenario, write CSV, PNG figures, summary.json.
source "$(dirname "$0")/setup.sh"
OUT="${1:-out}"
auvdock build --out "$OUT/build"
auvdock run turning-circle --ssp "$OUT/build/turning-circle.ssp" --out "$OUT/turning-circle"
