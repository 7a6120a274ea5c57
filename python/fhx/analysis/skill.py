"""fhx skill: how well calibrate + forecast predict synthetic plants whose truth differs in form
from the fitted model, measured.

    fhx skill [--plants NAME ...] [--seeds N ...] [--samples 200] [--docs] [--fmu PATH]

Each synthetic plant is 44 days of hourly dryer exhaust (:func:`varying_exhaust`: a daily swing of
velocity and temperature, the dust over 3.5 days, sensor noise; cleanings after 1, 3, 7 and 14
days, then every 7) run by the FMU with the plant's truth (PLANTS: the model's own form, level 2,
other fibers, another mat, gravity settling, H fins, in-line tubes), and measured as a plant would
(:func:`measure`: heat to 1 %, pressure drop to 2 Pa, the deposit weighed at each cleaning to 3 %).
The first 14 days are calibrated as a user would (`fhx calibrate --scenes auto --fit
turbulence_intensity removal_coefficient`, level 0, from a start away from the truth, with the
posterior of the fitted parameters and the mat's priors, fhx.analysis.posterior); the next
30 days are forecast from today's state over the plant's true exhaust and cleanings (`fhx forecast
--inputs`, 200 draws) and held against the truth: the energy lost to fouling over the 30 days
(estimate, 95 % band, whether the band holds the truth) and the share of hours whose true deposit
lies in the deposit band. Where the calibration fails its adequacy tests the forecast is made
anyway (--accept-misfit) and the table says so.

--docs writes the table into docs/calibration.md (block forecast-skill, dated: it takes minutes,
too long for the test suite, which runs one plant of it: tests/python/test_skill.py).
"""

import math
import sys
import time
from dataclasses import dataclass, field
from datetime import date

import numpy as np

from fhx.analysis.ensemble import MEASURABLE, History, add_dask_arguments, run_many, simulate
from fhx.analysis.posterior import CARRIED, PROPOSALS

HELP = "forecast skill on synthetic plants whose truth differs in form from the fitted model"

DOC = "docs/calibration.md"
DOC_BLOCK = "forecast-skill"
HISTORY_DAYS, FORECAST_DAYS = 14, 30
CLEANING_DAYS = (1, 3, 7, 14, 21, 28, 35, 42)  # intervals of 2, 4, 7 days in the history
# The truth every plant starts from (the three deposit parameters; a removal that levels the
# deposit off within days, faster than the FMU's default), and the
# start of the fit away from it.
TRUTH = {"turbulence_intensity": 0.15, "separation_adhesion_energy": 0.5,
         "removal_coefficient": 2e-5}
START = {"turbulence_intensity": 0.25, "separation_adhesion_energy": 0.7,
         "removal_coefficient": 6e-5}
FIT = ("turbulence_intensity", "removal_coefficient")
# How the plants are measured (1 sigma, as `fhx calibrate --sigma` takes it): heat to 1 %, the
# pressure drop to 2 Pa, a weighed deposit to 3 %.
SIGMA = {"recovered_heat": "1%", "pressure_drop": "2", "deposited_mass": "3%"}


@dataclass(frozen=True)
class Plant:
    """A synthetic plant: ``name`` (the table's first cell), what differs from the fitted model,
    the parameters of its truth on top of TRUTH (``fidelity`` among them), whether it is
    calibrated with --scenes auto (else in the FMU's default scene), and the speed of its
    exhaust (a factor on the velocity)."""

    name: str
    truth: dict = field(default_factory=dict)
    scenes: bool = True  # calibrated with --scenes auto
    speed: float = 1.0  # the exhaust's velocity over varying_exhaust's (3 +- 0.4 m/s)

    def parameters(self) -> dict:
        return {"fidelity": 0, **TRUTH, **self.truth}


PLANTS = [
    Plant("the model's own form"),
    Plant("truth at level 2 (2-D trajectories)", {"fidelity": 2}),
    Plant("finer, wider fibers (70-250 um)",
          {"particle_size_min": 70e-6, "particle_size_max": 250e-6}),
    Plant("a denser, more conducting mat (300 kg/m3, 0.12 W/(m K))",
          {"deposit_density": 300.0, "deposit_conductivity": 0.12}),
    # at 3 m/s the gas's shear lifts most settled fibers again: settling shows at a slower gas
    Plant("gravity settling (horizontal fins), gas at 1.5 m/s", {"gravity_settling": True},
          speed=0.5),
    Plant("gravity settling, 1.5 m/s, calibrated without --scenes", {"gravity_settling": True},
          scenes=False, speed=0.5),
    Plant("H fins", {"fin_type": 2}),
    Plant("in-line tubes (the model's default is staggered)", {"tube_layout": 1}),
    Plant("level 2, fibers 70-250 um, mat 300 kg/m3",
          {"fidelity": 2, "particle_size_min": 70e-6, "particle_size_max": 250e-6,
           "deposit_density": 300.0}),
]


