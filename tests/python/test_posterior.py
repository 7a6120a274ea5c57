"""The calibration's posterior (fhx.analysis.posterior): the adaptive importance sample recovers a
posterior known in closed form (a linear-Gaussian problem, no FMU), the band's shares follow the
parameters that move it, and on synthetic truth through the FMU the likelihood-ratio test keeps
the nominal mat of a plant that has it and rejects a mat twice as dense and 1.7x as conducting,
whose forecast band then holds the true energy lost."""

import math

import numpy as np
import pytest

from fhx.analysis import posterior, skill
from fhx.analysis.calibrate import fit
from fhx.analysis.ensemble import MEASURABLE, simulate


class LinearGaussian:
    """A least-squares problem with residuals A z - b inside a wide box: its posterior under a
    flat prior is normal with mean (A^T A)^-1 A^T b and covariance (A^T A)^-1 (times the
    likelihood scale)."""

    def __init__(self, a, b, lower, upper):
        self.a, self.b = np.asarray(a, float), np.asarray(b, float)
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.width = self.upper - self.lower
        self.runs = 0

    def residuals(self, z):
        return self.a @ np.asarray(z, float) - self.b

    def jacobian(self, z, central=False):
        return self.a

    def simulate_all(self, zs):
        self.runs += len(zs)
        return [np.asarray(z, float) for z in zs]

    def residuals_of(self, z):
        return self.residuals(z)


@pytest.mark.parametrize("scale", [1.0, 4.0])
def test_the_importance_sample_recovers_a_normal_posterior(scale):
    # two parameters strongly correlated (a ridge), as turbulence and the adhesion energy are
    a = np.array([[1.0, 1.0], [1.0, 1.05], [0.5, -0.2]]) * 20.0
    truth = np.array([0.3, -0.1])
    b = a @ truth + np.array([0.4, -0.3, 0.2])
    problem = LinearGaussian(a, b, [-2.0, -2.0], [2.0, 2.0])
    mean = np.linalg.solve(a.T @ a, a.T @ b)
    cov = scale * np.linalg.inv(a.T @ a)
    # start the sampler away from the mode: the stages must find it
    start = mean + 3.0 * np.sqrt(np.diag(cov))
    sample = posterior.importance_sample(problem, start, scale, 2000, np.random.default_rng(4))
    w, z = sample["weights"], sample["z"]
    assert problem.runs == 2000 and len(w) == 2000
    assert w.sum() == pytest.approx(1.0) and np.all(w >= 0.0)
    assert 1.0 / np.sum(w ** 2) > 300  # effective sample size
    sd = np.sqrt(np.diag(cov))
    np.testing.assert_allclose(w @ z, mean, atol=0.1 * sd.max())
    spread = (z - w @ z).T @ ((z - w @ z) * w[:, None])
    np.testing.assert_allclose(np.sqrt(np.diag(spread)), sd, rtol=0.1)
    assert spread[0, 1] / math.sqrt(spread[0, 0] * spread[1, 1]) == pytest.approx(
        cov[0, 1] / (sd[0] * sd[1]), abs=0.03)
    for i in range(2):
        low, high = posterior.weighted_quantiles(z[:, i], w, (0.025, 0.975))
        assert low == pytest.approx(mean[i] - 1.96 * sd[i], abs=0.15 * sd[i])
        assert high == pytest.approx(mean[i] + 1.96 * sd[i], abs=0.15 * sd[i])


def test_a_parameter_the_data_do_not_see_keeps_its_prior():
    """The second parameter changes no residual: its posterior is its uniform prior."""
    a = np.array([[10.0, 0.0], [5.0, 0.0]])
    problem = LinearGaussian(a, [1.0, 0.5], [-1.0, 0.0], [1.0, 3.0])
    sample = posterior.importance_sample(problem, np.array([0.1, 1.5]), 1.0, 1600,
                                         np.random.default_rng(2))
    q = posterior.weighted_quantiles(sample["z"][:, 1], sample["weights"], (0.025, 0.5, 0.975))
    assert q == pytest.approx([0.075, 1.5, 2.925], abs=0.12)
    assert sample["z"][:, 1].min() >= 0.0 and sample["z"][:, 1].max() <= 3.0


