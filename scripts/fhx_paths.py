"""Where the scripts find things: the repository root, the FMU fmu_build writes, and the check
that it exists (shared by paper_experiment, paper_figures, plant_day and sweep)."""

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