def varying_exhaust(days: int, seed: int, cleaning_days=CLEANING_DAYS) -> History:
    """Hourly rows of a dryer's exhaust: a daily swing of velocity (3 +- 0.4 m/s) and
    temperature (80 +- 4 degC), dust 150 mg/m3 +- 20 % over 3.5 days, sensor noise on all three,
    cleanings at ``cleaning_days``."""
    rng = np.random.default_rng(seed)
    hours = np.arange(0, days * 24 + 1)
    phase = 2.0 * np.pi * (hours % 24) / 24.0
    n = len(hours)
    cleaning = np.zeros(n)
    cleaning[[d * 24 for d in cleaning_days if d * 24 < n]] = 1.0
    return History(hours * 3600.0, {
        "gas_velocity": 3.0 + 0.4 * np.sin(phase) + 0.1 * rng.standard_normal(n),
        "gas_temperature": 353.15 + 4.0 * np.sin(phase - 1.2) + 0.5 * rng.standard_normal(n),
        "dust_concentration": 150e-6 * (1.0 + 0.2 * np.sin(2.0 * np.pi * hours / 84.0))
        * (1.0 + 0.05 * rng.standard_normal(n)),
        "cleaning": cleaning,
    })


def at_speed(history: History, factor: float) -> History:
    """``history`` with its gas velocity times ``factor``."""
    if factor == 1.0:
        return history
    return History(history.times, {**history.inputs,
                                   "gas_velocity": factor * history.inputs["gas_velocity"]})


def measure(true: dict, history: History, seed: int, weighed: bool = True):
    """The truth's outputs ``true`` with noise, and their sigmas: heat 1 %, pressure drop 2 Pa,
    the deposit weighed to 3 % in each cleaning row (before the cleaning)."""
    from fhx.analysis.calibrate import sigma_values

    rng = np.random.default_rng(seed)
    n = len(history.times)
    measured = {
        "recovered_heat": true["recovered_heat"] * (1.0 + 0.01 * rng.standard_normal(n)),
        "pressure_drop": true["pressure_drop"] + 2.0 * rng.standard_normal(n),
    }
    if weighed:
        rows = history.inputs["cleaning"] > 0.5
        mass = np.full(n, np.nan)
        mass[rows] = true["deposited_mass"][rows] * (1.0 + 0.03 * rng.standard_normal(rows.sum()))
        measured["deposited_mass"] = mass
    return measured, {n: sigma_values(v, SIGMA[n]) for n, v in measured.items()}


def relative_sigma(sigma: dict) -> dict:
    """The outputs of ``sigma`` whose SIGMA is relative: name -> (fraction, floor), what
    fhx.analysis.calibrate.reweighted takes, with `fhx calibrate`'s default floors (SIGMA_FLOOR:
    far below these plants' sigmas, but a fitted run that predicts 0 gets no zero sigma)."""
    from fhx.analysis.calibrate import SIGMA_FLOOR, relative_fraction

    fractions = {n: relative_fraction(SIGMA[n]) for n in sigma}
    return {n: (f, SIGMA_FLOOR[n]) for n, f in fractions.items() if f}


def write_measured_csv(path, history: History, measured: dict) -> None:
    """A synthetic history as a plant would export it: hours, degC, mg/m3, kW, Pa, g, empty
    cells where nothing was weighed (what `fhx calibrate` reads)."""
    import csv

    mass = measured.get("deposited_mass", np.full(len(history.times), np.nan))
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["time[h]", "gas_velocity", "gas_temperature[degC]",
                    "dust_concentration[mg/m3]", "cleaning", "recovered_heat[kW]",
                    "pressure_drop", "deposited_mass[g]"])
        for i, t in enumerate(history.times):
            w.writerow([f"{t / 3600:g}", f"{history.inputs['gas_velocity'][i]:.6f}",
                        f"{history.inputs['gas_temperature'][i] - 273.15:.6f}",
                        f"{history.inputs['dust_concentration'][i] * 1e6:.6f}",
                        int(history.inputs["cleaning"][i]),
                        f"{measured['recovered_heat'][i] / 1e3:.8f}",
                        f"{measured['pressure_drop'][i]:.6f}",
                        "" if np.isnan(mass[i]) else f"{mass[i] * 1e3:.6f}"])