def test_a_parameter_its_range_bounds_rather_than_the_data_is_not_seen():
    """The nominal mat's test fits only what the data bound on both sides inside its range: a
    conductivity whose 95 % interval reaches past the range's lower end (another fiber size
    pushes it there) stays a prior, like one the data do not identify at all."""
    inside = {"identified": True, "low": 0.042, "high": 0.047, "range": [0.04, 0.15]}
    assert posterior.bounded_by_the_data(inside)
    assert not posterior.bounded_by_the_data({**inside, "low": 0.0342})
    assert not posterior.bounded_by_the_data({**inside, "high": 0.151})
    assert not posterior.bounded_by_the_data({**inside, "identified": False})


def test_resampling_follows_the_weights():
    post = {"names": ["a"], "values": [[1.0], [2.0], [3.0]], "weights": [0.5, 0.25, 0.25]}
    drawn = [s["a"] for s in posterior.resample(post, 400, seed=1)]
    assert drawn.count(1.0) == 200 and drawn.count(2.0) == 100 and drawn.count(3.0) == 100


def test_the_shares_of_the_band_follow_the_parameters_that_move_it():
    rng = np.random.default_rng(3)
    names = ["deposit_density", "deposit_conductivity", "removal_coefficient"]
    sets = [{"deposit_density": 10 ** rng.uniform(math.log10(50), math.log10(400)),
             "deposit_conductivity": 10 ** rng.uniform(math.log10(0.04), math.log10(0.15)),
             "removal_coefficient": 10 ** rng.uniform(math.log10(5e-6), math.log10(8e-5))}
            for _ in range(500)]
    # y goes as one over the mat's conductance: log-linear in density and conductivity, with
    # their variances (log10 widths 0.90 and 0.57) in the ratio 0.90^2 : 0.57^2
    y = np.array([-math.log10(s["deposit_density"] * s["deposit_conductivity"]) for s in sets])
    shares = posterior.band_shares(sets, names, y)
    assert shares["deposit_density"] + shares["deposit_conductivity"] == pytest.approx(1.0,
                                                                                        abs=3e-3)
    assert shares["deposit_density"] == pytest.approx(0.90 ** 2 / (0.90 ** 2 + 0.576 ** 2),
                                                      abs=0.06)
    assert abs(shares["removal_coefficient"]) < 0.02
    assert shares["not linear"] == pytest.approx(0.0, abs=1e-9)
    assert posterior.shares_text(shares).startswith("deposit_density 7")
    assert posterior.band_shares(sets, names, np.ones(500)) == {}
    # two parameters correlated in the posterior that move y against each other: each share
    # stays in [0, R^2] (LMG), where Pratt's measure gave +211 % and -129 %
    a = rng.standard_normal(500)
    x = np.column_stack([a, 0.9 * a + 0.2 * rng.standard_normal(500), rng.standard_normal(500)])
    y = x @ [2.0, -1.5, 0.3] + 0.1 * rng.standard_normal(500)
    own = posterior.lmg_shares(x - x.mean(axis=0), y - y.mean())
    assert np.all(own >= 0.0) and own.sum() == pytest.approx(0.98, abs=0.01)



def test_an_estimate_resting_on_a_parameter_the_data_do_not_identify_is_flagged():
    """A fitted parameter the calibration could not identify that carries most of a quantity's
    band makes the estimate's figure of it arbitrary; a prior (the nominal) does not."""
    calibration = {"parameters": {"removal_coefficient": {"identified": True},
                                  "deposit_conductivity": {"identified": False}}}
    rows = [{"parameter": "removal_coefficient", "shares": {"energy": 0.3, "mass": 0.9}},
            {"parameter": "deposit_conductivity", "shares": {"energy": 0.6, "mass": 0.05}},
            {"parameter": "deposit_density", "shares": {"energy": 0.08, "mass": 0.0}},
            {"parameter": "not linear", "shares": {"energy": 0.02, "mass": 0.05}}]
    assert posterior.unidentified_estimates(calibration, rows) == {
        "energy": (["deposit_conductivity"], 0.6)}
    calibration["parameters"]["deposit_conductivity"]["identified"] = True
    assert posterior.unidentified_estimates(calibration, rows) == {}


