#!/usr/bin/env bash
# The main job: the paper's simulations with both presets; figures, time series, metrics and a summary
# table into the folder given (default: out/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/quadform paper --out "${1:-out}"
