#!/usr/bin/env bash
# Main job: build FoulingHeatExchanger.fmu and run the paper's 5-hour experiment through fmpy.
# Writes target/fmu/FoulingHeatExchanger.fmu, out/paper_experiment.csv and out/paper_experiment.png.
# Idempotent: the venv is made once, pip and cargo only do what is missing.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt

cargo run --release -p fmu_build
.venv/bin/python scripts/paper_experiment.py
