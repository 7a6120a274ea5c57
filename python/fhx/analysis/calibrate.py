"""fhx calibrate: fit the FMU's uncertain parameters to a measured history, and say whether the
model fits it at all.

    fhx calibrate MEASURED.csv [--fit NAME ...] [--fidelity N] [--sigma NAME=VALUE ...]
                  [--sigma-floor NAME=VALUE ...] [--set NAME=VALUE ...] [--start NAME=VALUE ...]
                  [--scenes auto | --scenes NAME=VALUE,...]
                  [--scheduler ADDRESS | --workers N] [--out DIR]

MEASURED.csv holds the inputs as `fhx run` reads them (a time column, input columns with optional
units such as gas_temperature[degC]) and any of the measured outputs recovered_heat,
gas_outlet_temperature, cold_air_outlet_temperature, pressure_drop and deposited_mass, also with
units (recovered_heat[kW], deposited_mass[g]); an empty cell is "not measured at that row" (a
deposit weighed at a cleaning: in the row whose cleaning is 1, it is the deposit before the
cleaning). Each measured value is weighted by its uncertainty: `--sigma NAME=VALUE` in the unit of
that column, or `NAME=VALUE%` relative to each value but never below the column's floor
(`--sigma-floor NAME=VALUE` in the column's unit; defaults below, DEFAULT_SIGMA and SIGMA_FLOOR).
A relative sigma is taken of the measured value for the first fit and the scene ranking, then of
the fitted run's value for a refit from the optimum (:func:`reweighted`: the measured value's
noise would bias the fit low).

The named parameters (default: turbulence_intensity, separation_adhesion_energy,
removal_coefficient) are fitted by weighted least squares through the FMU (scipy's
least_squares, trust-region reflective, inside each parameter's plausible range, on its scale).
The finite-difference Jacobian's runs go to Dask with --scheduler, --workers N or at fidelity 2;
at levels 0 and 1 a run takes milliseconds and Dask's overhead would not pay: they go to a pool
of one process per core (fhx.analysis.ensemble.ProcessPool; --workers 0: this process). The 95 % intervals
come from the covariance at the optimum (linearized, scaled by the reduced chi-square when it
exceeds 1). When the data cannot identify a parameter — a singular Jacobian, an interval
wider than its range or covering 90 % of it, an estimate pinned at a bound — the output says so
instead of a confident number. Whether the model fits the data at all is tested at the optimum
(chi-square of all values and of each output, runs of residual signs: fhx.analysis.adequacy);
fhx forecast and fhx schedule refuse a misfit unless told to accept it.

``--scenes auto`` fits in every combination of the plant's scene switches (PLANT_SCENES: gravity
settling, fin type; those --set does not fix), ``--scenes NAME=VALUE,...`` in the values named
(each added to its switch's default), and keeps the scene the data demand (SCENE_CRITERION).

Writes DIR/calibration.json (per parameter estimate, low, high, identified, warnings; the
correlation matrix; the residual summary; the adequacy tests; the covariance for `fhx forecast`;
the history and the fitted run's last row, where forecasts go on from; with --scenes the table)
and DIR/calibration.png (measured against fitted, per measured output).
"""

import json
import math
import sys
from dataclasses import dataclass

import numpy as np

from fhx.analysis.adequacy import assess, leverages
from fhx.analysis.ensemble import History, MEASURABLE, add_dask_arguments, run_many
from fhx.analysis.posterior import (
    MIN_PROPOSALS,
    PROPOSALS,
    STAGES,
    posterior_text,
    with_posterior,
)
from fhx.analysis.uncertain import DEFAULT_FIT, uncertain_of

HELP = "fit parameters to a measured history by weighted least squares through the FMU"

# Measurement uncertainty (1 sigma) when --sigma does not give one: "%" relative to each value,
# else absolute in the FMU's unit. Typical plant instruments: heat from a flow and a temperature
# difference 1 %, a thermocouple 0.5 K, a differential-pressure cell 2 Pa, a weighing 5 %.
DEFAULT_SIGMA = {
    "recovered_heat": "1%",
    "gas_outlet_temperature": "0.5",
    "cold_air_outlet_temperature": "0.5",
    "pressure_drop": "2",
    "deposited_mass": "5%",
}
# The smallest uncertainty a relative sigma gives (FMU unit; --sigma-floor NAME=VALUE in the
# column's unit): a relative uncertainty vanishes with the value, an instrument's does not. A heat
# meter's last digit (0.01 kW), a thermocouple's resolution (0.1 K), a pressure cell's zero
# (0.5 Pa), a scale's resolution for the deposit (0.1 g).
SIGMA_FLOOR = {
    "recovered_heat": 10.0,
    "gas_outlet_temperature": 0.1,
    "cold_air_outlet_temperature": 0.1,
    "pressure_drop": 0.5,
    "deposited_mass": 1e-4,
}
Z95 = 1.959963984540054  # two-sided 95 % quantile of the normal distribution
SINGULAR_RCOND = 1e-6  # singular value / largest (columns scaled by the range) below which a
# direction of the parameters is not seen by the data
STRONG_CORRELATION = 0.95
SPANNING = 0.9  # a 95 % interval covering this share of the range (fit coordinates), or wider
# than the whole range, identifies nothing


class CalibrationError(ValueError):
    """The inputs of a calibration are inconsistent (a message for the user)."""


