#!/bin/sh
# Fit α at We_p* = 14 for each factor file in factors/ (the README's table), one after the other,
# each into runs/NAME (calibration.json, trace.csv; the evaluations' sweeps under evaluations/).
#   sh reports/calibration/run-factors.sh [NAME...]     (from the repository root, after cargo build --release)
set -e
bin=$(realpath "${SPLASHLAB:-target/release/splashlab}")
cd "$(dirname "$0")"
mkdir -p runs
names=${*:-$(ls factors | sed 's/\.toml$//')}
for n in $names; do
    start=$(date +%s)
    "$bin" calibrate -q factors/$n.toml --jobs 2 --out runs/$n > runs/$n.log 2>&1 || echo "$n: calibrate failed (runs/$n.log)"
    echo "$n: $(( $(date +%s) - start )) s wall"
done
