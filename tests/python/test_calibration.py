"""Calibration on synthetic truth: histories the FMU generates with known parameters and realistic
noise (1 % on heat, 2 Pa on pressure drop, the deposit weighed at each cleaning to 3 %, three weeks
of varying exhaust), fitted from a start away from the truth (fhx.analysis.calibrate, level 0)."""

import numpy as np
import pytest

from fhx.analysis import skill
from fhx.analysis.calibrate import Z95, covariance, fit, sigma_values
from fhx.analysis.ensemble import MEASURABLE, History, run_many, simulate
from fhx.analysis.skill import START, TRUTH

CLEANING_DAYS = (1, 3, 7, 14, 21)  # intervals of 1, 2, 4, 7, 7 days: points along the approach


def varying_exhaust(days: int, seed: int) -> History:
    """Hourly rows of a dryer's exhaust (fhx.analysis.skill's synthetic plant: a daily swing of
    velocity and temperature, dust over 3.5 days, sensor noise), cleanings at CLEANING_DAYS."""
    return skill.varying_exhaust(days, seed, CLEANING_DAYS)


def measure(fmu, history: History, seed: int, weighed=True):
    """The truth's outputs with noise, and their sigmas: heat 1 %, pressure drop 2 Pa, the deposit
    weighed to 3 % in each cleaning row (before the cleaning)."""
    true = simulate(fmu, history, {"fidelity": 0, **TRUTH}, MEASURABLE)
    return skill.measure(true, history, seed, weighed)


@pytest.fixture(scope="module")
def three_weeks(fmu_path):
    history = varying_exhaust(21, seed=1)
    measured, sigma = measure(fmu_path, history, seed=2)
    return history, measured, sigma


def assert_inside(calibration, names):
    for name in names:
        p = calibration["parameters"][name]
        assert p["identified"], (name, calibration["warnings"])
        assert p["low"] < TRUTH[name] < p["high"], (name, p)
        assert p["low"] < p["estimate"] < p["high"]


def test_fit_recovers_the_truth_inside_its_interval(fmu_path, three_weeks):
    history, measured, sigma = three_weeks
    names = ["turbulence_intensity", "removal_coefficient"]
    c = fit(fmu_path, history, measured, sigma, names, start=START)
    assert c["warnings"] == []
    assert_inside(c, names)
    # five weighings pin both: intervals of +-1 % (turbulence) and +-12 % (removal), measured
    for name in names:
        p = c["parameters"][name]
        assert p["high"] / p["low"] < 1.4, p
        assert p["estimate"] == pytest.approx(TRUTH[name], rel=0.08)
    # the noise was drawn with the sigmas given: chi-square per degree of freedom near 1
    assert 0.85 < c["residuals"]["reduced_chi_square"] < 1.2
    assert c["residuals"]["chi_square"] < 0.6 * c["residuals"]["chi_square_start"]
    # the right model with the right noise passes its adequacy tests
    assert c["adequacy"]["adequate"], c["adequacy"]["reasons"]
    corr = np.array(c["correlation"]["matrix"])
    assert corr == pytest.approx(corr.T)
    assert np.diag(corr) == pytest.approx(1.0)


def test_a_confounded_pair_is_reported_and_the_rest_still_recovered(fmu_path, three_weeks):
    """Turbulence and the separation adhesion energy both move the sticking tail: from deposits
    and heat alone only their combination is seen."""
    history, measured, sigma = three_weeks
    names = list(TRUTH)
    c = fit(fmu_path, history, measured, sigma, names, start=START)
    corr = c["correlation"]["matrix"][0][1]
    assert corr < -0.95
    assert any("turbulence_intensity and separation_adhesion_energy are strongly correlated" in w
               for w in c["warnings"])
    assert_inside(c, ["removal_coefficient"])
    # and the pair's combination is right: the fitted run reproduces the weighed deposits
    weighed = np.isfinite(measured["deposited_mass"])
    assert c["fitted"]["deposited_mass"][weighed] == pytest.approx(
        measured["deposited_mass"][weighed], rel=0.06)


