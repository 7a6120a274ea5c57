"""Forecast skill (fhx.analysis.skill): one synthetic plant of `fhx skill`'s table, the one whose
truth differs from the fitted model in the fibers (70-250 um instead of 95-200 um), through
calibrate --scenes auto and a 30-day forecast from today over its true exhaust: the default scene
is found, the fit passes its tests, the energy lost is within 10 % of the truth and the band holds
it and the true deposit in every hour. The whole table (nine plants, minutes) is `fhx skill
--docs`'s, dated in docs/calibration.md."""

from fhx.analysis import skill
from fhx.reports import doc_tables


def test_a_plant_with_other_fibers_is_forecast_within_10_percent(fmu_path, model_description):
    variables = {v.name: v for v in model_description.modelVariables}
    [plant] = [p for p in skill.PLANTS if p.name.startswith("finer, wider fibers")]
    r = skill.evaluate(str(fmu_path), plant, variables, samples=60, proposals=400)
    assert r["scene"] == {"gravity_settling": False, "fin_type": 1, "tube_layout": 2}
    assert r["scene_found"]
    assert r["adequate"]
    assert abs(r["error"]) < 0.10, r
    assert r["band_holds"] and r["deposit_hours_in_band"] > 0.95, r
    # the refit leaves the conductivity unfitted (its range, not the data, bounds it): no
    # optimum of all the posterior's parameters to hold the truth's chi-square against
    assert r["not_identified"] == ["deposit_conductivity"] and r["truth_excess"] is None
    row = skill.row_text(r)
    assert row.startswith("| finer, wider fibers (70-250 um) | gravity settling 0, fin type 1, "
                          "tube layout 2 | ")
    assert row.count("|") == skill.HEADER.count("|")


def test_the_docs_hold_the_whole_table():
    text = doc_tables.block(skill.DOC_BLOCK, skill.DOC)
    lines = text.splitlines()
    assert lines[0] == skill.HEADER
    assert [line.split(" | ")[0][2:] for line in lines[2:2 + len(skill.PLANTS)]] == [
        p.name for p in skill.PLANTS]
    assert "with `fhx skill --docs`" in lines[-1]


def test_coverage_over_seeds_counts_the_bands_that_held():
    """`fhx skill --seeds`: per plant, how many of its seeds' bands held the truth, the errors
    at the estimate and the share of hours with the true deposit in its band."""
    rows = [{"plant": "p", "band_holds": held, "error": error, "deposit_hours_in_band": hours,
             "truth_excess": excess}
            for held, error, hours, excess in (
                (True, 0.001, 1.0, {"excess": 2.5, "parameters": 4}),
                (False, 0.0105, 0.5, {"excess": 9.91, "parameters": 4}),
                (True, -0.005, 1.0, None))]
    assert skill.coverage_text(rows) == (
        "p: the 95 % band of the 30-day energy lost held the truth in 2 of 3 seeds; error at "
        "the estimate +0.10 % median, -0.50 to +1.05 %; true deposit in its band 83 % of the "
        "hours; chi-square at the truth over the optimum of all 4 parameters 6.21 on average "
        "over 2 seeds (a right likelihood: 4), 2.5, 9.91")


def test_fhx_skill_docs_refuses_a_part_of_the_table_before_running_it(fmu_path, capsys):
    from fhx import cli

    assert cli.main(["skill", "--fmu", str(fmu_path), "--docs", "--seeds", "1", "2"]) != 0
    assert "--docs writes the whole table" in capsys.readouterr().err
