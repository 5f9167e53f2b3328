"""Each study's claims, as its findings module builds them for the notebook's verdict cell:
named after the artefact, every check a named function (no lambda), with kinds, budgets,
gates and tolerances; and the checks added with them hold and fail on constructed results
(or, for the tabulations, hold on the workbook's own tables)."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from constructed import seed_rows

import thesis_lib.workbook.full_settings as settings_findings
import thesis_lib.workbook.headline as headline_findings
from thesis_lib import experiments
from thesis_lib.agents import catalogue
from thesis_lib.agents.horizon import SET_B, AdaptiveHorizon
from thesis_lib.experiments import ch3_gradient_descent as gradient_descent
from thesis_lib.experiments.ch3_gradient_descent import findings as gradient_findings
from thesis_lib.experiments.ch6_falling_ball import findings as falling_ball_findings
from thesis_lib.experiments.ch6_parameters import findings as parameter_findings
from thesis_lib.experiments.ch6_sequence_tasks import findings as sequence_findings
from thesis_lib.experiments.tabulations import findings_ch2_joystick_reward as joystick_findings
from thesis_lib.experiments.tabulations import findings_ch2_socnav_snapshots as snapshot_findings
from thesis_lib.experiments.tabulations import findings_ch4_algorithms as algorithm_findings
from thesis_lib.experiments.tabulations import findings_ch7_compared_models as model_findings
from thesis_lib.experiments.tabulations import findings_ch7_entropy_horizon as horizon_findings
from thesis_lib.statistics import claims as claims_mod
from thesis_lib.statistics.claims import CONSISTENCY, FAILS, HOLDS, Claim, evaluate
from thesis_lib.workbook import tables, thesis
from thesis_lib.workbook.registry import REGISTRY

#: Every study's findings module (``<study>.findings``; ``tabulations.findings_<name>``),
#: and the two pages that read the workbook itself (the headline claims, the full settings).
MODULES = [importlib.import_module(info.name) for info in
           pkgutil.walk_packages(experiments.__path__, f"{experiments.__name__}.")
           if info.name.rpartition(".")[2].startswith("findings")] + [
               headline_findings, settings_findings]  # the workbook's own two pages
BUILDERS = [(m.__name__.rpartition(".")[2], name, fn) for m in MODULES
            for name, fn in inspect.getmembers(m, inspect.isfunction)
            if name.endswith("_claims") and fn.__module__ == m.__name__]


def _verdicts(claims: list[Claim], budget: str = "full") -> list[str]:
    return [v.verdict for v in evaluate(claims, budget)]


def _named(claims: list[Claim]) -> None:
    """What every builder promises: named checks, stated tolerances, unique texts."""
    assert claims and len({c.text for c in claims}) == len(claims)
    for c in claims:
        assert claims_mod.check_name(c.check) != "<lambda>", c.text
        assert c.tolerance, c.text


def _artefact(builder: str) -> str:
    """``<artefact id>_claims``, or the id itself when it ends so (``headline_claims``)."""
    ids = {a.id for a in REGISTRY}
    return builder if builder in ids else builder.removesuffix("_claims")


def test_every_builder_is_named_after_a_registered_artefact():
    ids = {a.id for a in REGISTRY}
    assert len(BUILDERS) >= 30
    for module, name, _ in BUILDERS:
        assert _artefact(name) in ids, f"{module}.{name}"
    built = {_artefact(name) for _, name, _ in BUILDERS}
    assert built == ids, ids - built  # every artefact's verdict cell has a builder


# ----- the tabulations: their checks hold on the workbook's own tables -----------------
def test_table_4_1_holds_on_the_catalogue_and_fails_on_a_changed_row():
    ours = pd.DataFrame([{"algorithm": a.name if a.name == a.abbrev else f"{a.name} ({a.abbrev})",
                          "model_type": a.model_type, "policy_type": a.policy_type}
                         for a in (catalogue.ALGORITHMS[k] for k in catalogue.TABLE_4_1)])
    published = thesis.load("table_4_1")
    table = tables.compare_text(ours, published, on="algorithm",
                                columns=["model_type", "policy_type"])
    claims = algorithm_findings.table_4_1_claims(ours, published, table)
    _named(claims)
    assert _verdicts(claims, "smoke") == [HOLDS, HOLDS]
    assert {c.kind for c in claims} == {CONSISTENCY}
    assert not algorithm_findings.every_row_agrees(table.assign(agrees=[False] + [True] * (
        len(table) - 1)))
    assert not algorithm_findings.catalogue_covers(published, ours.iloc[1:])


def test_table_7_1_holds_for_set_b_and_a_falling_rule_fails():
    rule = AdaptiveHorizon(SET_B)
    ours = pd.DataFrame([{"entropy_min": lo, "entropy_max": hi, "at_min": rule(lo),
                          "just_below_max": rule(np.nextafter(hi, -np.inf))}
                         for lo, hi, _ in rule.bins()])
    published = thesis.load("table_7_1")
    ranges = ["entropy_min", "entropy_max"]
    table = tables.beside_thesis(
        tables.summarize_seeds(ours.assign(seed=0, prediction_horizon_steps=ours["at_min"]),
                               by=ranges, metrics=["prediction_horizon_steps"]),
        tables.thesis_long(published, ranges, ["prediction_horizon_steps"]),
        on=[*ranges, "metric"], budget="smoke", budget_independent=True)
    grid = np.arange(-0.5, 3.0, 0.01)
    claims = horizon_findings.table_7_1_claims(table, published, ours, rule, grid)
    _named(claims)
    assert _verdicts(claims, "smoke") == [HOLDS] * 3
    def falling(entropy):  # a rule that shortens the horizon as the entropy grows
        return 10 - rule(entropy)

    assert not horizon_findings.never_shorter_when_more_uncertain(falling, grid)
    assert not horizon_findings.ranges_match(table.iloc[1:], published)


def test_table_7_2_holds_on_the_catalogue():
    claims = model_findings.table_7_2_claims(pd.DataFrame({"agrees": [True] * 8}),
                                             thesis.load("table_7_2"))
    _named(claims)
    assert _verdicts(claims, "smoke") == [HOLDS, HOLDS]
    assert model_findings.adaptive_models() == [model_findings.PROPOSED]
    assert not model_findings.only_the_proposed_adapts(
        [SimpleNamespace(name="x", horizon_method="Adaptive")])


def test_figs_2_1_7_10_reads_the_lite_row():
    table = pd.DataFrame({"world": ["SocNavGym-v1 (chapters 2, 5)",
                                    snapshot_findings.LITE_WORLD], "obs_size": [23, 24]})
    claims = snapshot_findings.figs_2_1_7_10_claims(table)
    _named(claims)
    assert _verdicts(claims, "smoke") == [HOLDS, HOLDS]
    assert evaluate(claims, "smoke")[0].detail == "24-D"
    assert not snapshot_findings.observes(table.assign(obs_size=[23, 23]), 24)
    assert not snapshot_findings.discrete_actions(5)


def test_fig_3_2_holds_on_the_study_and_is_not_comparable_without_its_step_sizes():
    results, _ = gradient_descent.study([0.05, 0.3, 1.05], 0.3, [0, 1], steps=60,
                                        grad_noise=0.05)
    claims = gradient_findings.fig_3_2_claims(results)
    _named(claims)
    assert _verdicts(claims, "smoke") == [HOLDS] * 4
    stable_only, _ = gradient_descent.study([0.3], 0.3, [0], steps=60, grad_noise=0.05)
    verdicts = evaluate(gradient_findings.fig_3_2_claims(stable_only), "smoke")
    assert [v.why_not for v in verdicts] == ["", "data", "data", ""]
    slow_first = results.assign(steps_to_tol=np.where(results["lr"] == 0.05, 1.0, 9.0))
    assert not gradient_findings.larger_steps_reach_sooner(slow_first)


def test_headline_page_checks_its_rows_and_section_8_2_against_its_tables():
    said = thesis.load("prose_headline_claims").set_index("quantity")["value"].astype(float)
    tables_7 = {t: thesis.load(t) for t in ("table_7_3", "table_7_5", "table_7_6")}
    claims = headline_findings.headline_claims(pd.DataFrame({"verdict": ["holds"]}), said,
                                               tables_7)
    _named(claims)
    verdicts = evaluate(claims, "smoke")
    assert [v.verdict for v in verdicts] == [HOLDS, FAILS, FAILS, FAILS]  # 9.5, 15, 2 %
    assert {v.kind for v in verdicts} == {CONSISTENCY}
    assert [v.detail for v in verdicts[1:]] == [
        "Table 7.3 gives 3.5 %",
        "Table 7.5 gives +5.0 points over the fixed horizon (+5.6% relative; over SAC +5.2 "
        "points)", "Table 7.6 gives -7.9 % (less time, not more)"]
    assert not headline_findings.every_headline_has_a_row(
        pd.concat([said, pd.Series({"a claim nobody tests": 1.0})]))


def test_full_settings_need_a_reason_for_each_difference():
    stated = pd.DataFrame({"artefact": ["a", "b"], "setting": ["steps", "seeds"],
                           "agrees": [True, False], "reason": ["", "env steps, not episodes"]})
    claims = settings_findings.full_settings_claims(stated)
    _named(claims)
    verdicts = evaluate(claims, "smoke")
    assert [v.verdict for v in verdicts] == [HOLDS, FAILS]
    assert verdicts[1].detail == "1 of 2 agree; differ: b seeds"
    assert not settings_findings.every_difference_explained(stated.assign(reason=""))


# ----- checks added for the notebooks' former lambdas ---------------------------------
def test_fig_2_3_stand_in_pays_for_progress():
    trace = pd.DataFrame({"seed": [0, 0, 0], "reward_fn": ["discomfort"] * 3,
                          "step": [1, 2, 3], "reward": [0.1, 0.2, 0.3]})
    summary = pd.DataFrame({"corr_with_progress": [0.8]}, index=["discomfort"])
    claims = joystick_findings.fig_2_3_claims(trace, summary)
    _named(claims)
    verdicts = evaluate(claims, "smoke")
    assert [v.outcome for v in verdicts] == [HOLDS, HOLDS, HOLDS]
    assert [v.why_not for v in verdicts] == ["data", "data", ""]  # the stand-in's
    assert not joystick_findings.pays_for_progress(summary * -1)


def test_table_6_2_presets_need_every_setting_of_every_task():
    published = pd.DataFrame({"task": ["MNIST", "IMDB"]})
    table = pd.DataFrame({"delta": [0.0] * 8})
    assert sequence_findings.presets_match_table_6_2(table, published)
    assert not sequence_findings.presets_match_table_6_2(table.iloc[1:], published)
    assert not sequence_findings.presets_match_table_6_2(table.assign(delta=[1.0] + [0.0] * 7),
                                                         published)
    claims = sequence_findings.table_6_2_claims(table, published)
    _named(claims)
    assert evaluate(claims, "smoke")[0].detail == "8 of 8 agree"


def test_table_6_7_claims_read_counts_speed_and_training():
    rows = pd.concat([
        seed_rows({"CGLSTM": [90.2, 90.3, 90.25], "LSTM": [89.3, 89.2, 89.25]},
                  "test_accuracy_pct", task="Fashion-MNIST"),
        seed_rows({"CGLSTM": [99.1, 99.12, 99.11], "LSTM": [99.0, 99.02, 99.01]},
                  "test_accuracy_pct", task="MNIST")], ignore_index=True)
    rows = rows.assign(train_time_s=100.0, best_epoch=3, epochs_run=5)
    counts = pd.DataFrame({"model": ["CGLSTM", "LSTM"], "hidden": [128, 160],
                           "ours": [100, 200], "ours − 4H": [100 - 512, 200 - 640],
                           "thesis (§6.4.4)": [100 - 512, 200 - 640]})
    speed = pd.DataFrame({"model": ["nn.LSTM", sequence_findings.CAUSAL_CELL],
                          "x_first": [1.0, 1.4]})
    speed.attrs["threads"] = 1
    claims = sequence_findings.table_6_7_claims(rows, counts, speed, ["mnist", "fashion_mnist"])
    _named(claims)
    verdicts = evaluate(claims, "small")
    assert [v.verdict for v in verdicts] == [HOLDS, HOLDS, HOLDS, HOLDS, HOLDS]
    assert "met" in verdicts[1].gate and "0 of 12 runs still improving" in verdicts[1].gate
    assert verdicts[4].detail == "1.40 × at batch 128 × 28 × 128, 1 threads"
    assert not sequence_findings.cell_within_target(speed.assign(x_first=[1.0, 1.6]))
    assert sequence_findings.still_improving(rows.assign(best_epoch=5)) == ["CGLSTM", "LSTM"]
    p = sequence_findings.matched_two_sided_p(rows, "fashion_mnist")
    assert 0 < p < 0.01
    assert np.isnan(sequence_findings.matched_two_sided_p(rows[rows["seed"] == 0], "mnist"))
    unmatched = counts.assign(**{"thesis (§6.4.4)": [0, 0]})
    assert not sequence_findings.matched_counts_are_ours_minus_a_bias(unmatched)
    fewer = sequence_findings.table_6_7_claims(rows, counts, speed, ["mnist"])
    assert [v.why_not for v in evaluate(fewer, "small")][1:3] == ["data", ""]


def test_table_6_8_has_no_claim_without_the_cglstm():
    rows = seed_rows({"CGLSTM": [99.0, 99.1, 99.2], "GRU": [98.0, 98.1, 98.2]},
                     "test_accuracy_pct", task="MNIST").assign(best_epoch=1, epochs_run=3)
    claims = sequence_findings.table_6_8_claims(rows, ["mnist"], ["cglstm", "gru"], {})
    _named(claims)
    assert _verdicts(claims) == [HOLDS]
    assert sequence_findings.table_6_8_claims(rows, ["mnist"], ["gru"], {}) == []
    standin = sequence_findings.table_6_8_claims(rows, ["mnist"], ["cglstm"], {"MNIST": True})
    assert evaluate(standin, "full")[0].why_not == "data"


def test_falling_ball_checks_of_the_former_lambdas():
    data = SimpleNamespace(has_bounce=np.array([True, False, True, False, True]),
                           windows=np.zeros((5, 17, 3)),
                           subsets={"balanced": np.array([0, 1, 2, 3])})
    assert falling_ball_findings.balanced_set_is_balanced(data, "bounce")
    data.subsets["balanced"] = np.array([0, 1, 2])
    assert not falling_ball_findings.balanced_set_is_balanced(data, "bounce")
    results = pd.DataFrame({"model": ["GRU", "CGLSTM"], "trainable_params": [63_363, 1]})
    published = pd.DataFrame({"model": ["CGLSTM", "GRU"], "trainable_params": [104_771,
                                                                                63_363]})
    assert falling_ball_findings.parameter_counts_match(results, published, ["gru"])
    assert not falling_ball_findings.parameter_counts_match(results, published,
                                                            ["gru", "cglstm"])


def test_table_6_1_counts_exact():
    table = pd.DataFrame({"model": ["CGLSTM", "Encoder Transformer"], "ours": [118_794,
                                                                              601_638],
                          "delta": [0.0, 0.0]})
    leaks = {"CGLSTM (published)": np.zeros(28), "CGLSTM (cell)": np.zeros(28)}
    claims = parameter_findings.table_6_1_claims(table, table, leaks, 80.3)
    _named(claims)
    assert _verdicts(claims, "smoke") == [HOLDS, HOLDS, HOLDS]
    assert not parameter_findings.counts_exact(table.assign(delta=[0.0, 2.0]))


@pytest.mark.parametrize("module, name, fn", BUILDERS, ids=[f"{m}.{n}" for m, n, _ in BUILDERS])
def test_every_builder_is_typed_and_documented(module, name, fn):
    assert fn.__doc__ and fn.__doc__.strip(), f"{module}.{name}"
    hints = inspect.signature(fn)
    assert hints.return_annotation in ("list[Claim]", list[Claim]), f"{module}.{name}"
    assert all(p.annotation is not inspect.Parameter.empty for p in hints.parameters.values())
