#!/usr/bin/env bash
# Makes recording.dat, the synthetic legacy-DFDR recording of the legacy-record
# twin experiment, with recon's own simulator and exporter: fly the hidden truth
# (truth/truth.toml: seed 000's S5 in the Table 8 wind shear), then record it as
# the legacy recorder would (recorders/commuter-legacy-717.toml: its rates and
# resolutions, the noise and bias of truth/sensors.toml, seeded). The result is
# reproducible byte for byte (tests/fit_twin_legacy.rs checks it).
set -euo pipefail
exec "$(dirname "$0")/../make-twin-recording.sh" "$(dirname "$0")" ../../recorders/commuter-legacy-717.toml
