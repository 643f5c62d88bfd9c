#!/usr/bin/env bash
# Makes recording.dat of a twin-experiment case with recon's own simulator and
# exporter: fly the case's hidden truth (truth/truth.toml), then record it as the
# recorder would (its rates and resolutions, the noise and biases of
# truth/sensors.toml, seeded). The result is reproducible byte for byte (each
# case's test checks it).
#
# Usage, from a case's own make_recording.sh: make-twin-recording.sh CASE_DIR RECORDER
# (RECORDER relative to CASE_DIR).
set -euo pipefail
cd "$1"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
status=0
cargo run --quiet --release -- simulate truth/truth.toml --out "$out" || status=$?
# a truth flown to its time limit (its stop event not reached: the engine-out climb)
# is recorded all the same; any other failure stops here
if [ "$status" -ne 0 ] && ! grep -q '"status": *"time_limit"' "$out/summary.json" 2>/dev/null; then
    exit "$status"
fi
cargo run --quiet --release -- export "$out/flight.csv" \
    --recorder "$2" \
    --sensors truth/sensors.toml --out recording.dat
