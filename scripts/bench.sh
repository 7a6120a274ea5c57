#!/usr/bin/env bash
# The measured speed-accuracy trade: runs the bench (writes out/speed_accuracy.csv and prints the
# markdown table) and draws out/speed_accuracy.png. Run it on an otherwise idle machine.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
cargo bench --bench speed_accuracy
.venv/bin/python scripts/plot_speed_accuracy.py
