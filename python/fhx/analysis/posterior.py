"""The calibration's posterior: a weighted sample of every uncertain parameter a forecast depends
on, given the measured history. `fhx forecast` and `fhx schedule` draw their bands from it.

Two kinds of parameter enter it:

- the **fitted** ones (``fhx calibrate --fit``), estimated by least squares inside their
  plausible range;
- the ones **carried as priors** (CARRIED: the deposit mat's density and conductivity). They
  matter to the forecast — a weighed deposit does not fix the mat's thermal resistance (its
  thickness, mass over density, over its conductivity), and the heat lost scales with it — but
  nobody measures them at a plant. Unless ``--set`` fixes them (a measured mat) or ``--fit``
  names them, the estimate keeps their nominal values (the FMU's start values) and the band draws
  them.

Every one of them has the same prior: uniform over its plausible range on its scale
(fhx.analysis.uncertain; log10 for the log-scale ones), the prior that least squares inside the
range assumes. The likelihood of the measured history is exp(-chi2 / (2 s)): chi2 of the
normalized residuals of every measured value, s the calibration's reduced chi-square where it
exceeds 1 (as the covariance is inflated: never more precision than the scatter shows).

The posterior is sampled by adaptive importance sampling (population Monte Carlo with
deterministic-mixture weights over all stages: Cornuet et al., Scand. J. Stat. 39:798, 2012), in
STAGES stages of ``proposals / STAGES`` runs of the history each. The first stage proposes from
the linearized posterior at the estimate (a Gauss-Newton step from it, its covariance widened by
WIDEN), each further one from kernels about points resampled from the weighted sample so far
(Silverman's bandwidth on its covariance); every proposal is a Student t with TAIL degrees of
freedom (heavy tails), kept inside the ranges, and the share DEFENSIVE of every stage is drawn
from the prior. Every proposal's chi2 comes from a run of the FMU over the history, so the sample
follows the likelihood where a linearization would not: the heat lost goes as one over the mat's
conductance (its likelihood is skewed in log10), and turbulence and the separation adhesion
energy leave a long curved ridge of equal chi2 through their ranges. Each weight is truncated at
sqrt(n) times their mean (truncated importance sampling, Ionides, J. Comput. Graph. Stat.
17:295, 2008), so that no proposal that lands where the others did not reach takes the whole
sample. The effective sample size, 1 / sum of the squared normalized weights, says how many
independent draws the sample is worth (a warning below 100).

**Does the nominal mat fit the data?** The carried parameters are also fitted (least squares, from
the estimate and the nominal values). When the chi-square falls by more than the 95 % quantile of
the chi-square distribution with one degree of freedom per carried parameter (a likelihood-ratio
test at 5 %, the fall divided by s), the data reject the nominal values: the calibration becomes
that fit (the carried parameters fitted, and a warning says so). Otherwise the estimate keeps the
nominal values. A carried parameter that the refit does not identify (the conductivity of a
dense, thin mat hardly changes the heat: chi-square is flat along it, and least squares stops
anywhere, often at a bound), or that the end of its plausible range bounds rather than the data
(its 95 % interval reaches past the range: :func:`bounded_by_the_data`), is not fitted: the test
is of the others alone (their refit, one degree of freedom each), and it stays a prior, nominal
in the estimate, drawn in the band. When
the data reject the nominal mat in a calibration with a scene table (--scenes), every scene is
refitted with the mat and ranked again (:func:`rescened`): a switch can stand in for a mat the
data reject. The band is the posterior either way.

**How much of the band each parameter carries** (:func:`band_shares`): the draws' quantity of
interest (the energy lost at the horizon, the cost per day of the plan) is regressed linearly on
the draws' parameters in fit coordinates; each parameter's share of the band's variance is its
LMG share (the gain in R^2 from adding it to the regression, averaged over every order of adding
the parameters: :func:`lmg_shares`), never negative and adding up to the explained share R^2
however correlated the posterior makes the parameters (Pratt's product measure, used before,
gave correlated parameters shares above 100 % and below 0), and 1 - R^2 is what no linear term
explains (curvature, interactions).
"""