def write_history(fmu, path, days: int = HISTORY_DAYS, seed: int = 1) -> None:
    """The first plant's (the model's own form) measured history of ``days`` as a CSV: the input
    of the timing of calibrate, forecast and schedule in docs/calibration.md."""
    history = varying_exhaust(days, seed)
    true = simulate(fmu, history, PLANTS[0].parameters(), MEASURABLE)
    write_measured_csv(path, history, measure(true, history, seed + 1)[0])


def part(history: History, first: int, last: int) -> History:
    """Rows ``first`` to ``last`` (inclusive) of ``history``, times kept."""
    return History(history.times[first:last + 1],
                   {n: np.asarray(v)[first:last + 1] for n, v in history.inputs.items()})


def evaluate(fmu, plant: Plant, variables: dict, samples: int = 200, seed: int = 1,
             proposals: int = PROPOSALS, client=None) -> dict:
    """One plant through calibrate (--scenes auto) and forecast, against its truth: a row of the
    skill table as a dict (see :func:`markdown`); the runs on ``client`` when given (as the
    commands run them: fhx.analysis.ensemble.client_if_worth_it)."""
    from fhx.analysis.calibrate import fit_scenes, json_ready, reweighted, scene_candidates
    from fhx.analysis.forecast import dust_free, forecast
    from fhx.analysis.posterior import with_posterior

    started = time.perf_counter()
    whole = at_speed(varying_exhaust(HISTORY_DAYS + FORECAST_DAYS, seed), plant.speed)
    today = HISTORY_DAYS * 24
    truth = plant.parameters()
    outputs = list(MEASURABLE) + ["recovered_energy"]
    true = simulate(fmu, whole, truth, outputs)
    clean = simulate(fmu, dust_free(whole), truth, outputs)
    history = part(whole, 0, today)
    measured, sigma = measure({n: v[:today + 1] for n, v in true.items()}, history, seed + 1)
    scenes = scene_candidates("auto", {}, variables) if plant.scenes else [{}]
    c = fit_scenes(fmu, history, measured, sigma, FIT, scenes=scenes, variables=variables,
                   start=START, client=client)
    c, sigma = reweighted(fmu, history, measured, sigma, relative_sigma(sigma), c,
                          variables=variables, client=client)
    c = json_ready(with_posterior(fmu, history, measured, sigma, c, variables=variables,
                                  proposals=proposals, seed=seed + 3, client=client))
    result = forecast(fmu, c, part(whole, today, len(whole.times) - 1), samples, seed + 2,
                      variables=variables, client=client)
    ahead = result["part"] == "forecast"
    lost = (clean["recovered_energy"] - true["recovered_energy"]) / 3.6e6
    true_lost = float(lost[-1] - lost[today])
    energy = result["series"]["energy_lost_kWh"]
    band = (float(energy["percentiles"][2.5][-1]), float(energy["percentiles"][97.5][-1]))
    deposit = result["series"]["deposited_mass_g"]
    true_g = true["deposited_mass"][today:] * 1e3
    inside = (deposit["percentiles"][2.5][ahead] <= true_g) & \
        (true_g <= deposit["percentiles"][97.5][ahead])
    kept = c["scenes"]["table"][c["scenes"]["kept"]]["scene"]
    switches = kept if plant.scenes else {n: _default(variables[n]) for n in
                                          scene_candidates("auto", {}, variables)[0]}
    truth_scene = {n: truth.get(n, _default(variables[n])) for n in switches}
    excess = (truth_excess(fmu, history, measured, sigma, c, truth, variables, client)
              if switches == truth_scene else None)
    return {
        "plant": plant.name,
        "scene": kept,
        "scene_found": switches == truth_scene,
        "scenes_searched": plant.scenes,
        "reduced_chi_square": c["residuals"]["reduced_chi_square"],
        "adequate": c["adequacy"]["adequate"],
        "true_energy_lost_kWh": true_lost,
        "energy_lost_kWh": float(energy["estimate"][-1]),
        "error": float(energy["estimate"][-1]) / true_lost - 1.0 if true_lost else math.nan,
        "band_kWh": band,
        "band_holds": band[0] <= true_lost <= band[1],
        "not_identified": result["not_identified"].get("energy_lost_kWh", []),
        "deposit_hours_in_band": float(np.mean(inside)),
        "mat": mat_cell(c, result["band"]),
        "truth_excess": excess,
        "seconds": time.perf_counter() - started,
    }