def sigma_values(values: np.ndarray, spec: str, factor: float = 1.0, floor: float = 0.0,
                 column: str | None = None, lines=None, source=None) -> np.ndarray:
    """Uncertainty of each of ``values`` (FMU unit) from ``spec``: "X%" relative to each value but
    never below ``floor`` (FMU unit), else X absolute in the column's unit, ``factor`` converting
    it to the FMU's unit. A cell whose uncertainty comes out zero, negative or not finite raises,
    naming the file ``source``, the row's place in it (``lines[i]``, e.g. "line 7"; else its row
    index) and ``column``."""
    spec = spec.strip()
    values = np.asarray(values, float)
    try:
        percent = relative_percent(spec)
        relative = percent is not None
        if relative:
            sigma = np.maximum(np.abs(values) * percent / 100.0, floor)
        else:
            sigma = np.full(values.shape, float(spec) * factor)
    except ValueError:
        raise CalibrationError(f"sigma '{spec}' is not a number or a percentage") from None
    bad = np.nonzero(np.isfinite(values) & ~(np.isfinite(sigma) & (sigma > 0.0)))[0]
    if len(bad):
        i = int(bad[0])
        where = " ".join(str(x) for x in (source, lines[i] if lines is not None else f"row {i}")
                         if x is not None) + (f", column {column}" if column else "")
        name = column.split("[")[0].strip() if column else "NAME"
        hint = (f" (a relative sigma of a zero value: give an absolute minimum with --sigma-floor "
                f"{name}=VALUE, or an absolute --sigma)"
                if relative and percent > 0.0 else "")
        raise CalibrationError(f"{where}: sigma '{spec}' gives the uncertainty {sigma[i]:g} to the "
                               f"value {values[i]:g}: it must be positive{hint}")
    return sigma


def relative_percent(spec: str):
    """The percentage of a relative sigma spec ("1%" -> 1.0), None for an absolute one; raises
    ValueError when what precedes the % is not a number."""
    spec = spec.strip()
    return float(spec[:-1]) if spec.endswith("%") else None


def relative_fraction(spec: str):
    """The fraction of a relative sigma spec ("1%" -> 0.01), None for an absolute one."""
    percent = relative_percent(spec)
    return None if percent is None else percent / 100.0


def model_relative_sigma(sigma: dict, relative: dict, fitted: dict) -> dict:
    """``sigma`` with each output of ``relative`` (name -> (fraction, floor in FMU unit)) made
    that fraction of the ``fitted`` run's value (never below the floor) where it was measured
    (finite sigma), instead of the measured value's: see :func:`reweighted`."""
    out = dict(sigma)
    for n, (fraction, floor) in relative.items():
        if n in sigma and n in fitted:
            s = np.asarray(sigma[n], float)
            model = np.maximum(np.abs(np.asarray(fitted[n], float)) * fraction, floor)
            out[n] = np.where(np.isfinite(s), model, s)
    return out


def reweighted(fmu, history: History, measured: dict, sigma: dict, relative: dict,
               calibration: dict, *, variables=None, client=None):
    """The calibration refitted with each relative sigma (``relative``: name -> (fraction,
    floor), the outputs whose --sigma is "X%") taken of the fitted run's value instead of the
    measured one, and that sigma (docs/calibration.md "Relative uncertainties").

    A relative sigma of the measured value weights a value that noise put low more than one it
    put high: weighted least squares then pulls the fit low by twice the squared fraction (2e-4
    of the heat for a 1 % meter, 5e-3 for 5 %), which is a systematic share of the heat lost to
    fouling (a few per cent of it at 8 %). The fitted run's value carries no noise, so the refit
    from the optimum (one step of iteratively reweighted least squares; the next would move it
    by the square of that) removes that bias. The scenes stay ranked as they were; what comes
    after (the nominal mat's test, the posterior) uses the returned sigma."""
    if not relative or not any(n in sigma for n in relative):
        return calibration, sigma
    weights = model_relative_sigma(sigma, relative, calibration["fitted"])
    refit = fit(fmu, history, measured, weights, calibration["covariance_fit"]["names"],
                fidelity=calibration["fidelity"], fixed=calibration["fixed"],
                start={n: p["estimate"] for n, p in calibration["parameters"].items()},
                variables=variables, client=client)
    for name, p in refit["parameters"].items():
        p["start"] = calibration["parameters"][name]["start"]
    refit["residuals"]["chi_square_start"] = calibration["residuals"]["chi_square_start"]
    refit["optimizer"]["runs"] += calibration["optimizer"]["runs"]
    refit["start_run"] = calibration["start_run"]
    refit["relative_sigma"] = {n: {"fraction": f, "floor": fl, "of": "the fitted run"}
                               for n, (f, fl) in relative.items() if n in sigma}
    if "scenes" in calibration:
        refit["scenes"] = calibration["scenes"]
    return refit, weights