import math

import numpy as np

from fhx.analysis.uncertain import uncertain_of

# Parameters that matter to a forecast but that a calibration on heat, pressure drop and weighed
# deposits does not fix by themselves: the deposit mat's bulk density (kg/m3; the mat's thickness
# is the deposit over it) and its conductivity (W/(m K)). Carried as priors unless --set or --fit.
CARRIED = ("deposit_density", "deposit_conductivity")
PROPOSALS = 1000  # runs of the history in the importance sample
STAGES = 8  # adaptive stages of the importance sample
MIN_PROPOSALS = 5 * STAGES  # the least a sample can be made of (a few runs per stage)
TAIL = 4.0  # degrees of freedom of the Student t proposals (heavy tails: robust weights)
DEFENSIVE = 0.25  # share of each stage's proposals drawn from the prior
WIDEN = 1.5  # the first stage's standard deviations over the linearized posterior's
NOMINAL_TEST_LEVEL = 0.05  # likelihood-ratio test of the carried parameters' nominal values
METHOD = ("adaptive importance sampling of the prior (uniform over each parameter's plausible "
          "range on its scale) times the likelihood exp(-chi2 / (2 s)) of the measured history, "
          "every proposal's chi2 from a run of the FMU over the history")


def carried_names(fitted, fixed: dict, variables: dict) -> list:
    """The CARRIED parameters the FMU has and neither ``fitted`` nor ``fixed`` names."""
    return [n for n in CARRIED if n in variables and n not in fitted and n not in fixed]


def nominal_value(name: str, variables: dict) -> float:
    return float(variables[name].start)


def with_posterior(fmu, history, measured: dict, sigma: dict, calibration: dict, *, variables,
                   client=None, proposals: int = PROPOSALS, seed: int = 0) -> dict:
    """``calibration`` (what fhx.analysis.calibrate.fit returns, for ``history``, ``measured``
    and ``sigma``) with "posterior": the weighted sample (see the module docstring); when the
    data reject the carried parameters' nominal values, the calibration refitted with them."""
    from fhx.analysis.calibrate import Problem

    fitted = list(calibration["covariance_fit"]["names"])
    fixed = dict(calibration["fixed"])
    carried = carried_names(fitted, fixed, variables)
    test = None
    if carried:
        calibration, test = nominal_test(fmu, history, measured, sigma, calibration, carried,
                                         variables, client)
        if test["rejected"]:  # the refit, perhaps in another scene (rescened)
            fitted = fitted + list(test["fitted"])
            carried = [n for n in carried if n not in test["fitted"]]
            fixed = dict(calibration["fixed"])
    names = fitted + carried
    ranges = [uncertain_of(n, variables.get(n)) for n in names]
    problem = Problem(fmu, history, measured, sigma, names, ranges,
                      {**fixed, "fidelity": int(calibration["fidelity"])}, client)
    scale = float(calibration["residuals"]["covariance_inflation"])
    estimate = np.array(list(calibration["covariance_fit"]["estimate_fit"])
                        + [r.to_fit(nominal_value(r.name, variables)) for r in ranges[len(fitted):]])
    # the first proposals about the middle of a prior the data do not identify (a dense mat's
    # conductivity), not about its nominal value: it is then proposed over its whole range, where
    # proposals about a nominal near one end leave the other end to a few defensive draws; a
    # prior the data do see is proposed about its nominal, as a fitted parameter about its fit
    unseen = set((test or {}).get("not_identified") or [])
    middles = 0.5 * (problem.lower + problem.upper)
    start = np.where([n in unseen for n in names], middles, estimate)
    sample = importance_sample(problem, start, scale, proposals, np.random.default_rng(seed))
    weights = sample["weights"]
    values = np.array([[r.from_fit(z) for r, z in zip(ranges, row)] for row in sample["z"]])
    summary = {}
    for i, r in enumerate(ranges):
        q = weighted_quantiles(sample["z"][:, i], weights, (0.025, 0.5, 0.975))
        summary[r.name] = {
            "role": "fitted" if i < len(fitted) else "prior",
            "estimate": float(r.from_fit(estimate[i])) if i < len(fitted)
            else nominal_value(r.name, variables),
            "median": float(r.from_fit(q[1])),
            "low": float(r.from_fit(q[0])),
            "high": float(r.from_fit(q[2])),
            "narrowed": float((q[2] - q[0]) / problem.width[i]),
            "range": [r.low, r.high],
            "scale": r.scale,
            "unit": getattr(variables.get(r.name), "unit", None) or "",
        }
    ess = float(1.0 / np.sum(weights ** 2))
    posterior = {
        "method": METHOD,
        "names": names,
        "roles": {n: summary[n]["role"] for n in names},
        "likelihood_scale": scale,
        "proposals": len(weights),
        "runs": problem.runs,
        "effective_sample_size": ess,
        "nominal_test": test,
        "summary": summary,
        "values": [[float(x) for x in row] for row in values],
        "weights": [float(w) for w in weights],
    }
    warnings = list(calibration["warnings"])
    if test is not None and test["rejected"]:
        warnings.append(nominal_rejected_text(test))
    if ess < 100:
        warnings.append(f"the posterior sample is worth {ess:.0f} independent draws (of "
                        f"{len(weights)} proposals): the bands rest on few; calibrate with "
                        f"--proposals {4 * len(weights)}")
    return {**calibration, "posterior": posterior, "warnings": warnings}