def test_without_weighings_a_short_history_cannot_identify_the_removal(fmu_path):
    """Three days of heat (1 %) and pressure drop (2 Pa) only: the deposit's rise narrows the
    passage enough for the pressure drop to bound the deposition (turbulence, a wide interval
    holding the truth), but nothing in three days shows how fast it would level off: the removal
    is not identified and no interval is printed."""
    history = varying_exhaust(3, seed=3)
    measured, sigma = measure(fmu_path, history, seed=4, weighed=False)
    c = fit(fmu_path, history, measured, sigma, ["turbulence_intensity", "removal_coefficient"],
            start=START)
    assert not c["identified"]
    p = c["parameters"]["removal_coefficient"]
    assert not p["identified"] and p["low"] is None and p["high"] is None
    assert any("cannot identify removal_coefficient" in w for w in p["warnings"])
    t = c["parameters"]["turbulence_intensity"]
    assert t["low"] < TRUTH["turbulence_intensity"] < t["high"]
    # far wider than with weighings (+-1 %): 1.83x since the pressure drop doubled (Robinson and
    # Briggs' factor 4, 2026-12-18: the same 2-Pa noise on a rise twice as large)
    assert t["high"] / t["low"] > 1.5


def test_a_dust_free_history_gives_a_singular_jacobian(fmu_path):
    history = varying_exhaust(2, seed=5)
    history.inputs["dust_concentration"][:] = 0.0
    measured, sigma = measure(fmu_path, history, seed=6, weighed=False)
    c = fit(fmu_path, history, measured, sigma, ["turbulence_intensity"], start=START)
    assert c["warnings"] == ["the data cannot identify turbulence_intensity: no measured output "
                             "changes with it (singular Jacobian)"]
    assert c["parameters"]["turbulence_intensity"]["low"] is None


def test_covariance_of_a_linear_model():
    """(J^T J)^-1 for a diagonal and a rank-deficient Jacobian; ranges scale it exactly."""
    jac = np.array([[2.0, 0.0], [0.0, 0.5], [0.0, 0.0]])
    cov, null = covariance(jac, np.array([1.0, 10.0]))
    assert null == []
    assert cov == pytest.approx(np.diag([0.25, 4.0]))
    cov, null = covariance(np.array([[1.0, 2.0], [2.0, 4.0]]), np.array([1.0, 1.0]))
    assert len(null) == 1 and np.isnan(cov).all()
    assert abs(null[0] @ np.array([1.0, 2.0])) < 1e-12  # the unseen direction: J v = 0


def test_sigma_specifications():
    values = np.array([100.0, np.nan, 50.0])
    assert sigma_values(values, "2%")[[0, 2]] == pytest.approx([2.0, 1.0])
    assert sigma_values(values, "0.5", factor=1000.0)[[0, 2]] == pytest.approx([500.0, 500.0])
    for bad in ("x", "0", "-1%"):
        with pytest.raises(ValueError):
            sigma_values(values, bad)
    # a relative sigma never falls below its floor; without one a zero value is refused by cell
    zeros = np.array([0.0, 200.0])
    assert sigma_values(zeros, "5%", floor=1.0).tolist() == [1.0, 10.0]
    with pytest.raises(ValueError, match=r"^a.csv line 7, column m\[g\]: sigma '5%' gives the "
                                         r"uncertainty 0 to the value 0"):
        sigma_values(zeros, "5%", column="m[g]", lines=["line 7", "line 8"], source="a.csv")
    assert Z95 == pytest.approx(1.96, abs=1e-3)


def test_runs_and_fits_on_dask_equal_the_serial_ones(fmu_path):
    from fhx.analysis.ensemble import close_client, dask_client

    history = varying_exhaust(3, seed=7)
    sets = [{"turbulence_intensity": ti, "removal_coefficient": b}
            for ti in (0.1, 0.2) for b in (1e-5, 4e-5)]
    serial = run_many(fmu_path, history, sets, ["deposited_mass", "recovered_heat"])
    measured, sigma = measure(fmu_path, history, seed=10)
    names = ["turbulence_intensity"]
    serial_fit = fit(fmu_path, history, measured, sigma, names, start=START)
    client = dask_client(workers=2)
    try:
        parallel = run_many(fmu_path, history, sets, ["deposited_mass", "recovered_heat"],
                            client=client)
        # a whole fit: dozens of run_many calls scattering the same history (this hung once)
        parallel_fit = fit(fmu_path, history, measured, sigma, names, start=START,
                           client=client)
    finally:
        close_client(client)
    assert parallel_fit["parameters"] == serial_fit["parameters"]
    assert parallel_fit["optimizer"]["runs"] == serial_fit["optimizer"]["runs"] > 10
    for a, b in zip(serial, parallel):
        for name in a:
            np.testing.assert_array_equal(a[name], b[name])
    # and the runs differ: the parameters reached the FMU
    assert len({s["deposited_mass"][-1] for s in serial}) == 4