class Problem:
    """The weighted least-squares problem: residuals (model - measured) / sigma of the measured
    rows, as a function of the fitted parameters in fit coordinates (log10 on a log scale)."""

    def __init__(self, fmu, history: History, measured: dict, sigma: dict, names, ranges,
                 fixed: dict, client=None):
        self.fmu, self.history, self.client = fmu, history, client
        self.names, self.ranges, self.fixed = list(names), list(ranges), dict(fixed)
        self.outputs = [n for n in MEASURABLE if n in measured]
        self.measured = {n: np.asarray(measured[n], float) for n in self.outputs}
        self.sigma = {n: np.asarray(sigma[n], float) for n in self.outputs}
        self.masks = {n: np.isfinite(self.measured[n]) for n in self.outputs}
        self.lower = np.array([r.fit_bounds[0] for r in self.ranges])
        self.upper = np.array([r.fit_bounds[1] for r in self.ranges])
        self.width = self.upper - self.lower
        self.runs = 0
        self._cache = {}

    @property
    def observations(self) -> int:
        return int(sum(m.sum() for m in self.masks.values()))

    def parameters(self, z) -> dict:
        """FMU parameters (the fixed ones and the fitted ones) at fit coordinates ``z``."""
        values = {r.name: r.from_fit(zi) for r, zi in zip(self.ranges, z)}
        return {**self.fixed, **values}

    def simulate_all(self, zs) -> list:
        """Outputs of the runs at each of the fit coordinates ``zs`` (in parallel when a client
        was given)."""
        self.runs += len(zs)
        return run_many(self.fmu, self.history, [self.parameters(z) for z in zs], self.outputs,
                        client=self.client)

    def residuals_of(self, outputs: dict) -> np.ndarray:
        return np.concatenate([
            (outputs[n][self.masks[n]] - self.measured[n][self.masks[n]])
            / self.sigma[n][self.masks[n]]
            for n in self.outputs
        ])

    def residuals(self, z) -> np.ndarray:
        key = tuple(np.asarray(z, float))
        if key not in self._cache:
            self._cache[key] = self.residuals_of(self.simulate_all([np.asarray(z, float)])[0])
        return self._cache[key]

    def jacobian(self, z, central: bool = False) -> np.ndarray:
        """d residuals / d z by finite differences, the runs of all columns at once. Steps of
        1e-4 of each range (the FMU is smooth in every parameter); forward steps point inwards
        at a bound; ``central`` for the covariance at the optimum."""
        z = np.asarray(z, float)
        steps = 1e-4 * self.width
        forward = np.where(z + steps <= self.upper, steps, -steps)
        if central:
            points = [z + np.eye(len(z))[i] * steps[i] * s for i in range(len(z)) for s in (1, -1)]
        else:
            points = [z + np.eye(len(z))[i] * forward[i] for i in range(len(z))]
        runs = [self.residuals_of(out) for out in self.simulate_all(points)]
        if central:
            columns = [(runs[2 * i] - runs[2 * i + 1]) / (2.0 * steps[i]) for i in range(len(z))]
        else:
            r0 = self.residuals(z)
            columns = [(runs[i] - r0) / forward[i] for i in range(len(z))]
        return np.column_stack(columns)


def covariance(jacobian: np.ndarray, width: np.ndarray):
    """Covariance of the fit coordinates from the weighted Jacobian, (J^T J)^-1, by an SVD of J
    with its columns scaled by each parameter's range, and the singular directions: unit vectors
    (in scaled coordinates) the data do not see (singular value below SINGULAR_RCOND of the
    largest). Singular directions get no finite covariance: NaN on the parameters they involve."""
    scaled = jacobian * width
    _, s, vt = np.linalg.svd(scaled, full_matrices=False)
    if s.size == 0 or s[0] == 0.0:
        return np.full((len(width), len(width)), np.nan), list(np.eye(len(width)))
    seen = s > SINGULAR_RCOND * s[0]
    null = [vt[i] for i in range(len(s)) if not seen[i]]
    cov_scaled = (vt[seen].T / s[seen] ** 2) @ vt[seen]
    cov = cov_scaled * np.outer(width, width)  # z = width * u for the scaled coordinates u
    for v in null:
        involved = np.abs(v) > 0.1
        cov[involved, :] = np.nan
        cov[:, involved] = np.nan
    return cov, null


def interval_text(rng, z: float, sd: float) -> str:
    """What a 95 % interval (fit coordinate ``z`` +- Z95 ``sd``) that does not narrow the range of
    ``rng`` says: the share of the range it covers, or, wider than the range, how many times
    (never its ends: they can lie hundreds of decades out)."""
    lower, upper = rng.fit_bounds
    spread = 2.0 * Z95 * sd / (upper - lower)
    where = f"its whole range [{rng.low:g}, {rng.high:g}]"
    if spread >= 1.0:
        return (f"its 95 % interval is {spread:.3g} times as wide as {where}"
                + (" (in log10)" if rng.scale == "log" else ""))
    covered = (min(z + Z95 * sd, upper) - max(z - Z95 * sd, lower)) / (upper - lower)
    return (f"its 95 % interval [{rng.from_fit(z - Z95 * sd):.3g}, "
            f"{rng.from_fit(z + Z95 * sd):.3g}] covers {100 * covered:.0f} % of {where}")