def nominal_test(fmu, history, measured, sigma, calibration: dict, carried: list, variables,
                 client) -> tuple:
    """The likelihood-ratio test of the ``carried`` parameters' nominal values: ``calibration``
    refitted with them free (from its estimate and their nominal values). Returns the calibration
    to go on with (the refit when the data reject the nominal values, keeping the scene table)
    and the test as a JSON-ready dict."""
    from scipy.stats import chi2 as chi2_distribution

    from fhx.analysis.calibrate import fit

    fitted = list(calibration["covariance_fit"]["names"])
    start = {**{n: p["estimate"] for n, p in calibration["parameters"].items()},
             **{n: nominal_value(n, variables) for n in carried}}

    def refitted(free):
        return fit(fmu, history, measured, sigma, fitted + free, fidelity=calibration["fidelity"],
                   fixed=calibration["fixed"], start=start, variables=variables, client=client)

    refit = refitted(carried)
    runs = refit["optimizer"]["runs"]
    # a carried parameter the refit does not identify sits anywhere along a flat valley (the
    # conductivity of a dense, thin mat barely changes the heat), or is held by its range's
    # bound rather than by the data (its 95 % interval reaches past the bound: another fiber
    # size pushes the conductivity to the range's end): it stays a prior, and the test is of
    # the ones the data see
    unseen = [n for n in carried if not bounded_by_the_data(refit["parameters"][n])]
    tested = [n for n in carried if n not in unseen] if len(unseen) < len(carried) else carried
    if tested != carried:
        refit = refitted(tested)
        runs += refit["optimizer"]["runs"]
    scale = float(calibration["residuals"]["covariance_inflation"])
    at_nominal = calibration["residuals"]["chi_square"]
    free = refit["residuals"]["chi_square"]
    statistic = max(0.0, (at_nominal - free) / scale)
    threshold = float(chi2_distribution.ppf(1.0 - NOMINAL_TEST_LEVEL, len(tested)))
    test = {
        "parameters": {n: nominal_value(n, variables) for n in tested},
        "fitted": {n: refit["parameters"][n]["estimate"] for n in tested},
        "not_identified": [n for n in carried if n not in tested],
        "chi_square_nominal": at_nominal,
        "chi_square_fitted": free,
        "statistic": statistic,
        "degrees_of_freedom": len(tested),
        "threshold": threshold,
        "level": NOMINAL_TEST_LEVEL,
        "rejected": bool(statistic > threshold),
        "runs": runs,
    }
    if not test["rejected"]:
        return calibration, test
    if len((calibration.get("scenes") or {}).get("table", [])) > 1:
        return rescened(fmu, history, measured, sigma, calibration, refit, tested, variables,
                        client), test
    kept = {k: calibration[k] for k in ("scenes",) if k in calibration}
    return {**refit, **kept}, test