HISTORY_DAYS, AHEAD_DAYS = 14, 10
FIT = list(skill.FIT)


def mat_plant(fmu_path, model_description, mat: dict):
    """A 14-day history of skill's synthetic plant with the mat ``mat``, calibrated (turbulence
    and removal) with a 400-proposal posterior, forecast 10 days from today; and the truth's
    energy lost over those 10 days (kWh)."""
    from fhx.analysis.forecast import dust_free, forecast

    variables = {v.name: v for v in model_description.modelVariables}
    whole = skill.varying_exhaust(HISTORY_DAYS + AHEAD_DAYS, seed=5)
    today = HISTORY_DAYS * 24
    truth = {"fidelity": 0, **skill.TRUTH, **mat}
    outputs = list(MEASURABLE) + ["recovered_energy"]
    true = simulate(str(fmu_path), whole, truth, outputs)
    clean = simulate(str(fmu_path), dust_free(whole), truth, outputs)
    history = skill.part(whole, 0, today)
    measured, sigma = skill.measure({n: v[:today + 1] for n, v in true.items()}, history, 6)
    fitted = fit(str(fmu_path), history, measured, sigma, FIT, start=skill.START,
                 variables=variables)
    c = posterior.with_posterior(str(fmu_path), history, measured, sigma, fitted,
                                 variables=variables, proposals=400, seed=7)
    c = {k: v for k, v in c.items() if k not in ("fitted", "start_run")}
    future = skill.part(whole, today, len(whole.times) - 1)
    result = forecast(str(fmu_path), c, future, 60, 8, variables=variables)
    # what the fit at the nominal mat alone forecasts (the estimate's run)
    at_nominal = forecast(str(fmu_path), {k: v for k, v in fitted.items()
                                          if k not in ("fitted", "start_run")}, future, 2, 8)
    result["nominal_estimate"] = float(at_nominal["series"]["energy_lost_kWh"]["estimate"][-1])
    lost = (clean["recovered_energy"] - true["recovered_energy"]) / 3.6e6
    return c, result, float(lost[-1] - lost[today])


def band_at_horizon(result):
    energy = result["series"]["energy_lost_kWh"]
    return float(energy["percentiles"][2.5][-1]), float(energy["percentiles"][97.5][-1])


@pytest.fixture(scope="module")
def nominal_plant(fmu_path, model_description):
    return mat_plant(fmu_path, model_description, {})


def test_the_nominal_mat_is_kept_where_the_plant_has_it(nominal_plant):
    c, result, true_lost = nominal_plant
    post = c["posterior"]
    assert not post["nominal_test"]["rejected"], post["nominal_test"]
    assert post["roles"] == {"turbulence_intensity": "fitted", "removal_coefficient": "fitted",
                             "deposit_density": "prior", "deposit_conductivity": "prior"}
    assert post["summary"]["deposit_density"]["estimate"] == 150.0
    assert post["proposals"] == 400 and post["effective_sample_size"] > 50
    low, high = band_at_horizon(result)
    assert low <= true_lost <= high, (low, true_lost, high)
    assert result["series"]["energy_lost_kWh"]["estimate"][-1] == pytest.approx(true_lost,
                                                                                 rel=0.1)
    # the band says what it rests on: the mat's priors carry a share of it
    shares = {r["parameter"]: r["shares"]["energy_lost_kWh"] for r in result["band"]}
    assert shares["deposit_density"] + shares["deposit_conductivity"] > 0.3, shares
    assert not any("as known" in w for w in result["warnings"])
    # the priors carry the band, but the estimate's mat is the nominal the data do not reject,
    # not an arbitrary end of a valley: the estimate stands
    assert result["not_identified"] == {}, result["not_identified"]