def fit(fmu, history: History, measured: dict, sigma: dict, names=DEFAULT_FIT, *, fidelity=0,
        fixed=None, start=None, variables=None, client=None, max_runs=400) -> dict:
    """Fits ``names`` to ``measured`` (output name -> array over the history's rows, FMU units,
    NaN where not measured) weighted by ``sigma`` (same shapes, 1 sigma), from ``start`` (name ->
    value; default: the FMU's start values) with ``fixed`` parameters set; ``variables`` is fmpy's
    model variables by name (for the start values and the ranges of unlisted parameters).

    Returns the calibration as a JSON-ready dict (see the module docstring) plus "fitted": the
    outputs of the fitted run and "start_run": those of the starting point (arrays, for the plot).
    """
    from scipy.optimize import least_squares

    variables = variables or {}
    names = list(names)
    if not names:
        raise CalibrationError("nothing to fit: name at least one parameter")
    missing = [n for n in measured if n not in MEASURABLE]
    if missing:
        raise CalibrationError(f"{missing[0]} is not a measurable output ({', '.join(MEASURABLE)})")
    for n in names:
        v = variables.get(n)
        if v is not None and (v.causality != "parameter" or v.type != "Real"):
            raise CalibrationError(f"cannot fit {n}: only real parameters can be fitted "
                                   f"({n} is a {v.type.lower()} {v.causality})")
    try:
        ranges = [uncertain_of(n, variables.get(n)) for n in names]
    except KeyError as e:
        raise CalibrationError(f"cannot fit {e.args[0]}: not a real parameter of the FMU with a "
                               f"declared range") from None
    fixed = {**(fixed or {}), "fidelity": int(fidelity)}
    problem = Problem(fmu, history, measured, sigma, names, ranges, fixed, client)
    n_obs, n_par = problem.observations, len(names)
    if n_obs == 0:
        raise CalibrationError("no measured values: give at least one of " + ", ".join(MEASURABLE))

    def start_value(r):
        if start and r.name in start:
            return float(start[r.name])
        v = variables.get(r.name)
        return float(v.start) if v is not None and v.start is not None else 0.5 * (r.low + r.high)

    z0 = np.array([r.to_fit(min(max(start_value(r), r.low), r.high)) for r in ranges])
    z0 = np.clip(z0, problem.lower + 1e-3 * problem.width, problem.upper - 1e-3 * problem.width)
    chi2_start = float(np.sum(problem.residuals(z0) ** 2))
    result = least_squares(problem.residuals, z0, jac=problem.jacobian,
                           bounds=(problem.lower, problem.upper), x_scale=problem.width,
                           method="trf", xtol=1e-8, ftol=1e-10, gtol=1e-10,
                           max_nfev=max(10, max_runs // (n_par + 1)))
    z = result.x
    r = problem.residuals(z)
    chi2 = float(np.sum(r ** 2))
    dof = n_obs - n_par
    reduced = chi2 / dof if dof > 0 else math.nan
    inflation = max(1.0, reduced) if dof > 0 else 1.0
    jac = problem.jacobian(z, central=True)
    cov, null = covariance(jac, problem.width)
    cov = cov * inflation

    warnings = []
    if dof <= 0:
        warnings.append(f"{n_obs} measured values for {n_par} parameters: nothing is left to "
                        f"estimate the uncertainty from; the intervals are not meaningful")
    for v in null:
        involved = [names[i] for i in np.nonzero(np.abs(v) > 0.1)[0]]
        if len(involved) == 1:
            warnings.append(f"the data cannot identify {involved[0]}: no measured output changes "
                            f"with it (singular Jacobian)")
        else:
            warnings.append(f"the data cannot identify {' and '.join(involved)} separately: only "
                            f"a combination of them changes the measured outputs (singular "
                            f"Jacobian)")
    with np.errstate(invalid="ignore"):  # NaN where the data see no direction
        sd = np.sqrt(np.diag(cov))
    parameters = {}
    for i, rng in enumerate(ranges):
        own = []
        identified = bool(np.isfinite(sd[i]))
        covered = (min(z[i] + Z95 * sd[i], problem.upper[i])
                   - max(z[i] - Z95 * sd[i], problem.lower[i])) / problem.width[i]
        if identified and (covered >= SPANNING or 2.0 * Z95 * sd[i] >= problem.width[i]):
            identified = False
            own.append(f"the data cannot identify {rng.name}: {interval_text(rng, z[i], sd[i])}")
        if result.active_mask[i] != 0:
            side = "lower" if result.active_mask[i] < 0 else "upper"
            own.append(f"{rng.name} = {rng.from_fit(z[i]):.4g} sits at the {side} bound of its "
                       f"range [{rng.low:g}, {rng.high:g}]: the data push it outside; the model "
                       f"may lack what they show")
        if not np.isfinite(sd[i]):
            identified = False
        low = rng.from_fit(z[i] - Z95 * sd[i]) if np.isfinite(sd[i]) else None
        high = rng.from_fit(z[i] + Z95 * sd[i]) if np.isfinite(sd[i]) else None
        if not identified and np.isfinite(sd[i]):
            low, high = None, None
        parameters[rng.name] = {
            "estimate": float(rng.from_fit(z[i])),
            "low": None if low is None else float(low),
            "high": None if high is None else float(high),
            "identified": bool(identified and result.active_mask[i] == 0),
            "start": float(rng.from_fit(z0[i])),
            "range": [rng.low, rng.high],
            "scale": rng.scale,
            "unit": getattr(variables.get(rng.name), "unit", None) or "",
            "warnings": own,
        }
        warnings.extend(own)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    for i in range(n_par):
        for j in range(i + 1, n_par):
            if np.isfinite(corr[i, j]) and abs(corr[i, j]) > STRONG_CORRELATION:
                warnings.append(f"{names[i]} and {names[j]} are strongly correlated (r = "
                                f"{corr[i, j]:+.3f}): the data fix a combination of them better "
                                f"than either")

    problem.runs += 1
    fitted = run_many(fmu, history, [problem.parameters(z)], MEASURABLE, client=client)[0]
    start_run = problem.simulate_all([z0])[0]
    counts = np.cumsum([0] + [int(problem.masks[n].sum()) for n in problem.outputs])
    lev = leverages(jac * problem.width, SINGULAR_RCOND)
    per_output = {n: slice(counts[k], counts[k + 1]) for k, n in enumerate(problem.outputs)}
    adequacy = assess({n: r[sl] for n, sl in per_output.items()},
                      {n: lev[sl] for n, sl in per_output.items()}, n_par - len(null))
    residual_summary = {}
    for n in problem.outputs:
        m = problem.masks[n]
        diff = fitted[n][m] - problem.measured[n][m]
        residual_summary[n] = {
            "count": int(m.sum()),
            "sigma_median": float(np.median(problem.sigma[n][m])),
            "mean_residual": float(np.mean(diff)),
            "rms_residual": float(np.sqrt(np.mean(diff ** 2))),
            "rms_normalized": float(np.sqrt(np.mean((diff / problem.sigma[n][m]) ** 2))),
        }

    def matrix(a):
        return [[None if not np.isfinite(x) else float(x) for x in row] for row in a]

    return {
        "fidelity": int(fidelity),
        "fixed": {k: v for k, v in fixed.items() if k != "fidelity"},
        "parameters": parameters,
        "correlation": {"names": names, "matrix": matrix(corr)},
        "covariance_fit": {"names": names, "scales": [r.scale for r in ranges],
                           "estimate_fit": [float(x) for x in z], "matrix": matrix(cov)},
        "residuals": {
            "observations": n_obs,
            "degrees_of_freedom": dof,
            "chi_square_start": chi2_start,
            "chi_square": chi2,
            "reduced_chi_square": None if math.isnan(reduced) else reduced,
            "covariance_inflation": inflation,
            "rank": n_par - len(null),
            "outputs": residual_summary,
        },
        "optimizer": {"status": int(result.status), "message": str(result.message),
                      "runs": problem.runs},
        "identified": bool(all(p["identified"] for p in parameters.values())),
        "adequacy": adequacy,
        "warnings": warnings,
        "history": {"start": None, **history.as_json()},
        "end": {"time_s": history.end,
                "outputs": {n: float(fitted[n][-1]) for n in MEASURABLE}},
        "fitted": fitted,
        "start_run": start_run,
    }


# Scene switches and layouts a plant could have, tried by --scenes auto (each that the FMU has
# and --set does not fix): gravity settling (vertical heat pipes, horizontal fins) and the fin type.
PLANT_SCENES = ("gravity_settling", "fin_type")
SCENE_CRITERION = ("BIC = chi-square + k ln n (n measured values; k the parameter directions the "
                   "data see plus one per switch away from the FMU's default scene); the scene "
                   "kept is the one with the fewest switches among those within 2 of the lowest "
                   "BIC (a difference below 2 is no evidence, Kass and Raftery 1995)")
BIC_NO_EVIDENCE = 2.0


def scene_values(variable) -> list:
    """The values a scene switch can take: False/True, an Enumeration's items, an Integer's
    declared range."""
    if variable.type == "Boolean":
        return [False, True]
    items = getattr(getattr(variable, "declaredType", None), "items", None)
    if variable.type == "Enumeration" and items:
        return [int(i.value) for i in items]
    if variable.type in ("Integer", "Enumeration") and variable.min is not None \
            and variable.max is not None:
        return list(range(int(variable.min), int(variable.max) + 1))
    raise CalibrationError(f"--scenes {variable.name}: a {variable.type.lower()} parameter is not "
                           f"a scene switch (Boolean, Enumeration or Integer)")


def default_of(variable):
    """A parameter's start value, typed (fmpy's model variable)."""
    return parameter_values({variable.name: str(variable.start)}, {variable.name: variable},
                            "the start value of")[variable.name]


def scene_candidates(spec: str, fixed: dict, variables: dict) -> list:
    """The scenes --scenes asks for: ``auto`` (every combination of the PLANT_SCENES the FMU has
    and ``fixed`` does not set), or ``NAME=VALUE,...`` (each adds VALUE to the values tried of the
    switch NAME, whose default is always tried; every combination). Each scene: name -> value."""
    import itertools

    if spec.strip() == "auto":
        names = [n for n in plant_scenes(variables) if n not in fixed]
        values = {n: scene_values(variables[n]) for n in names}
    else:
        values = {}
        for name, text in _scene_pairs(spec):
            if name in fixed:
                raise CalibrationError(f"--scenes {name}: fixed by --set; drop one of the two")
            v = variables.get(name)
            if v is None or v.causality != "parameter":
                raise CalibrationError(f"--scenes {name}: the FMU has no parameter of that name")
            allowed = scene_values(v)
            value = parameter_values({name: text}, variables, "--scenes")[name]
            if value not in allowed:
                raise CalibrationError(f"--scenes {name}={text}: not one of {allowed}")
            tried = values.setdefault(name, [default_of(v)])
            if value not in tried:
                tried.append(value)
    if not values:
        return [{}]
    names = list(values)
    return [dict(zip(names, combo)) for combo in itertools.product(*(values[n] for n in names))]


def plant_scenes(variables: dict) -> list:
    """The scene switches --scenes auto tries: PLANT_SCENES that the FMU has, and every
    Enumeration parameter whose type names a layout (the tube bank's arrangement)."""
    layouts = [n for n, v in variables.items() if v.causality == "parameter"
               and v.type == "Enumeration" and n not in PLANT_SCENES
               and "layout" in (getattr(v.declaredType, "name", "") or "").lower()]
    return [n for n in PLANT_SCENES if n in variables] + layouts


def _scene_pairs(spec: str) -> list:
    """'a=1,b=2,a=0' -> [('a', '1'), ('b', '2'), ('a', '0')] (a name may repeat)."""
    out = []
    for item in spec.split(","):
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise CalibrationError(f"--scenes '{item}' is not NAME=VALUE (or give --scenes auto)")
        out.append((name.strip(), value.strip()))
    return out


def fit_scenes(fmu, history: History, measured: dict, sigma: dict, names=DEFAULT_FIT, *,
               scenes, fixed=None, variables=None, client=None, **options) -> dict:
    """:func:`fit` in each of ``scenes`` (name -> value of scene switches, on top of ``fixed``),
    ranked by SCENE_CRITERION. Returns the kept scene's calibration (its switches among its
    "fixed") with "scenes": the criterion, the table (one row per scene: its switches, chi-square,
    k, BIC, the difference to the lowest, adequacy, estimates) and the index of the kept row."""
    fixed = dict(fixed or {})
    variables = variables or {}
    calls = [dict(fixed={**fixed, **scene}, variables=variables, **options) for scene in scenes]
    return ranked(scenes, fit_each(fmu, history, measured, sigma, names, calls, client),
                  variables)


def fit_each(fmu, history: History, measured: dict, sigma: dict, names, calls, client=None):
    """:func:`fit` of ``names`` with each of ``calls`` (its keyword arguments), in order: one
    fit per task when a client is given and there are several (its runs in the worker), else
    one after the other here (the runs of each on the client)."""
    if client is not None and len(calls) > 1:
        futures = [client.submit(fit, str(fmu), history, measured, sigma, list(names), **c,
                                 pure=False) for c in calls]
        return client.gather(futures)
    return [fit(fmu, history, measured, sigma, names, client=client, **c) for c in calls]


def ranked(scenes, fits, variables: dict, criterion: str = SCENE_CRITERION) -> dict:
    """The calibration of ``fits`` (one per scene of ``scenes``) that SCENE_CRITERION keeps, with
    "scenes": the criterion, the table (one row per scene: its switches, chi-square, k, BIC, the
    difference to the lowest, adequacy, estimates) and the index of the kept row."""
    rows = []
    for scene, c in zip(scenes, fits):
        res = c["residuals"]
        away = sum(1 for n, v in scene.items() if v != default_of(variables[n]))
        k = res["rank"] + away
        bic = res["chi_square"] + k * math.log(res["observations"])
        rows.append({"scene": {n: (bool(v) if isinstance(v, bool) else v)
                               for n, v in scene.items()},
                     "switches_away": away, "chi_square": res["chi_square"],
                     "reduced_chi_square": res["reduced_chi_square"], "k": k, "bic": bic,
                     "adequate": c["adequacy"]["adequate"],
                     "estimates": {n: p["estimate"] for n, p in c["parameters"].items()},
                     "identified": c["identified"], "runs": c["optimizer"]["runs"]})
    lowest = min(r["bic"] for r in rows)
    for r in rows:
        r["delta_bic"] = r["bic"] - lowest
    close = [i for i, r in enumerate(rows) if r["delta_bic"] <= BIC_NO_EVIDENCE]
    kept = min(close, key=lambda i: (rows[i]["switches_away"], rows[i]["bic"]))
    best = fits[kept]
    best["scenes"] = {"criterion": criterion, "table": rows, "kept": kept}
    return best


def scenes_text(scenes: dict) -> str:
    """The scene table for the terminal."""
    lines = [f"scenes ranked by BIC ({scenes['criterion'].split(' (')[0]}):",
             f"  {'scene':<40} {'chi-square':>11} {'k':>3} {'BIC':>11} {'dBIC':>9}  fit"]
    order = sorted(range(len(scenes["table"])), key=lambda i: scenes["table"][i]["bic"])
    for i in order:
        r = scenes["table"][i]
        name = ", ".join(f"{n}={int(v) if isinstance(v, bool) else v}"
                         for n, v in r["scene"].items()) or "(default)"
        mark = "  <- kept" if i == scenes["kept"] else ""
        lines.append(f"  {name:<40} {r['chi_square']:>11.5g} {r['k']:>3} {r['bic']:>11.5g} "
                     f"{r['delta_bic']:>9.4g}  {'adequate' if r['adequate'] else 'MISFIT'}{mark}")
    return "\n".join(lines)


def report_text(calibration: dict) -> str:
    """The calibration as a few lines for the terminal."""
    lines = [f"{'parameter':<28} {'estimate':>11} {'95 % interval':>25}  start"]
    for name, p in calibration["parameters"].items():
        if p["identified"]:
            interval = f"[{p['low']:.4g}, {p['high']:.4g}]"
        else:
            interval = "NOT IDENTIFIED"
        lines.append(f"{name:<28} {p['estimate']:>11.4g} {interval:>25}  {p['start']:.4g}")
    res = calibration["residuals"]
    red = res["reduced_chi_square"]
    lines.append(f"chi-square {res['chi_square_start']:.4g} -> {res['chi_square']:.4g} over "
                 f"{res['observations']} measured values"
                 + (f" (reduced {red:.3g})" if red is not None else "")
                 + f"; {calibration['optimizer']['runs']} FMU runs")
    if "posterior" in calibration:
        lines.append(posterior_text(calibration["posterior"]))
    for w in calibration["warnings"]:
        lines.append(f"WARNING: {w}")
    lines.append(adequacy_text(calibration["adequacy"]))
    return "\n".join(lines)


def adequacy_text(adequacy: dict) -> str:
    """The adequacy verdict for the terminal: the tests and, for a misfit, why and what to try."""
    tested = [t for t in adequacy["tests"] if "p_value" in t]
    lines = [f"adequacy ({len(tested)} tests, false-alarm probability {adequacy['alpha']:g} "
             f"when {adequacy['hypothesis']}):"]
    for t in tested:
        if t["test"] == "chi_square":
            what = (f"chi-square {t['statistic']:.4g} / {t['degrees_of_freedom']:.4g} dof "
                    f"(reduced {t['reduced']:.3g})")
        else:
            what = f"{t['statistic']} sign runs, {t['expected']:.0f} +- {t['sd']:.1f} if random"
        where = "all values" if t["output"] is None else t["output"]
        lines.append(f"  {where:<28} {what:<46} p = {t['p_value']:<9.2g} "
                     f"{'ok' if t['passed'] else 'REJECTED'}")
    for note in adequacy["notes"]:
        lines.append(f"NOTE: {note}")
    if adequacy["adequate"]:
        lines.append("the model fits the data: forecasts and schedules from this calibration "
                     "can be trusted within their bands")
    else:
        lines.append("MISFIT: the model does not fit the data; fhx forecast and fhx schedule "
                     "will refuse this calibration. Try:")
        lines.extend(f"  - {a}" for a in adequacy["advice"])
    return "\n".join(lines)


def plot(calibration: dict, times: np.ndarray, measured: dict, path) -> None:
    """Measured against fitted (and the starting point) over time, one panel per output."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [n for n in MEASURABLE if n in measured]
    fig, axes = plt.subplots(len(names), 1, figsize=(9, 2.4 * len(names) + 0.6), sharex=True,
                             squeeze=False)
    scale = {"recovered_heat": (1e-3, "kW"), "deposited_mass": (1e3, "g"),
             "pressure_drop": (1.0, "Pa"), "gas_outlet_temperature": (1.0, "K"),
             "cold_air_outlet_temperature": (1.0, "K")}
    hours = np.asarray(times) / 3600.0
    for ax, name in zip(axes[:, 0], names):
        k, unit = scale[name]
        m = np.isfinite(measured[name])
        ax.plot(hours[m], measured[name][m] * k, "o", ms=3, color="0.3", label="measured")
        ax.plot(hours, calibration["fitted"][name] * k, "-", color="C0", label="fitted")
        ax.plot(hours, calibration["start_run"][name] * k, "--", lw=0.8, color="C1",
                label="start of the fit")
        ax.set_ylabel(f"{name}\n({unit})", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel("time (h)")
    fitted = ", ".join(f"{n} {p['estimate']:.3g}" + ("" if p["identified"] else " (not identified)")
                       for n, p in calibration["parameters"].items())
    fig.suptitle(f"fhx calibrate (fidelity {calibration['fidelity']}): {fitted}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def json_ready(calibration: dict) -> dict:
    """The calibration without the run arrays (what calibration.json holds)."""
    return {k: v for k, v in calibration.items() if k not in ("fitted", "start_run")}


# ---- command line ---------------------------------------------------------------------------


def add_arguments(parser) -> None:
    from fhx.data.reader import add_read_arguments

    parser.add_argument("measured", help="the measured history (inputs + measured outputs): CSV, "
                        ".xlsx or .xls, read as fhx run reads it")
    parser.add_argument("--fit", nargs="+", metavar="NAME", default=list(DEFAULT_FIT),
                        help="parameters to fit (default: %(default)s)")
    parser.add_argument("--fidelity", type=int, default=0, choices=(0, 1, 2),
                        help="fidelity level of the runs (default 0)")
    parser.add_argument("--sigma", action="append", default=[], metavar="NAME=VALUE",
                        help="uncertainty of a measured column, in its unit or as VALUE%% "
                             "(defaults: " + ", ".join(f"{k}={v}" for k, v in
                                                      DEFAULT_SIGMA.items()).replace("%", "%%")
                             + ")")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="a fixed parameter of your exchanger (tube_rows=6, fin_type=2, ...)")
    parser.add_argument("--start", action="append", default=[], metavar="NAME=VALUE",
                        help="start value of a fitted parameter (default: the FMU's)")
    parser.add_argument("--sigma-floor", action="append", default=[], metavar="NAME=VALUE",
                        help="smallest uncertainty of a relative --sigma, in the column's unit "
                             "(defaults, FMU units: " + ", ".join(
                                 f"{k}={v:g}" for k, v in SIGMA_FLOOR.items()) + ")")
    parser.add_argument("--scenes", default=None, metavar="auto|NAME=VALUE,...",
                        help="fit in several scenes and keep the one the data demand (BIC): "
                             "auto tries " + " and ".join(PLANT_SCENES) + " (those not --set); "
                             "NAME=VALUE,... adds values to try to each switch's default")
    parser.add_argument("--proposals", type=int, default=PROPOSALS, metavar="N",
                        help="runs of the history that sample the posterior the bands of fhx "
                             "forecast and fhx schedule are drawn from (default %(default)s; 0: "
                             "none, the bands from the covariance with the mat taken as known)")
    add_dask_arguments(parser, cluster_by_default=False)
    add_read_arguments(parser)


def pairs(items, what: str) -> dict:
    """NAME=VALUE strings -> {NAME: 'VALUE'}."""
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise CalibrationError(f"{what} '{item}' is not NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def parameter_values(items: dict, variables: dict, what: str) -> dict:
    """{NAME: 'VALUE'} of FMU parameters -> typed values, each checked against the FMU."""
    out = {}
    for name, text in items.items():
        v = variables.get(name)
        if v is None or v.causality != "parameter":
            raise CalibrationError(f"{what} {name}: the FMU has no parameter of that name")
        try:
            if v.type == "Boolean":
                out[name] = text.lower() in ("1", "true")
            elif v.type in ("Integer", "Enumeration"):
                out[name] = int(text)
            else:
                out[name] = float(text)
        except ValueError:
            raise CalibrationError(f"{what} {name}={text}: not a number") from None
    return out


@dataclass
class MeasuredHistory:
    """A measured history read by :func:`read_history`: the inputs as a :class:`History`, the
    measured outputs (name -> array over the rows, FMU units, NaN where not measured), per
    measured output the factor from its column's unit to the FMU's (for --sigma) and its header,
    the label of each row's place in the file ("line 7", "sheet row 7"; rows the reader added
    for a stop or a gap: "a row added at a stop or gap"), the parameters the data select (the
    flow selectors) and the datetime of time 0 (None for elapsed time)."""

    history: History
    measured: dict
    factors: dict
    headers: dict
    lines: list
    parameters: dict
    start: object = None


def read_history(path, md, options=None) -> MeasuredHistory:
    """The measured history read by fhx's reader (fhx.data.reader: the same formats, mapping,
    units and checks as `fhx run`) with its measured-output columns (empty = not measured) in the
    FMU's units. The History keeps the inputs the file gives and cleaning (the others run at
    their start values)."""
    from dataclasses import replace

    from fhx.data.reader import ReadOptions
    from fhx.data.reader import read_history as read_plant

    plant = read_plant(path, md, replace(options or ReadOptions(), outputs=True))
    if not plant.outputs:
        raise CalibrationError(f"{path}: no measured column; give at least one of "
                               + ", ".join(MEASURABLE) + " (by name, --map or [outputs] of "
                               "--columns)")
    inputs = {n: v for n, v in plant.input_arrays().items() if n in plant.given or n == "cleaning"}
    headers = {c.variable: c.header for c in plant.columns if c.role == "output"}
    lines = [plant.labels[r] if r >= 0 else "a row added at a stop or gap" for r in plant.rows]
    return MeasuredHistory(History(plant.times, inputs), plant.outputs, plant.output_factors,
                           headers, lines, dict(plant.parameters), plant.start)


def run(args) -> int:
    from fmpy import read_model_description

    from fhx.common import FhxError, locate_fmu
    from fhx.analysis.ensemble import client_if_worth_it, close_client

    from fhx.data.reader import options_from_args

    fmu = locate_fmu(args.fmu)
    md = read_model_description(str(fmu))
    variables = {v.name: v for v in md.modelVariables}
    client = None
    try:
        fixed = parameter_values(pairs(args.set, "--set"), variables, "--set")
        data = read_history(args.measured, md, options_from_args(args, fixed, outputs=True))
        fixed = {**data.parameters, **fixed}
        specs = {**DEFAULT_SIGMA, **pairs(args.sigma, "--sigma")}
        floors = pairs(args.sigma_floor, "--sigma-floor")
        for n in list(specs) + list(floors):
            if n not in MEASURABLE:
                option = "--sigma" if n in specs else "--sigma-floor"
                raise CalibrationError(f"{option} {n}: not a measurable output "
                                       f"({', '.join(MEASURABLE)})")
        sigma, relative = {}, {}
        for n, values in data.measured.items():
            try:
                floor = (float(floors[n]) * data.factors[n] if n in floors else SIGMA_FLOOR[n])
            except ValueError:
                raise CalibrationError(f"--sigma-floor {n}={floors[n]}: not a number") from None
            sigma[n] = sigma_values(values, specs[n], data.factors[n], floor, data.headers[n],
                                    data.lines, args.measured)
            if fraction := relative_fraction(specs[n]):
                relative[n] = (fraction, floor)
        start = {k: float(v) for k, v in pairs(args.start, "--start").items()}
        if args.proposals != 0 and args.proposals < MIN_PROPOSALS:
            raise CalibrationError(f"--proposals {args.proposals}: 0 (no posterior) or at least "
                                   f"{MIN_PROPOSALS} ({STAGES} stages of the importance sample)")
        scenes = scene_candidates(args.scenes, fixed, variables) if args.scenes else None
        client = client_if_worth_it(args, args.fidelity)
        options = dict(fidelity=args.fidelity, start=start)
        if scenes is not None:
            calibration = fit_scenes(str(fmu), data.history, data.measured, sigma, args.fit,
                                     scenes=scenes, fixed=fixed, variables=variables,
                                     client=client, **options)
        else:
            calibration = fit(str(fmu), data.history, data.measured, sigma, args.fit,
                              fixed=fixed, variables=variables, client=client, **options)
        calibration, sigma = reweighted(str(fmu), data.history, data.measured, sigma, relative,
                                        calibration, variables=variables, client=client)
        if args.proposals > 0:
            calibration = with_posterior(str(fmu), data.history, data.measured, sigma,
                                         calibration, variables=variables, client=client,
                                         proposals=args.proposals)
    except (CalibrationError, ValueError) as e:
        raise FhxError(str(e)) from None
    finally:
        close_client(client)
    calibration["history"]["start"] = data.start.isoformat() if data.start is not None else None
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "calibration.json").write_text(json.dumps(json_ready(calibration), indent=2)
                                               + "\n", encoding="utf-8", newline="\n")
    plot(calibration, data.history.times, data.measured, args.out / "calibration.png")
    if "scenes" in calibration:
        print(scenes_text(calibration["scenes"]))
    print(report_text(calibration))
    print(f"wrote {args.out / 'calibration.json'} and {args.out / 'calibration.png'}",
          file=sys.stderr)
    return 0