def bounded_by_the_data(parameter: dict) -> bool:
    """Whether a fitted parameter (an entry of a calibration's "parameters") is identified and
    its 95 % interval lies inside its plausible range: the data bound it on both sides, not the
    range's end."""
    low, high = parameter["range"]
    return bool(parameter["identified"] and low <= parameter["low"]
                and parameter["high"] <= high)


def rescened(fmu, history, measured, sigma, calibration: dict, refit: dict, carried: list,
             variables, client) -> dict:
    """The scenes of ``calibration`` ranked again with the ``carried`` parameters fitted in each
    (``refit`` is the kept scene's fit with them): the scene search ran at the nominal mat, and a
    switch can stand in for a mat the data reject (gravity settling thickens the deposit's
    resistance as a lighter mat does), so once the mat is fitted in the kept scene it is fitted in
    every scene before one is kept. Each scene's refit starts from its own estimates and the
    kept refit's mat."""
    from fhx.analysis.calibrate import SCENE_CRITERION, fit_each, ranked

    scenes = calibration["scenes"]
    fitted = list(calibration["covariance_fit"]["names"])
    switches = {n for row in scenes["table"] for n in row["scene"]}
    base = {n: v for n, v in calibration["fixed"].items() if n not in switches}
    mat = {n: refit["parameters"][n]["estimate"] for n in carried}
    others = [i for i in range(len(scenes["table"])) if i != scenes["kept"]]
    calls = [dict(fidelity=calibration["fidelity"], variables=variables,
                  fixed={**base, **scenes["table"][i]["scene"]},
                  start={**scenes["table"][i]["estimates"], **mat}) for i in others]
    fits = dict(zip(others, fit_each(fmu, history, measured, sigma, fitted + carried, calls,
                                     client)))
    fits[scenes["kept"]] = refit
    best = ranked([row["scene"] for row in scenes["table"]],
                  [fits[i] for i in range(len(scenes["table"]))], variables,
                  SCENE_CRITERION + "; ranked again with " + " and ".join(carried)
                  + " fitted in every scene (the data reject their nominal values)")
    best["scenes"]["at_nominal"] = scenes
    return best


def nominal_rejected_text(test: dict) -> str:
    nominal = " and ".join(f"{n} {v:g}" for n, v in test["parameters"].items())
    fitted = ", ".join(f"{n} {v:.3g}" for n, v in test["fitted"].items())
    unseen = test.get("not_identified") or []
    return (f"the data reject the nominal {nominal} (chi-square falls by {test['statistic']:.3g} "
            f"when {'they are' if len(test['fitted']) > 1 else 'it is'} fitted, more than "
            f"{test['threshold']:.3g}, the 5 % level of a likelihood-ratio test): fitted "
            f"({fitted})"
            + (f"; the data cannot identify {' and '.join(unseen)} (fitted, it goes anywhere "
               f"along a flat valley of chi-square, or against the end of its plausible "
               f"range): kept at its nominal value in the estimate "
               f"and drawn over its plausible range in the band, which it then carries" if unseen
               else "")
            + "; measure the mat at a cleaning and give it with --set to be sure")