def write_measured_csv(path, history, measured):
    skill.write_measured_csv(path, history, measured)


def test_fhx_calibrate_and_forecast_on_a_plant_csv(fmu_path, three_weeks, tmp_path, capsys):
    import json

    from fhx.cli import main

    history, measured, _ = three_weeks
    csv_path = tmp_path / "measured.csv"
    write_measured_csv(csv_path, history, measured)
    out = tmp_path / "out"
    status = main(["calibrate", str(csv_path), "--fmu", str(fmu_path), "--fit",
                   "turbulence_intensity", "removal_coefficient", "--sigma", "deposited_mass=3%",
                   "--start", "turbulence_intensity=0.25", "--start", "removal_coefficient=6e-5",
                   "--proposals", "160", "--workers", "0", "--out", str(out)])
    assert status == 0
    c = json.loads((out / "calibration.json").read_text())
    assert_inside(c, ["turbulence_intensity", "removal_coefficient"])
    # the posterior the forecast draws from: the fitted two and the mat's priors
    assert c["posterior"]["proposals"] == 160 and len(c["posterior"]["weights"]) == 160
    assert c["posterior"]["roles"] == {"turbulence_intensity": "fitted",
                                       "removal_coefficient": "fitted",
                                       "deposit_density": "prior",
                                       "deposit_conductivity": "prior"}
    assert set(c["residuals"]["outputs"]) == {"recovered_heat", "pressure_drop", "deposited_mass"}
    assert c["residuals"]["outputs"]["deposited_mass"]["count"] == len(CLEANING_DAYS)
    assert (out / "calibration.png").stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "turbulence_intensity" in printed and "band (posterior: 160 runs of the history" in printed

    status = main(["forecast", str(out / "calibration.json"), "--fmu", str(fmu_path), "--days",
                   "8", "--step-hours", "12", "--samples", "8", "--workers", "0", "--out",
                   str(out)])
    assert status == 0
    import csv

    with open(out / "forecast.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[:5] == ["time_h", "days_from_today", "part", "band_trustworthy",
                                 "deposited_mass_g_estimate"]
    parts = [r["part"] for r in rows]
    history_rows = len(history.times)
    assert parts == ["history"] * history_rows + ["forecast"] * 17  # 8 days, 12-hourly
    today = rows[history_rows - 1], rows[history_rows]
    assert today[0]["days_from_today"] == today[1]["days_from_today"] == "0"
    assert today[0]["deposited_mass_g_estimate"] == today[1]["deposited_mass_g_estimate"]
    assert float(today[1]["deposited_mass_g_estimate"]) == pytest.approx(
        c["end"]["outputs"]["deposited_mass"] * 1e3, rel=1e-5)
    assert {r["band_trustworthy"] for r in rows} == {"1"}
    assert (out / "forecast.png").is_file()
    assert main(["forecast", str(out / "calibration.json"), "--fmu", str(fmu_path), "--days",
                 "8", "--step-hours", "12", "--samples", "8", "--workers", "0", "--from-clean",
                 "--out", str(out)]) == 0
    lines = (out / "forecast.csv").read_text(encoding="utf-8").splitlines()
    assert len(lines) == 1 + 17 and lines[1].startswith("0,0,forecast,1,0,")


@pytest.mark.parametrize("args, message", [
    (["--sigma", "heat=1%"], "--sigma heat: not a measurable output"),
    (["--fit", "fidelity"], "cannot fit fidelity: only real parameters can be fitted"),
    (["--fit", "no_such_thing"], "cannot fit no_such_thing"),
    (["--sigma", "pressure_drop=abc"], "sigma 'abc' is not a number"),
    (["--proposals", "7"], "--proposals 7: 0 (no posterior) or at least 40"),
])
def test_fhx_calibrate_refuses_misuse_in_one_line(fmu_path, tmp_path, capsys, args, message):
    from fhx.cli import main

    history = varying_exhaust(1, seed=8)
    measured, _ = measure(fmu_path, history, seed=9)
    csv_path = tmp_path / "measured.csv"
    write_measured_csv(csv_path, history, measured)
    status = main(["calibrate", str(csv_path), "--fmu", str(fmu_path), "--workers", "0",
                   "--out", str(tmp_path)] + args)
    assert status == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fhx calibrate: error: ") and message in err[0], err


