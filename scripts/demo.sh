#!/usr/bin/env bash
# The main job: build the FMUs and SSP archives, run the demo scenarios, write CSV, PNG figures, summary.json.
# (The docking demo joins here with the docking issue.)
source "$(dirname "$0")/setup.sh"
OUT="${1:-out}"
auvdock build --out "$OUT/build"
auvdock analyse --out "$OUT/analysis/smc_report.json"
auvdock run lane-change --ssp "$OUT/build/lane-change.ssp" --out "$OUT/lane-change"
auvdock run turning-circle --ssp "$OUT/build/turning-circle.ssp" --out "$OUT/turning-circle"
