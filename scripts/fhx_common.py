"""What the scripts share: the repository root, the FMU fmu_build writes and the check that it
exists, and the constant-input signal fmpy is driven with (paper_experiment, paper_figures,
plant_day, sweep)."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_FMU = ROOT / "target" / "fmu" / "FoulingHeatExchanger.fmu"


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
