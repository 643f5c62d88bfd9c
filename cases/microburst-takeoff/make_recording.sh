#!/usr/bin/env bash
# Makes recording.dat, the synthetic FDR recording of the microburst-takeoff
# demonstration, with recon's own simulator and exporter: fly the hidden truth
# (truth/truth.toml), then record it as the synthetic FDR would (the frame layout's
# rates and resolutions, the noise and biases of truth/sensors.toml, seeded).
# The result is reproducible byte for byte (tests/fit_microburst.rs checks it).
set -euo pipefail
exec "$(dirname "$0")/../make-twin-recording.sh" "$(dirname "$0")" ../../recorders/commuter-fdr-717.toml
