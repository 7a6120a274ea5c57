"""A full fmpy run of the FMU for a leak check under valgrind (not a pytest module):

    PYTHONMALLOC=malloc valgrind --leak-check=full --show-leak-kinds=definite \\
        --log-file=/tmp/valgrind_fmpy.log .venv/bin/python tests/python/leak_run.py [CYCLES]

It simulates the cross-host scenario with fmpy.simulate_fmu, then instantiates, initializes,
steps, saves/restores/serializes FMU states, resets and frees FMU2Slave instances CYCLES times
(default 50). In the log, "definitely lost" with a stack through libFoulingHeatExchanger.so or
FoulingHeatExchanger.so would be the FMU's; the interpreter's own records have none.
"""

import sys
from pathlib import Path

from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parents[2]
FMU = ROOT / "target" / "fmu" / "FoulingHeatExchanger.fmu"
sys.path.insert(0, str(Path(__file__).parent))
from test_hosts import STEP, STOP, scenario_signal  # noqa: E402


def main(cycles: int) -> None:
    md = read_model_description(str(FMU))
    result = simulate_fmu(str(FMU), stop_time=STOP, output_interval=STEP, input=scenario_signal())
    print("simulate_fmu:", len(result), "rows, deposited_mass", result["deposited_mass"][-1])
    unzipdir = extract(str(FMU))
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    for i in range(cycles):
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"leak{i}")
        fmu.instantiate(loggingOn=(i % 2 == 0))
        for run in range(2):
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.setReal([vrs["gas_velocity"]], [3.0 + i % 5])
            fmu.exitInitializationMode()
            t = 0.0
            for _ in range(5):
                fmu.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
                t += STEP
            state = fmu.getFMUstate()
            data = fmu.serializeFMUstate(state)
            restored = fmu.deSerializeFMUstate(data)
            fmu.setFMUstate(restored)
            fmu.freeFMUstate(restored)
            fmu.freeFMUstate(state)
            try:
                fmu.doStep(currentCommunicationPoint=t + 1.0, communicationStepSize=STEP)
            except Exception:
                pass  # refused on purpose: an error path with a log line
            fmu.terminate()
            if run == 0:
                fmu.reset()
        fmu.freeInstance()
    print("cycles:", cycles)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 50)