def truth_excess(fmu, history, measured, sigma, calibration: dict, truth: dict, variables,
                 client=None):
    """How far the truth lies from the calibration's optimum in its own likelihood: chi-square
    at the truth's values of every parameter the posterior samples, over the least chi-square of
    all of them fitted (the nominal mat's refit), with the number of those parameters. For a
    right likelihood it is a chi-square with that many degrees of freedom (mean: that number);
    None where the refit left a parameter unfitted (not identified)."""
    from fhx.analysis.calibrate import Problem
    from fhx.analysis.uncertain import uncertain_of

    posterior = calibration["posterior"]
    test = posterior["nominal_test"]
    if test is None or test["not_identified"]:
        return None
    names = posterior["names"]
    # rejected: the calibration is the refit of them all (perhaps in another scene, rescened)
    least = (calibration["residuals"]["chi_square"] if test["rejected"]
             else test["chi_square_fitted"])
    ranges = [uncertain_of(n, variables.get(n)) for n in names]
    problem = Problem(fmu, history, measured, sigma, names, ranges,
                      {**calibration["fixed"], "fidelity": int(calibration["fidelity"])}, client)
    at_truth = [r.to_fit(truth.get(r.name, _default(variables[r.name]))) for r in ranges]
    chi2 = float(np.sum(problem.residuals(np.array(at_truth)) ** 2))
    return {"excess": chi2 - least, "parameters": len(names)}


def _default(variable):
    from fhx.analysis.calibrate import default_of

    return default_of(variable)


NARROWED = 0.5  # a posterior 95 % interval below this share of the prior's range: the data see it


def mat_cell(calibration: dict, band: list) -> str:
    """How the forecast treats the deposit mat (posterior.CARRIED): drawn from its prior (and how
    far the data narrow it) and its share of the energy band, or fitted because the data reject
    the nominal mat."""
    test = calibration["posterior"]["nominal_test"]
    share = sum(r["shares"].get("energy_lost_kWh") or 0.0 for r in band
                if r["parameter"] in CARRIED)
    if test is not None and test["rejected"]:
        return (f"fitted: the data reject the nominal (χ² −{test['statistic']:.3g}); "
                f"{100 * share:.0f} % of the band")
    summary = calibration["posterior"]["summary"]
    narrowed = [f"{n.replace('deposit_', '')} to {100 * summary[n]['narrowed']:.2g} %"
                for n in CARRIED if n in summary and summary[n]["narrowed"] < NARROWED]
    seen = f" narrowed by the data ({', '.join(narrowed)} of its range)" if narrowed else ""
    return f"prior{seen}: {100 * share:.0f} % of the band"


HEADER = ("| truth differs by | scene kept | fit | the mat | 30-day energy lost: truth | "
          "forecast (error) | 95 % band (from the forecast) | band holds | "
          "hours with the true deposit in its band |")


def row_text(r: dict) -> str:
    scene = ", ".join(f"{n.replace('_', ' ')} {int(v) if isinstance(v, bool) else v}"
                      for n, v in r["scene"].items()) or "the default (not searched)"
    found = "" if r["scene_found"] else " (not the truth's)"
    fit = (f"reduced χ² {r['reduced_chi_square']:.3g}, "
           + ("adequate" if r["adequate"] else "**misfit: forecast refused** (made with "
              "--accept-misfit)"))
    low, high = r["band_kWh"]
    estimate = r["energy_lost_kWh"]
    spread = (f" ({100 * (low / estimate - 1):+.0f} %, {100 * (high / estimate - 1):+.0f} %)"
              if estimate > 0 else "")
    figure = f"{estimate:.4g} kWh ({100 * r['error']:+.1f} %)"
    if r.get("not_identified"):
        figure = (f"**not identified** (the data cannot identify "
                  f"{' and '.join(n.replace('_', ' ') for n in r['not_identified'])}): {figure}")
    return (f"| {r['plant']} | {scene}{found} | {fit} | {r['mat']} | "
            f"{r['true_energy_lost_kWh']:.4g} kWh | {figure} | {low:.4g}–{high:.4g}{spread} | "
            f"{'yes' if r['band_holds'] else '**no**'} | {100 * r['deposit_hours_in_band']:.0f} % |")


