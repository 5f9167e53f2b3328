"""The full budget beside the thesis' stated settings (thesis_lib.workbook.full_settings)."""

from __future__ import annotations

from thesis_lib.workbook import full_settings as fs
from thesis_lib.workbook.full_settings import Stated


def test_every_stated_setting_resolves_and_differences_have_reasons():
    table = fs.table()
    assert len(table) == len(fs.STATED)
    assert fs.unexplained(table) == []
    row = table.set_index(["artefact", "setting"]).loc[("tables_7_5_7_6", "steps")]
    assert row["thesis"] == 5_000_000 and row["agrees"]  # "5 million steps", scaled


def test_a_difference_without_a_reason_is_reported():
    wrong = Stated("tables_7_3_7_4", "seeds", value=4, unit="seeds", where="a test")
    table = fs.table((wrong,))
    assert not table["agrees"].iloc[0]
    assert fs.unexplained(table) == ["tables_7_3_7_4: seeds"]
    excused = Stated("tables_7_3_7_4", "seeds", value=4, unit="seeds", where="a test",
                     reason="because")
    assert fs.unexplained(fs.table((excused,))) == []


def test_the_same_number_in_another_unit_does_not_agree():
    subset = fs.table((Stated("tables_6_4_6_5", "data.subset", value=14_700,
                              unit="episodes", where="§6.3", ours_unit="windows"),))
    assert not subset["agrees"].iloc[0]
    # a unit read from the settings follows them: the FallingBall subsets count episodes
    counted = fs.table((Stated("tables_6_4_6_5", "data.subset", value=14_700, unit="episodes",
                               where="§6.3", ours_unit_setting="data.subset_unit"),))
    assert counted["agrees"].iloc[0] and counted["ours_unit"].iloc[0] == "episodes"
