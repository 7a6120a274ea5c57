"""The paper's 5-hour experiment through fmpy.simulate_fmu: the trends the model must show."""

import numpy as np
import pytest
from fmpy import simulate_fmu

from conftest import PAPER_INPUTS, STEP, STOP_TIME, constant_input


def simulate(fmu_path, start_values=None):
    return simulate_fmu(
        str(fmu_path),
        start_time=0.0,
        stop_time=STOP_TIME,
        output_interval=STEP,
        input=constant_input(
            {k: PAPER_INPUTS[k] for k in ("gas_velocity", "gas_temperature")}
        ),
        start_values=start_values or {},
    )


@pytest.fixture(scope="module")
def rectangular(fmu_path):
    return simulate(fmu_path)


@pytest.fixture(scope="module")
def h_fin(fmu_path):
    return simulate(fmu_path, {"fin_type": 2})


def test_the_run_covers_five_hours_in_one_minute_steps(rectangular):
    t = rectangular["time"]
    assert t[0] == 0.0
    assert t[-1] == pytest.approx(STOP_TIME)
    assert np.allclose(np.diff(t), STEP)


def test_deposit_grows(rectangular):
    m = rectangular["deposited_mass"]
    assert np.all(np.isfinite(m))
    # non-decreasing, up to round-off of the exact Kern-Seaton update
    assert np.all(np.diff(m) >= -1e-12 * m[-1])
    assert m[-1] > 0.0


def test_recovered_heat_is_positive_and_declines_as_fouling_grows(rectangular):
    q = rectangular["recovered_heat"]
    assert np.all(q > 0.0)
    assert q[-1] < q[0]


def test_h_fin_deposits_less_than_rectangular_fin(rectangular, h_fin):
    assert h_fin["deposited_mass"][-1] < rectangular["deposited_mass"][-1]


def test_deposit_concentrates_on_the_central_windward_zone(rectangular):
    assert rectangular["deposited_mass_center"][-1] > rectangular["deposited_mass_edge"][-1]
