"""Numerical stability at the extremes through fmpy (issue 4): a representative subset of
tests/extremes.rs, driven by a real host. Step sizes from 1e-6 s to the whole 5-h experiment in one
doStep, no flow, no temperature difference, and a year in 1-h steps without removal until the fin
passage blocks, with the warning status and its log message reaching the host. Every fidelity level
runs at least once (level 2 small: 2 size bins, 4 trajectories per Stokes point).

Tolerances as in tests/extremes.rs: deposit 1e-9 relative (Kern-Seaton is exact in the step),
recovered energy 1e-8 relative up to the 5-h span (Simpson's rule on the exact deposit trajectory).
"""

import math

import numpy as np
import pytest
from fmpy import calloc, free, simulate_fmu
from fmpy.fmi2 import (
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from conftest import PAPER_INPUTS, STEP, STOP_TIME, Slave, constant_input

FIVE_HOURS = STOP_TIME
YEAR = 365 * 86400.0
WATCHED = [
    "deposited_mass",
    "deposited_mass_center",
    "deposited_mass_edge",
    "recovered_heat",
    "recovered_energy",
    "gas_outlet_temperature",
    "cold_air_outlet_temperature",
    "pressure_drop",
    "blocked_fraction",
    "deposit_thickness",
    "effectiveness",
]
LEVEL_2_SMALL = {"size_bins": 2, "trajectory_count": 4}


def level_parameters(level):
    return {"fidelity": level, **(LEVEL_2_SMALL if level == 2 else {})}


class Host:
    """An FMU2Slave that records what the FMU logs (status, category, message) and the status of
    every FMI call (fmpy's call logger), so warnings are visible to the test."""

    def __init__(self, md, unzipdir, vrs, name):
        self.slave = Slave(md, unzipdir, vrs, name)
        self.log = []
        self.calls = []
        self.slave.fmu.fmiCallLogger = self.calls.append

        def logger(component, instance_name, status, category, message):
            # the FMU escapes % as %% (hosts printf the message), so no variadic proxy is needed
            self.log.append((status, category.decode(), message.decode().replace("%%", "%")))

        # Kept on self: ctypes callbacks must outlive the instance. Not through fmpy's
        # addLoggerProxy: the proxy keeps this logger in a process-wide pointer that outlives the
        # host, and the next fmpy instance with default callbacks that logs calls freed memory.
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.slave.fmu.instantiate(callbacks=self.callbacks)


@pytest.fixture
def make_host(model_description, unzipdir, vrs):
    made = []

    def make(name="extremes"):
        host = Host(model_description, unzipdir, vrs, name)
        made.append(host)
        return host

    yield make
    for host in made:
        host.slave.free()


def start(make_host, level=0, reals=None, integers=None, booleans=None):
    host = make_host(f"level{level}")
    fmu, vrs = host.slave.fmu, host.slave.vrs
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    host.slave.set(
        reals={**PAPER_INPUTS, **(reals or {})},
        integers={**level_parameters(level), **(integers or {})},
    )
    for name, value in (booleans or {}).items():
        fmu.setBoolean([vrs[name]], [value])
    fmu.exitInitializationMode()
    host.slave.time = 0.0
    return host


def outputs(host):
    return dict(zip(WATCHED, host.slave.reals(WATCHED)))


def assert_finite(values):
    for name, value in values.items():
        assert math.isfinite(value), f"{name} = {value}"
    assert values["deposited_mass"] >= 0.0


@pytest.mark.parametrize("level", [0, 1, 2])
def test_five_hours_in_one_step_agrees_with_minute_steps(make_host, level):
    one = start(make_host, level)
    one.slave.step(FIVE_HOURS)
    fine = start(make_host, level)
    fine.slave.run(int(FIVE_HOURS / STEP), ["deposited_mass"], STEP)
    a, b = outputs(one), outputs(fine)
    assert_finite(a)
    assert a["deposited_mass"] > 0.0
    assert a["deposited_mass"] == pytest.approx(b["deposited_mass"], rel=1e-9)
    assert a["recovered_energy"] == pytest.approx(b["recovered_energy"], rel=1e-8)
    assert a["recovered_heat"] == pytest.approx(b["recovered_heat"], rel=1e-9)
    assert all(" -> OK" in c for c in one.calls if c.startswith("fmi2DoStep"))


def test_simulate_fmu_with_one_communication_step_of_five_hours(fmu_path):
    inputs = constant_input({k: PAPER_INPUTS[k] for k in ("gas_velocity", "gas_temperature")})

    def simulate(interval):
        return simulate_fmu(
            str(fmu_path),
            start_time=0.0,
            stop_time=FIVE_HOURS,
            output_interval=interval,
            input=inputs,
            output=["deposited_mass", "recovered_energy"],
        )

    one, fine = simulate(FIVE_HOURS), simulate(STEP)
    assert len(one) == 2
    assert one["deposited_mass"][-1] == pytest.approx(fine["deposited_mass"][-1], rel=1e-9)
    assert one["recovered_energy"][-1] == pytest.approx(fine["recovered_energy"][-1], rel=1e-8)


def test_microsecond_and_megasecond_steps(make_host):
    tiny = start(make_host, 1)
    tiny.slave.run(1000, ["deposited_mass"], 1e-6)
    milli = start(make_host, 1)
    milli.slave.step(1e-3)
    a, b = outputs(tiny), outputs(milli)
    assert a["deposited_mass"] > 0.0
    assert a["deposited_mass"] == pytest.approx(b["deposited_mass"], rel=1e-9)
    assert a["recovered_energy"] == pytest.approx(b["recovered_energy"], rel=1e-9)

    huge = start(make_host, 0)
    huge.slave.step(1e6)
    values = outputs(huge)
    assert_finite(values)
    assert 0.0 < values["blocked_fraction"] < 1.0


@pytest.mark.parametrize("level", [0, 1])
def test_no_gas_flow_means_no_heat_no_deposit_no_nan(make_host, level):
    host = start(make_host, level, reals={"gas_velocity": 0.0})
    host.slave.step(FIVE_HOURS)
    values = outputs(host)
    assert_finite(values)
    assert values["recovered_heat"] == 0.0
    assert values["recovered_energy"] == 0.0
    assert values["deposited_mass"] == 0.0
    assert values["pressure_drop"] == 0.0
    assert values["gas_outlet_temperature"] == PAPER_INPUTS["gas_temperature"]


@pytest.mark.parametrize("gas_temperature", [293.15, 283.15])
def test_no_temperature_difference_or_a_colder_exhaust_carries_no_heat(make_host, gas_temperature):
    # A gravity heat pipe is a thermal diode: no heat unless the exhaust is the hotter stream.
    host = start(make_host, 2, reals={"gas_temperature": gas_temperature})
    host.slave.step(FIVE_HOURS)
    values = outputs(host)
    assert_finite(values)
    assert values["recovered_heat"] == 0.0
    assert values["recovered_energy"] == 0.0
    assert values["effectiveness"] == 0.0
    assert values["cold_air_outlet_temperature"] == PAPER_INPUTS["cold_air_temperature"]
    assert values["deposited_mass"] > 0.0, "fouling does not need heat"


def test_a_year_without_removal_blocks_the_passage_and_warns_once_per_zone(make_host):
    host = start(make_host, 0, booleans={"deposit_removal": False})
    steps = int(YEAR / 3600.0)
    names = ["deposited_mass", "blocked_fraction", "pressure_drop", "deposit_thickness"]
    rows = host.slave.run(steps, names, 3600.0)
    mass, blocked, dp, thickness = rows.T
    assert np.all(np.isfinite(rows))
    assert np.all(np.diff(mass) >= 0.0), "removal off: the deposit never shrinks"
    assert blocked[-1] == 1.0
    assert np.all(blocked <= 1.0) and np.all(thickness <= thickness[-1])
    assert np.all(dp > 0.0) and dp[-1] < 100.0 * dp[0], "pressure drop finite and bounded"

    # Level 0 stores every row: the front row's central windward gap closes first, the rows
    # behind it later (the dust reaching them depleted); each zone is reported once, zones that
    # close in the same step in one message.
    warned = [c for c in host.calls if c.startswith("fmi2DoStep") and c.endswith("-> WARNING")]
    messages = [m for m in host.log if "blocked the fin passage" in m[2]]
    assert len(messages) == len(warned) >= 2, host.log
    assert all(s == 1 and c == "logStatusWarning" for s, c, _ in messages)
    front = messages[0][2]
    assert "central windward, row 1" in front and "row 2" not in front, front
    reported = [m[2].count(f"central windward, row {r};") + m[2].count(f"central windward, row {r} at")
                for m in messages for r in range(1, 5)]
    assert sum(reported) == 4 and max(reported) == 1, [m[2] for m in messages]
    # The step that blocked the front row is the one that first shows blocked_fraction = 1.
    first = int(np.argmax(blocked >= 1.0))
    assert f"t = {(first + 1) * 3600} s" in front, front