def importance_sample(problem, estimate: np.ndarray, scale: float, proposals: int, rng,
                      stages: int = STAGES) -> dict:
    """The adaptive importance sample of the posterior of ``problem``'s parameters (fit
    coordinates; see the module docstring): ``stages`` stages of about ``proposals / stages``
    runs, the first from the linearization at ``estimate``, each further one from kernels about
    points resampled from the weighted sample so far (they follow a curved ridge, as turbulence
    and the separation adhesion energy make). Returns the proposals "z" (rows), their normalized
    "weights" (deterministic mixture over all stages, truncated) and their "chi2"."""
    lower, upper, width = problem.lower, problem.upper, problem.width
    residuals = problem.residuals(estimate)
    jacobian = problem.jacobian(estimate, central=True) / math.sqrt(scale)
    gradient = jacobian.T @ (residuals / math.sqrt(scale))
    # the prior's uniform variance (width^2 / 12) regularizes the directions the data do not see
    covariance = np.linalg.inv(jacobian.T @ jacobian + np.diag(12.0 / width ** 2))
    component = Component(np.clip(estimate - covariance @ gradient, lower, upper)[None, :],
                          WIDEN ** 2 * covariance, lower, upper)
    components, counts, zs, chi2 = [], [], [], []
    dim = len(estimate)
    for k in range(stages):
        n = proposals // stages + (proposals % stages if k == stages - 1 else 0)
        if k > 0:
            z = np.vstack(zs)
            weights = _normalized(_log_weights(z, np.concatenate(chi2), scale, components,
                                               counts))
            centre = weights @ z
            spread = (z - centre).T @ ((z - centre) * weights[:, None])
            # Silverman's bandwidth for kernels about the resampled points
            h = ((4.0 / (dim + 2.0)) / (1.0 / np.sum(weights ** 2))) ** (1.0 / (dim + 4.0))
            centres = z[systematic(weights, n - int(round(DEFENSIVE * n)), rng)]
            component = Component(centres, h ** 2 * spread + np.diag((1e-4 * width) ** 2),
                                  lower, upper)
        zs.append(component.draw(n, rng))
        chi2.append(_chi2(problem, zs[-1]))
        components.append(component)
        counts.append(n)
    z, chi2 = np.vstack(zs), np.concatenate(chi2)
    return {"z": z, "weights": _normalized(_log_weights(z, chi2, scale, components, counts)),
            "chi2": chi2}


def systematic(weights: np.ndarray, n: int, rng) -> np.ndarray:
    """``n`` indices drawn by systematic resampling of normalized ``weights`` (each index about
    weight x n times), in random order."""
    positions = (rng.uniform() + np.arange(n)) / n
    rows = np.minimum(np.searchsorted(np.cumsum(weights), positions), len(weights) - 1)
    return rng.permutation(rows)


class Component:
    """A proposal of importance sampling: with the share DEFENSIVE uniform over the box [lower,
    upper], else an equal mixture of normals about ``centres`` (rows) with one ``covariance``,
    truncated to the box (drawn by rejection, its density renormalized by the share of its draws
    that fell inside; one that hardly reaches into the box gives way to the uniform)."""

    def __init__(self, centres, covariance, lower, upper):
        self.centres, self.lower, self.upper = np.asarray(centres, float), lower, upper
        self.volume = float(np.prod(upper - lower))
        self.defensive, self.inside = DEFENSIVE, 1.0
        self._cholesky = np.linalg.cholesky(0.5 * (covariance + covariance.T))

    def draw(self, n: int, rng) -> np.ndarray:
        dim = self.centres.shape[1]
        wanted = n - int(round(self.defensive * n))
        tries = 50 * max(wanted, 1)
        picked = self.centres[rng.integers(len(self.centres), size=tries)]
        stretch = np.sqrt(TAIL / rng.chisquare(TAIL, size=tries))[:, None]
        batch = picked + stretch * (rng.standard_normal((tries, dim)) @ self._cholesky.T)
        ok = np.all((batch >= self.lower) & (batch <= self.upper), axis=1)
        if ok.sum() < wanted:  # the normals lie (almost) outside the box
            self.defensive = 1.0
            return rng.uniform(self.lower, self.upper, size=(n, dim))
        self.inside = float(ok.mean())
        uniform = rng.uniform(self.lower, self.upper, size=(n - wanted, dim))
        return np.vstack([uniform, batch[ok][:wanted]])

    def log_density(self, z: np.ndarray) -> np.ndarray:
        dim = self.centres.shape[1]
        uniform = -math.log(self.volume)
        if self.defensive >= 1.0:
            return np.full(len(z), uniform)
        log_norm = (math.lgamma(0.5 * (TAIL + dim)) - math.lgamma(0.5 * TAIL)
                    - 0.5 * dim * math.log(TAIL * math.pi) - np.sum(np.log(np.diag(self._cholesky)))
                    - math.log(self.inside) - math.log(len(self.centres)))
        log_normal = np.full(len(z), -np.inf)
        for chunk in range(0, len(self.centres), 64):  # points x centres x dim at a time
            d = z[:, None, :] - self.centres[None, chunk:chunk + 64, :]
            solved = np.linalg.solve(self._cholesky, d.reshape(-1, dim).T).T
            squared = np.sum(solved.reshape(len(z), -1, dim) ** 2, axis=2)
            terms = -0.5 * (TAIL + dim) * np.log1p(squared / TAIL)
            log_normal = np.logaddexp(log_normal, np.logaddexp.reduce(terms, axis=1))
        return np.logaddexp(math.log(self.defensive) + uniform,
                            math.log(1.0 - self.defensive) + log_normal + log_norm)


