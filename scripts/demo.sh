#!/usr/bin/env bash
# The main job: build the FMUs and SSP archives, run the demo scenarios, write CSV, PNG figures, summary.json.
# --force: a second demo replaces its own outputs (each run still moves in only once it succeeded).
source "$(dirname "$0")/setup.sh"
OUT="${1:-out}"
auvdock build --out "$OUT/build"
auvdock analyse --out "$OUT/analysis/smc_report.json"
auvdock paths --out "$OUT/paths"
auvdock run docking --ssp "$OUT/build/docking.ssp" --out "$OUT/docking-0.2" --force
auvdock run docking --ssp "$OUT/build/docking.ssp" --out "$OUT/docking-0.1" --current 0.1 --force
auvdock run homing-docking --ssp "$OUT/build/homing-docking.ssp" --out "$OUT/homing-docking" --force
auvdock run docking-retry --ssp "$OUT/build/docking-retry.ssp" --out "$OUT/docking-retry" --force
# the same docking and homing flown on the sensors (Navigation FMU) instead of the truth
auvdock run docking-nav --ssp "$OUT/build/docking-nav.ssp" --out "$OUT/docking-nav" --force
auvdock run homing-docking-nav --ssp "$OUT/build/homing-docking-nav.ssp" --out "$OUT/homing-docking-nav" --force
# the paper's docking over 100 held-out conditions (heave phase, current, start state), judged by the launcher
auvdock campaign campaigns/paper.toml --out "$OUT/campaign-paper" --build "$OUT/build" --force
auvdock run lane-change --ssp "$OUT/build/lane-change.ssp" --out "$OUT/lane-change" --force
auvdock run turning-circle --ssp "$OUT/build/turning-circle.ssp" --out "$OUT/turning-circle" --force