def coverage_text(rows: list) -> str:
    """One plant's rows over several seeds in a line: how many bands held the truth (the
    coverage of a 95 % band: about 19 in 20 if the posterior is right), the errors at the
    estimate, the share of hours with the true deposit in its band."""
    held = sum(r["band_holds"] for r in rows)
    errors = np.array([100 * r["error"] for r in rows])
    hours = np.mean([r["deposit_hours_in_band"] for r in rows])
    excess = [r["truth_excess"] for r in rows if r.get("truth_excess")]
    likelihood = ""
    if excess:
        k = excess[0]["parameters"]
        values = [e["excess"] for e in excess]
        likelihood = (f"; chi-square at the truth over the optimum of all {k} parameters "
                      f"{np.mean(values):.3g} on average over {len(values)} seeds (a right "
                      f"likelihood: {k}), {', '.join(f'{v:.3g}' for v in values)}")
    return (f"{rows[0]['plant']}: the 95 % band of the 30-day energy lost held the truth in "
            f"{held} of {len(rows)} seeds; error at the estimate {np.median(errors):+.2f} % "
            f"median, {errors.min():+.2f} to {errors.max():+.2f} %; true deposit in its band "
            f"{100 * hours:.0f} % of the hours{likelihood}")


def markdown(rows: list, samples: int) -> str:
    lines = [HEADER, "|---" * (HEADER.count("|") - 1) + "|"] + [row_text(r) for r in rows]
    lines.append("")
    lines.append(f"(measured {date.today().isoformat()} with `fhx skill --docs`: {PROPOSALS} "
                 f"proposals of each posterior, {samples} draws, level 0 fitted, "
                 f"{sum(r['seconds'] for r in rows):.0f} s for the {len(rows)} plants)")
    return "\n".join(lines) + "\n"


def add_arguments(parser) -> None:
    from fhx.reports.doc_tables import add_docs_argument

    parser.add_argument("--plants", nargs="+", metavar="NAME", default=None,
                        help="the plants to run, by the start of their name (default: all)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1], metavar="N",
                        help="run each plant with each of these seeds of its exhaust and its "
                             "measurement noise (default 1, the table's): with several, a row "
                             "per seed and per plant how often the bands held (their coverage)")
    parser.add_argument("--samples", type=int, default=200,
                        help="draws of each forecast (default 200)")
    parser.add_argument("--write-history", default=None, metavar="CSV",
                        help=f"only write the first plant's {HISTORY_DAYS}-day measured history "
                             f"as a CSV (what fhx calibrate reads), and stop")
    add_dask_arguments(parser, cluster_by_default=False)
    add_docs_argument(parser, DOC)


def run(args) -> int:
    from fmpy import read_model_description

    from fhx.common import FhxError, locate_fmu

    fmu = str(locate_fmu(args.fmu))
    if args.write_history:
        write_history(fmu, args.write_history)
        print(f"wrote {args.write_history}", file=sys.stderr)
        return 0
    md = read_model_description(fmu)
    variables = {v.name: v for v in md.modelVariables}
    plants = [p for p in PLANTS
              if not args.plants or any(p.name.startswith(n) for n in args.plants)]
    if not plants:
        raise FhxError("--plants: none of " + ", ".join(p.name for p in PLANTS) + " matches")
    if args.docs and (len(plants) != len(PLANTS) or args.seeds != [1]):
        raise FhxError("--docs writes the whole table: run every plant (no --plants) with the "
                       "default seed (no --seeds)")
    from fhx.analysis.ensemble import client_if_worth_it, close_client

    rows = []
    print(HEADER)
    client = client_if_worth_it(args, 0)
    try:
        for plant in plants:
            for seed in args.seeds:
                rows.append(evaluate(fmu, plant, variables, args.samples, seed=seed,
                                     client=client))
                print((f"seed {seed}: " if len(args.seeds) > 1 else "") + row_text(rows[-1]),
                      flush=True)
    finally:
        close_client(client)
    if len(args.seeds) > 1:
        print()
        for plant in plants:
            print(coverage_text([r for r in rows if r["plant"] == plant.name]))
    if args.docs:
        from fhx.reports import doc_tables

        doc_tables.write(DOC_BLOCK, DOC, markdown(rows, args.samples))
        print(f"wrote the table into {DOC}", file=sys.stderr)
    return 0