def _chi2(problem, zs: np.ndarray) -> np.ndarray:
    runs = problem.simulate_all(list(zs))
    return np.array([float(np.sum(problem.residuals_of(out) ** 2)) for out in runs])


def _log_weights(z, chi2, scale, stages, counts) -> np.ndarray:
    """log(likelihood / mixture density of all stages' proposals) (the prior is uniform on the
    box: a constant)."""
    total = float(sum(counts))
    mixture = np.logaddexp.reduce([math.log(n / total) + c.log_density(z)
                                   for c, n in zip(stages, counts)], axis=0)
    return -0.5 * chi2 / scale - mixture


def _normalized(log_w: np.ndarray) -> np.ndarray:
    """Normalized weights from their logarithms, each truncated at sqrt(n) times their mean
    (truncated importance sampling, Ionides, J. Comput. Graph. Stat. 17:295, 2008: a proposal
    that lands where the others did not reach cannot take the whole sample)."""
    w = np.exp(log_w - np.max(log_w))
    w = np.minimum(w, math.sqrt(len(w)) * np.mean(w))
    return w / np.sum(w)


def weighted_quantiles(values: np.ndarray, weights: np.ndarray, qs) -> list:
    """Quantiles ``qs`` (0..1) of ``values`` under normalized ``weights`` (the midpoints of
    each value's weight in the sorted cumulative sum, interpolated)."""
    order = np.argsort(values)
    v, w = values[order], weights[order]
    cumulative = np.cumsum(w) - 0.5 * w
    return [float(np.interp(q, cumulative, v)) for q in qs]


def resample(posterior: dict, samples: int, seed: int) -> list:
    """``samples`` parameter sets (name -> value) drawn from the weighted sample by systematic
    resampling (each proposal about weight x samples times)."""
    rows = systematic(np.asarray(posterior["weights"], float), samples,
                      np.random.default_rng(seed))
    names = posterior["names"]
    return [dict(zip(names, posterior["values"][i])) for i in rows]


def band_shares(sets: list, names, y: np.ndarray, variables=None) -> dict:
    """Each parameter's share of the variance of ``y`` over the draws ``sets`` (name -> value;
    Pratt's product measure of a linear regression on the parameters in fit coordinates), and
    "not linear": the share no linear term explains. Empty when y does not vary."""
    y = np.asarray(y, float)
    if len(y) < len(names) + 3 or not np.all(np.isfinite(y)) or np.var(y) <= 0.0:
        return {}
    ranges = [uncertain_of(n, (variables or {}).get(n)) for n in names]
    z = np.array([[r.to_fit(s[r.name]) for r in ranges] for s in sets])
    varying = np.std(z, axis=0) > 0.0
    shares = {n: 0.0 for n in names}
    if varying.any():
        own = lmg_shares(z[:, varying] - z[:, varying].mean(axis=0), y - y.mean())
        for name, share in zip(np.asarray(names)[varying], own):
            shares[str(name)] = float(share)
    shares["not linear"] = float(max(0.0, 1.0 - sum(shares.values())))
    return shares


