#!/usr/bin/env bash
# Makes recording.dat, the synthetic FDR recording of the engine-out twin
# experiment, with recon's own simulator and exporter: fly the hidden truth
# (truth/truth.toml: seed 000's S2, left engine out at V_EF, in a crosswind),
# then record it as the synthetic FDR would (recorders/commuter-fdr-717.toml: its rates and
# resolutions, the noise and bias of truth/sensors.toml, seeded). The result is
# reproducible byte for byte (tests/fit_twin_engine_out.rs checks it).
set -euo pipefail
exec "$(dirname "$0")/../make-twin-recording.sh" "$(dirname "$0")" ../../recorders/commuter-fdr-717.toml
