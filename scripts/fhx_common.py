"""What the scripts and the Python tests share: the repository root, the FMU fmu_build writes and
the check that it exists, the paper's experiment, and the constant-input signal fmpy is driven
with (paper_experiment, paper_figures, plant_day, sweep, tests/python/conftest.py)."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_FMU = ROOT / "target" / "fmu" / "FoulingHeatExchanger.fmu"

# The paper's experiment (Pan et al. §4.2, MODEL.md §6): the inputs held for 5 h.
PAPER_INPUTS = {
    "gas_velocity": 3.0,  # m/s
    "gas_temperature": 353.15,  # K, 80 degC
    "cold_air_temperature": 293.15,  # K, 20 degC
    "cold_air_velocity": 3.0,  # m/s
    "dust_concentration": 150e-6,  # kg/m3, 150 mg/m3
}
PAPER_HOURS = 5.0


def fmu_is_built(fmu: Path) -> bool:
    """Whether `fmu` exists; if not, says on stderr how to build it."""
    if fmu.is_file():
        return True
    print(f"{fmu} is missing: run `cargo run --release -p fmu_build` first", file=sys.stderr)
    return False


def constant_signal(md, values: dict, stop: float):
    """fmpy input signal holding ``values`` from 0 to ``stop`` (s); every other input of the FMU
    (``md``, fmpy's model description) at its start value, so fmpy does not warn of a missing
    input, Booleans as Booleans."""
    import numpy as np

    inputs = [v for v in md.modelVariables if v.causality == "input"]
    dtype = [("time", np.float64)]
    row = []
    for v in inputs:
        if v.type == "Boolean":
            dtype.append((v.name, np.bool_))
            row.append(bool(values.get(v.name, str(v.start).lower() in ("true", "1"))))
        else:
            dtype.append((v.name, np.float64))
            row.append(float(values.get(v.name, v.start)))
    return np.array([(t, *row) for t in (0.0, stop)], dtype=dtype)