def test_a_mat_the_data_reject_is_fitted_and_the_band_holds_the_truth(fmu_path,
                                                                      model_description):
    """The mat of skill's table (300 kg/m3, 0.12 W/(m K)) loses several times less heat per
    weighed gram than the nominal one: a forecast at the nominal mat misses by that factor with a
    band that does not hold the truth (+213 % in the skill table before the posterior)."""
    c, result, true_lost = mat_plant(fmu_path, model_description,
                                     {"deposit_density": 300.0, "deposit_conductivity": 0.12})
    test = c["posterior"]["nominal_test"]
    assert test["rejected"] and test["statistic"] > test["threshold"], test
    # the pressure drop sees the density (a denser mat is thinner: it narrows the passage less);
    # the heat hardly sees the conductivity of so thin a mat: it stays a prior
    assert test["not_identified"] == ["deposit_conductivity"], test
    assert set(c["parameters"]) == set(FIT) | {"deposit_density"}
    assert c["posterior"]["roles"]["deposit_conductivity"] == "prior"
    assert any(w.startswith("the data reject the nominal deposit_density 150") for w in
               c["warnings"])
    low, high = band_at_horizon(result)
    assert low <= true_lost <= high, (low, true_lost, high)
    # the nominal mat's forecast lies above the band: the band moved, not just widened
    assert high < result["nominal_estimate"], (high, result["nominal_estimate"])
    assert any("the data cannot identify deposit_conductivity" in w for w in c["warnings"])
    # the conductivity's prior carries most of the band, and the band says so
    shares = {r["parameter"]: r["shares"]["energy_lost_kWh"] for r in result["band"]}
    assert shares["deposit_conductivity"] > 0.5, shares
    # and the nominal conductivity beside a fitted density has no standing: the estimate's
    # figure is not identified, the forecast says so
    assert result["not_identified"]["energy_lost_kWh"] == ["deposit_conductivity"], result
    assert any(w.startswith("energy_lost_kWh at the horizon is not identified: the data cannot "
                            "identify deposit_conductivity") for w in result["warnings"])


def test_the_schedule_says_what_its_band_rests_on(fmu_path, nominal_plant, tmp_path, capsys):
    import csv
    import json

    from fhx.cli import main

    c = nominal_plant[0]
    path = tmp_path / "calibration.json"
    path.write_text(json.dumps(c), encoding="utf-8")
    assert main(["schedule", str(path), "--fmu", str(fmu_path), "--heat-price", "0.1",
                 "--electricity-price", "0.2", "--cleaning-cost", "0.4", "--horizon", "4",
                 "--samples", "12", "--workers", "0", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert ("the band rests on the fitted turbulence_intensity, removal_coefficient and the "
            "priors of deposit_density, deposit_conductivity") in out
    assert "shares of the variance of the plan's cost per day: " in out
    with open(tmp_path / "schedule_band.csv", newline="", encoding="utf-8") as f:
        rows = {r["parameter"]: r for r in csv.DictReader(f)}
    assert list(rows) == ["turbulence_intensity", "removal_coefficient", "deposit_density",
                          "deposit_conductivity", "not linear"]
    assert rows["deposit_density"]["role"] == "prior"
    assert float(rows["deposit_density"]["estimate"]) == 150.0
    low, high = (float(rows["deposit_density"][k]) for k in ("posterior_p2.5",
                                                             "posterior_p97.5"))
    assert 50.0 <= low < 150.0 < high <= 400.0
    shares = [float(r["share_cost_per_day"]) for r in rows.values()]
    # Pratt's shares add up to the regression's R^2; "not linear" is the rest
    assert sum(shares) == pytest.approx(1.0, abs=1e-4) and shares[-1] >= 0.0  # 6 digits