def test_a_parameter_without_a_finite_range_is_refused():
    """A parameter with no documented range is fitted inside its declared min/max: an
    unbounded one (max inf) has nothing to fit or draw inside, and is refused by name."""
    from types import SimpleNamespace

    from fhx.analysis.uncertain import UNCERTAIN, uncertain_of

    bounded = SimpleNamespace(min=0.0, max=2.0)
    assert (uncertain_of("x", bounded).low, uncertain_of("x", bounded).high) == (0.0, 2.0)
    for bad in (SimpleNamespace(min=0.0, max=float("inf")), SimpleNamespace(min=1.0, max=1.0),
                SimpleNamespace(min=None, max=2.0)):
        with pytest.raises(KeyError):
            uncertain_of("x", bad)
    # a log-scale edge far outside the range stays finite
    assert uncertain_of("turbulence_intensity").from_fit(1e4) == 1e300
    assert UNCERTAIN["turbulence_intensity"].from_fit(-1e4) == 1e-300


def test_a_relative_sigma_of_the_fitted_run_removes_the_bias_of_the_measured_one(fmu_path):
    """Weights from a relative sigma of the *measured* value pull a fit low by about twice the
    squared fraction (a value noise put low weighs more); taken of the fitted run's value
    (calibrate.reweighted) they do not. Antithetic noise (+e and -e on the same truth) cancels
    everything of odd order, so the mean of the two fits shows the bias: 5 % heat noise, 14 days
    at 1.5 m/s, heat alone, the mat's conductivity (0.08 W/(m K) true) fitted."""
    from fhx.analysis.calibrate import reweighted

    history = skill.at_speed(varying_exhaust(14, seed=11), 0.5)
    truth = {**TRUTH, "deposit_conductivity": 0.08}
    fixed = {n: v for n, v in truth.items() if n != "deposit_conductivity"}
    true = simulate(fmu_path, history, {"fidelity": 0, **truth}, MEASURABLE)["recovered_heat"]
    noise = np.random.default_rng(12).standard_normal(len(true))
    shifts = {"measured": [], "fitted run": []}
    conductivity = {"measured": [], "fitted run": []}
    for sign in (1.0, -1.0):
        measured = {"recovered_heat": true * (1.0 + sign * 0.05 * noise)}
        sigma = {"recovered_heat": sigma_values(measured["recovered_heat"], "5%")}
        c = fit(fmu_path, history, measured, sigma, ["deposit_conductivity"], fixed=fixed,
                start={"deposit_conductivity": 0.06})
        first_run = c["fitted"]["recovered_heat"]
        for key, calibration in (("measured", c), ("fitted run", None)):
            if calibration is None:
                calibration, weights = reweighted(fmu_path, history, measured, sigma,
                                                  {"recovered_heat": (0.05, 10.0)}, c)
                # the refit's sigma: 5 % of the first fit's heat (above the 10-W floor)
                assert weights["recovered_heat"] == pytest.approx(0.05 * first_run, rel=1e-12)
                assert calibration["relative_sigma"] == {
                    "recovered_heat": {"fraction": 0.05, "floor": 10.0, "of": "the fitted run"}}
                assert calibration["optimizer"]["runs"] > c["optimizer"]["runs"]
            shifts[key].append(np.mean(calibration["fitted"]["recovered_heat"] / true) - 1.0)
            conductivity[key].append(calibration["parameters"]["deposit_conductivity"]["estimate"])
    biased, unbiased = np.mean(shifts["measured"]), np.mean(shifts["fitted run"])
    # 2 c^2 = 5e-3 for a free level; the fit moves the heat as the mat's conductance can
    assert -6e-3 < biased < -2e-3, shifts
    assert abs(unbiased) < 0.1 * abs(biased), shifts
    # what it does to the mat: 15 % low from the measured values' weights, the truth from the
    # fitted run's (measured: 0.0677 and 0.0808 W/(m K))
    assert np.mean(conductivity["measured"]) < 0.9 * 0.08, conductivity
    assert np.mean(conductivity["fitted run"]) == pytest.approx(0.08, rel=0.03), conductivity
