#!/usr/bin/env bash
# Makes recording.dat, the synthetic FDR recording of the microburst-takeoff
# demonstration, with recon's own simulator and exporter: fly the hidden truth
# (truth/truth.toml), then record it as the synthetic FDR would (the frame layout's
# rates and resolutions, the noise and biases of truth/sensors.toml, seeded).
# The result is reproducible byte for byte (tests/fit_microburst.rs checks it).
set -euo pipefail
cd "$(dirname "$0")"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cargo run --quiet --release -- simulate truth/truth.toml --out "$out"
cargo run --quiet --release -- export "$out/flight.csv" \
    --recorder ../../recorders/commuter-fdr-717.toml \
    --sensors truth/sensors.toml --out recording.dat