def lmg_shares(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Each column of ``x``'s share of the variance of ``y`` (both centred) by the LMG measure
    (Lindeman, Merenda and Gold 1980; the Shapley value of R^2, Grömping, Am. Stat. 60:139,
    2006): the gain in R^2 from adding the column to a linear regression, averaged over every
    order of adding the columns. Never negative, and the shares add up to the R^2 of all
    columns, however correlated they are (2^p regressions: p is a handful here)."""
    from itertools import combinations

    p = x.shape[1]
    total = float(y @ y)

    def r2(columns) -> float:
        if not columns:
            return 0.0
        sub = x[:, list(columns)]
        b, *_ = np.linalg.lstsq(sub, y, rcond=None)
        residual = y - sub @ b
        return max(0.0, 1.0 - float(residual @ residual) / total)

    explained = {c: r2(c) for k in range(p + 1) for c in combinations(range(p), k)}
    shares = np.zeros(p)
    for i in range(p):
        for subset, value in explained.items():
            if i in subset:
                continue
            k = len(subset)
            weight = math.factorial(k) * math.factorial(p - k - 1) / math.factorial(p)
            shares[i] += weight * (explained[tuple(sorted(subset + (i,)))] - value)
    return shares


def shares_text(shares: dict) -> str:
    """'deposit_conductivity 61 %, ..., not linear 4 %' (largest first, the rest last)."""
    named = sorted(((n, s) for n, s in shares.items() if n != "not linear"),
                   key=lambda item: -item[1])
    parts = [f"{n} {100 * s:.0f} %" for n, s in named]
    if "not linear" in shares:
        parts.append(f"not linear {100 * shares['not linear']:.0f} %")
    return ", ".join(parts)


def posterior_text(posterior: dict) -> str:
    """The posterior for the terminal: per parameter its role, the estimate's value and the 95 %
    interval of the sample; the nominal test; the effective sample size."""
    lines = [f"band (posterior: {posterior['proposals']} runs of the history, worth "
             f"{posterior['effective_sample_size']:.0f} independent draws):",
             f"  {'parameter':<28} {'role':<7} {'in the estimate':>15} {'95 % of the posterior':>25}"
             f"  prior range"]
    for name, s in posterior["summary"].items():
        interval = f"[{s['low']:.4g}, {s['high']:.4g}]"
        lines.append(f"  {name:<28} {s['role']:<7} {s['estimate']:>15.4g} {interval:>25}  "
                     f"[{s['range'][0]:g}, {s['range'][1]:g}] {s['unit']}".rstrip())
    test = posterior.get("nominal_test")
    if test is not None and not test["rejected"]:
        lines.append(f"  the data do not reject the nominal "
                     + " and ".join(f"{n} {v:g}" for n, v in test["parameters"].items())
                     + f" (chi-square falls by {test['statistic']:.3g} when fitted, below "
                     f"{test['threshold']:.3g}): kept in the estimate, drawn over the prior in "
                     f"the band"
                     + "".join(f"; nor can they identify {n} (kept and drawn the same way)"
                               for n in test.get("not_identified") or []))
    return "\n".join(lines)


def band_table(calibration: dict, sets: list, quantities: dict, variables=None) -> list:
    """What the band of each of ``quantities`` (name -> its value per draw of ``sets``) rests
    on: per parameter drawn (the posterior's, else the covariance's fitted ones) its role
    ("fitted" or "prior"), the value in the estimate, the 95 % interval of the calibration's
    posterior and the parameter's share of each quantity's variance over the draws
    (:func:`band_shares`); then a row "not linear" with what no linear term explains."""
    post = calibration.get("posterior")
    names = post["names"] if post else list(calibration["covariance_fit"]["names"])
    shares = {q: band_shares(sets, names, y, variables) for q, y in quantities.items()}
    rows = []
    for name in names:
        if post:
            s = post["summary"][name]
            row = {"parameter": name, "role": s["role"], "unit": s["unit"],
                   "estimate": s["estimate"], "low": s["low"], "high": s["high"],
                   "range": s["range"]}
        else:
            p = calibration["parameters"][name]
            row = {"parameter": name, "role": "fitted", "unit": p.get("unit", ""),
                   "estimate": p["estimate"], "low": p["low"], "high": p["high"],
                   "range": p["range"]}
        row["shares"] = {q: s.get(name) for q, s in shares.items()}
        rows.append(row)
    rows.append({"parameter": "not linear", "role": "", "unit": "", "estimate": None,
                 "low": None, "high": None, "range": None,
                 "shares": {q: s.get("not linear") for q, s in shares.items()}})
    return rows


UNIDENTIFIED_SHARE = 0.5  # share of a band above which what the data do not identify makes
# the estimate's figure of it arbitrary


def unidentified_estimates(calibration: dict, rows: list) -> dict:
    """The quantities of the band table ``rows`` (:func:`band_table`) whose estimate the data do
    not identify: the fitted parameters the calibration could not identify (a flat direction of
    chi-square: least squares stops anywhere along it, often at a bound) carry more than
    UNIDENTIFIED_SHARE of the quantity's variance over the draws. Quantity -> (those parameters,
    their share); and so do the priors the data cannot identify once they reject the nominal mat
    (its conductivity, left at its nominal value beside a fitted density: a nominal the data
    reject has no standing). A prior of a nominal mat the data do not reject is not among them:
    its value in the estimate is the documented nominal one, not an end point of a valley."""
    lost = [n for n, p in calibration.get("parameters", {}).items() if not p["identified"]]
    test = (calibration.get("posterior") or {}).get("nominal_test") or {}
    if test.get("rejected"):
        lost += list(test.get("not_identified") or [])
    out = {}
    for quantity in (rows[0]["shares"] if rows else {}):
        names = [r["parameter"] for r in rows if r["parameter"] in lost
                 and (r["shares"].get(quantity) or 0.0) > 0.0]
        share = sum(r["shares"][quantity] for r in rows if r["parameter"] in names)
        if share > UNIDENTIFIED_SHARE:
            out[quantity] = (names, share)
    return out


def band_text(rows: list, quantity: str, label: str) -> str:
    """One line: which parameters the band of ``quantity`` rests on and their shares of it."""
    fitted = [r["parameter"] for r in rows if r["role"] == "fitted"]
    priors = [r["parameter"] for r in rows if r["role"] == "prior"]
    shares = {r["parameter"]: r["shares"].get(quantity) for r in rows}
    known = {n: s for n, s in shares.items() if s is not None}
    text = (f"the band rests on the fitted {', '.join(fitted) or 'none'}"
            + (f" and the priors of {', '.join(priors)} (drawn over their plausible ranges as "
               f"far as the data allow)" if priors else ""))
    if known:
        text += f"; shares of the variance of {label}: {shares_text(known)}"
    return text


def write_band_csv(rows: list, path) -> None:
    """The band table (:func:`band_table`) as a CSV: parameter, role, unit, estimate, the
    posterior's 2.5 and 97.5 %, the plausible range, and a share_<quantity> column each."""
    import csv

    quantities = list(rows[0]["shares"]) if rows else []

    def cell(x):
        return "" if x is None else f"{x:.6g}"

    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["parameter", "role", "unit", "estimate", "posterior_p2.5", "posterior_p97.5",
                    "range_low", "range_high"] + [f"share_{q}" for q in quantities])
        for r in rows:
            low, high = r["range"] or (None, None)
            w.writerow([r["parameter"], r["role"], r["unit"], cell(r["estimate"]),
                        cell(r["low"]), cell(r["high"]), cell(low), cell(high)]
                       + [cell(r["shares"][q]) for q in quantities])
