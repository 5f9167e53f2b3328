"""Check the transcribed thesis tables and prose numbers in data/thesis/ against thesis.txt."""

from __future__ import annotations

import os
import re
from functools import lru_cache
from pathlib import Path

import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[2]
DATA_DIR = REPO / "data" / "thesis"
THESIS = REPO.parent / "shared" / "thesis.txt"

TABLE_IDS = [
    "table_4_1",
    "table_6_1",
    "table_6_2",
    "table_6_3",
    "table_6_4",
    "table_6_5",
    "table_6_6",
    "table_6_7",
    "table_6_8",
    "table_6_9",
    "table_7_1",
    "table_7_2",
    "table_7_3",
    "table_7_4",
    "table_7_5",
    "table_7_6",
]
REQUIRED_PROSE = [
    "prose_sac_rewards",  # §2.5.1
    "prose_timestep_window_loss",  # §2.6
    "prose_world_model_rewards",  # §5.3
    "prose_horizon_preliminary",  # §7.4.1, Figures 7.7 and 7.8
]
PROSE_IDS = sorted(p.stem for p in DATA_DIR.glob("prose_*.csv"))

TABLE_HEADER_RE = re.compile(
    r"^# source: Table (\d+)\.(\d+) \(thesis §(\d+(?:\.\d+)*)\), "
    r"caption at thesis\.txt line (\d+): \S.*$"
)
PROSE_HEADER_RE = re.compile(
    r"^# source: thesis §(\d+(?:\.\d+)*)(?:-(\d+(?:\.\d+)*))?, "
    r"thesis\.txt lines (\d+)-(\d+): \S.*$"
)
NUMBER_RE = re.compile(r"^[+-]?\d+(?:\.\d+)?(?:e[+-]?\d+)?$")
SCI_RE = re.compile(r"^([+-]?\d+(?:\.\d+)?)e([+-]?\d+)$")
HEADING_RE = re.compile(r"^(\d+(?:\.\d+)+) [A-Z]")
TABLE_WINDOW = 60  # lines searched above a caption


@lru_cache(maxsize=1)
def thesis_lines() -> tuple[str, ...]:
    if not THESIS.is_file():
        if os.environ.get("CI"):  # CI lays shared/ beside the clone: missing means broken
            pytest.fail(f"thesis text not found at {THESIS} under CI")
        pytest.skip(f"thesis text not found at {THESIS}; it lives outside the repository")
    return tuple(THESIS.read_text(encoding="utf-8").splitlines())


def first_line(csv_id: str) -> str:
    with (DATA_DIR / f"{csv_id}.csv").open(encoding="utf-8") as fh:
        return fh.readline().rstrip("\n")


def raw_frame(csv_id: str) -> pd.DataFrame:
    """All cells as the literal strings written in the file."""
    return pd.read_csv(DATA_DIR / f"{csv_id}.csv", comment="#", dtype=str, keep_default_na=False)


def text_forms(value: str) -> list[str]:
    """Ways the thesis may print a CSV number (plain, thousands separators, x10^{n})."""
    forms = [value]
    sci = SCI_RE.match(value)
    if sci:
        mant, exp = sci.groups()
        forms += [f"{mant}×10^{{{int(exp)}}}", f"{mant}\\times 10^{{{int(exp)}}}"]
    elif re.fullmatch(r"[+-]?\d{4,}", value):
        sign = value[0] if value[0] in "+-" else ""
        digits = value.lstrip("+-")
        groups = []
        while digits:
            groups.insert(0, digits[-3:])
            digits = digits[:-3]
        for sep in (",", " ", "\\ ", "~", "\\,"):
            forms.append(sign + sep.join(groups))
    return forms


def occurs(value: str, text: str) -> bool:
    """True when a printed form of `value` appears in `text` as a whole number token."""
    for form in text_forms(value):
        if re.search(r"(?<![\d.])" + re.escape(form) + r"(?!\d)", text):
            return True
    return False


def numeric_cells(df: pd.DataFrame, skip: tuple[str, ...] = ()) -> list[tuple[str, str]]:
    cells = []
    for col in df.columns:
        if col in skip:
            continue
        for val in df[col]:
            if NUMBER_RE.match(val):
                cells.append((col, val))
    return cells


def table_meta(table_id: str) -> tuple[str, str, int]:
    m = TABLE_HEADER_RE.match(first_line(table_id))
    assert m, f"{table_id}: bad source line {first_line(table_id)!r}"
    return f"{m.group(1)}.{m.group(2)}", m.group(3), int(m.group(4))


def caption_lines() -> dict[str, int]:
    out = {}
    for i, line in enumerate(thesis_lines(), start=1):
        m = re.match(r"^Table (\d+\.\d+):", line)
        if m:
            out[m.group(1)] = i
    return out


def table_region(caption_line: int) -> str:
    """Lines above the caption (at most TABLE_WINDOW, not past the previous caption)."""
    lines = thesis_lines()
    prev = [n for n in caption_lines().values() if n < caption_line]
    start = max(caption_line - TABLE_WINDOW, max(prev, default=0) + 1, 1)
    return "\n".join(lines[start - 1 : caption_line])


def nearest_heading(line_no: int) -> str:
    for line in reversed(thesis_lines()[: line_no - 1]):
        m = HEADING_RE.match(line)
        if m:
            return m.group(1)
    return ""


# ---------------------------------------------------------------- structure


@pytest.mark.parametrize("csv_id", TABLE_IDS + REQUIRED_PROSE)
def test_expected_file_exists(csv_id):
    assert (DATA_DIR / f"{csv_id}.csv").is_file()


@pytest.mark.parametrize("csv_id", TABLE_IDS + PROSE_IDS)
def test_parses_with_single_comment_line(csv_id):
    df = pd.read_csv(DATA_DIR / f"{csv_id}.csv", comment="#")
    assert len(df) >= 1
    assert all(re.fullmatch(r"[a-z][a-z0-9_]*", c) for c in df.columns), list(df.columns)
    lines = (DATA_DIR / f"{csv_id}.csv").read_text(encoding="utf-8").splitlines()
    assert lines[0].startswith("# source: ")
    assert not any("#" in line for line in lines[1:]), "comment text outside line 1"


@pytest.mark.parametrize("table_id", TABLE_IDS)
def test_table_header_points_at_caption(table_id):
    number, section, line_no = table_meta(table_id)
    assert table_id == "table_" + number.replace(".", "_")
    lines = thesis_lines()
    assert lines[line_no - 1].startswith(f"Table {number}:"), lines[line_no - 1][:80]
    assert nearest_heading(line_no) == section


@pytest.mark.parametrize("prose_id", PROSE_IDS)
def test_prose_header_and_columns(prose_id):
    m = PROSE_HEADER_RE.match(first_line(prose_id))
    assert m, f"{prose_id}: bad source line {first_line(prose_id)!r}"
    start, end = int(m.group(3)), int(m.group(4))
    assert 1 <= start <= end <= len(thesis_lines())
    df = raw_frame(prose_id)
    assert list(df.columns) == ["quantity", "value", "unit", "section", "note"]
    assert df["value"].map(lambda v: bool(NUMBER_RE.match(v))).all()
    assert (df["note"].str.len() > 0).all()
    headings = {h.group(1) for h in map(HEADING_RE.match, thesis_lines()) if h}
    chapters = {line.split()[1] for line in thesis_lines() if re.match(r"^Chapter \d+$", line)}
    for sec in df["section"]:
        assert sec in headings or sec in chapters or sec == "abstract", sec


# ---------------------------------------------------------------- values vs text


@pytest.mark.parametrize("table_id", TABLE_IDS)
def test_table_numbers_occur_in_table_region(table_id):
    _, _, line_no = table_meta(table_id)
    region = table_region(line_no)
    missing = [cell for cell in numeric_cells(raw_frame(table_id)) if not occurs(cell[1], region)]
    assert not missing, f"{table_id}: not found near caption line {line_no}: {missing}"


@pytest.mark.parametrize("prose_id", PROSE_IDS)
def test_prose_values_occur_in_line_range(prose_id):
    m = PROSE_HEADER_RE.match(first_line(prose_id))
    start, end = int(m.group(3)), int(m.group(4))
    text = "\n".join(thesis_lines()[start - 1 : end])
    df = raw_frame(prose_id)
    missing = [v for v in df["value"] if not occurs(v, text)]
    assert not missing, f"{prose_id}: not in lines {start}-{end}: {missing}"


def test_checker_rejects_perturbed_values():
    region_73 = table_region(table_meta("table_7_3")[2])
    assert occurs("169.35", region_73)
    assert not occurs("169.36", region_73)
    assert not occurs("69.35", region_73)
    region_61 = table_region(table_meta("table_6_1")[2])
    assert occurs("82186", region_61)  # printed as 82,186
    assert not occurs("82168", region_61)
    region_64 = table_region(table_meta("table_6_4")[2])
    assert occurs("1.643e-4", region_64)  # printed as 1.643×10^{-4}
    assert not occurs("1.643e-5", region_64)
    # a mistyped cell in a real table is caught by the same check
    df = raw_frame("table_7_3")
    df.loc[0, "avg_return"] = df.loc[0, "avg_return"].replace("5", "6")
    bad = [v for _, v in numeric_cells(df) if not occurs(v, region_73)]
    assert bad == ["169.36"]


def test_checker_respects_table_regions():
    # a Table 6.4 number must not be accepted for Table 6.5
    region_65 = table_region(table_meta("table_6_5")[2])
    assert not occurs("1.643e-4", region_65)


# ---------------------------------------------------------------- row-exact layout checks
# Stronger than the region search above: each CSV row must equal one printed table row
# (same label, same values, same order), so swapped or shifted cells are caught too.

ROW_TABLES = [
    "table_4_1",
    "table_6_1",
    "table_6_3",
    "table_6_4",
    "table_6_5",
    "table_6_9",
    "table_7_2",
    "table_7_3",
    "table_7_4",
    "table_7_5",
    "table_7_6",
]


def norm_field(field: str) -> str:
    """Printed cell -> CSV spelling: strip %, thousands commas, x10^{n} -> e-notation."""
    f = field.strip().rstrip("%").strip()
    sci = re.fullmatch(r"([+-]?\d+(?:\.\d+)?)×10\^\{([+-]?\d+)\}", f)
    if sci:
        return f"{sci.group(1)}e{sci.group(2)}"
    if re.fullmatch(r"\d{1,3}(?:,\d{3})+", f):
        return f.replace(",", "")
    return f


def region_rows(table_id: str) -> list[list[str]]:
    region = table_region(table_meta(table_id)[2])
    return [
        [norm_field(f) for f in line.split("\t") if f.strip()]
        for line in region.splitlines()
        if "\t" in line
    ]


def region_row(table_id: str, label: str) -> list[str]:
    hits = [r for r in region_rows(table_id) if r and r[0] == label]
    assert len(hits) == 1, f"{table_id}: {len(hits)} printed rows labelled {label!r}"
    return hits[0][1:]


@pytest.mark.parametrize("table_id", ROW_TABLES)
def test_rows_match_printed_rows(table_id):
    df = raw_frame(table_id)
    printed = region_rows(table_id)
    for row in df.itertuples(index=False):
        assert list(row) in printed, f"{table_id}: row {list(row)} not printed as such"
    assert len(df) == len(printed) - 1  # every printed body row transcribed (one header row)


def test_row_check_rejects_swapped_cells():
    printed = region_rows("table_7_3")
    row = raw_frame("table_7_3").iloc[0].tolist()
    assert row in printed
    swapped = [row[0], row[2], row[1], row[3]]
    assert swapped not in printed
    assert [row[0], "98.0", "169.35", "145"] not in printed  # 145 is printed, not for SAC


def test_table_6_2_columns_match_printed_rows():
    df = raw_frame("table_6_2")
    assert df["task"].tolist() == region_row("table_6_2", "Parameter")
    for label, col in [
        ("Hidden Size", "hidden_size"),
        ("Epochs", "epochs"),
        ("Batch Size", "batch_size"),
        ("Learning Rate", "learning_rate"),
    ]:
        assert df[col].tolist() == region_row("table_6_2", label)


def test_table_6_6_rows_match_printed_rows():
    df = raw_frame("table_6_6")
    for row in df.itertuples(index=False):
        loss, clock = region_row("table_6_6", row.model)
        assert loss == row.final_training_loss
        m = re.fullmatch(
            r"\$(\d+)[\\ ~]+(\d{3})[\\ ~]+\\mathrm\{min\}[\\ ~]+(\d+)[\\ ~]+"
            r"\\mathrm\{s\}\$",
            clock,
        )
        assert m, clock
        assert (m.group(1) + m.group(2), m.group(3)) == (row.wall_clock_min, row.wall_clock_s)


def test_table_6_7_columns_match_printed_rows():
    df = raw_frame("table_6_7")
    order = [
        ("Row-wise MNIST", "CGLSTM"),
        ("Row-wise MNIST", "LSTM"),
        ("Fashion-MNIST", "CGLSTM"),
        ("Fashion-MNIST", "LSTM"),
    ]
    assert list(zip(df["dataset"], df["model"], strict=True)) == order
    for label, col in [
        ("Training Time (s)", "train_time_s"),
        ("Testing Time (s)", "test_time_s"),
        ("Inference Time (ms/sample)", "inference_time_ms_per_sample"),
        ("Test Accuracy (%)", "test_accuracy_pct"),
    ]:
        assert df[col].tolist() == region_row("table_6_7", label)


def test_table_6_8_blocks_match_printed_rows():
    df = raw_frame("table_6_8")
    models = ["LSTM", "GRU", "RAU", "Encoder Transformer", "CGLSTM"]
    for task in ["MNIST", "Fashion-MNIST", "IMDB", "PTB", "Adding Problem"]:
        sub = df[df.task == task].set_index("model").loc[models]
        hits = [r[1:] for r in region_rows("table_6_8") if r and r[0] == task]
        assert len(hits) == 3, task  # score block, time block, t-test block
        score, times, ttest = hits
        got = (sub.test_accuracy_pct + sub.test_perplexity + sub.test_mae).tolist()
        assert got == score, task
        interleaved = [
            v for pair in zip(sub.train_time_s, sub.test_time_s, strict=True) for v in pair
        ]
        assert interleaved == times, task
        assert sub.t_statistic_vs_cglstm.tolist()[:4] == ttest[0::2], task
        p_csv = (sub.p_value_relation.str.replace("=", "") + sub.p_value_vs_cglstm).tolist()
        assert p_csv[:4] == [p.replace(" ", "") for p in ttest[1::2]], task
        assert sub.loc["CGLSTM", ["t_statistic_vs_cglstm", "p_value_vs_cglstm"]].tolist() == [
            "",
            "",
        ]


def test_table_7_1_rows_match_printed_rows():
    df = raw_frame("table_7_1")
    region = table_region(table_meta("table_7_1")[2])
    printed = re.findall(r"^\$([\d.]+) \\le E < ([\d.]+)\$\t(\d+)$", region, flags=re.M)
    assert [tuple(r) for r in df.itertuples(index=False)] == printed


# ---------------------------------------------------------------- spot checks


def test_spot_table_6_1_parameter_counts():
    df = pd.read_csv(DATA_DIR / "table_6_1.csv", comment="#").set_index("model")
    expected = {
        "LSTM": 82186,
        "GRU": 61962,
        "RAU": 105866,
        "Encoder Transformer": 601638,
        "CGLSTM": 118794,
    }
    assert df["trainable_params"].to_dict() == expected


def test_spot_table_7_3_sac():
    df = pd.read_csv(DATA_DIR / "table_7_3.csv", comment="#").set_index("model")
    assert df.loc["SAC", "success_rate_pct"] == 98.0
    assert df.loc["SAC", "avg_return"] == 169.35
    assert df.loc["SAC + CGLSTM (Adaptive Prediction Horizon)", "avg_return"] == 175.22
    assert len(df) == 8


def test_spot_table_7_1_horizons():
    df = pd.read_csv(DATA_DIR / "table_7_1.csv", comment="#")
    assert df["prediction_horizon_steps"].tolist() == [1, 2, 4, 6, 8]
    assert df["entropy_min"].tolist() == [0.0, 0.5, 1.0, 1.5, 2.0]


def test_spot_table_6_8_layout():
    df = pd.read_csv(DATA_DIR / "table_6_8.csv", comment="#")
    assert len(df) == 25
    rau_add = df[(df.task == "Adding Problem") & (df.model == "RAU")].iloc[0]
    assert rau_add["p_value_vs_cglstm"] == 0.114
    assert rau_add["t_statistic_vs_cglstm"] == -1.848
    assert df[df.model == "CGLSTM"]["t_statistic_vs_cglstm"].isna().all()


def test_printed_precision_kept():
    raw = raw_frame("table_7_4").set_index("model")
    assert raw.loc["SAC", "weighted_success_efficiency"] == "99.40"
    assert raw_frame("table_7_2")["recurrent_unit"].tolist()[:4] == ["N/A"] * 4


def test_prose_key_values():
    def values(csv_id):
        return raw_frame(csv_id).set_index("quantity")["value"].to_dict()

    pre = values("prose_horizon_preliminary")
    assert pre["adaptive_time_to_500k_steps"] == "53.48"
    assert pre["fixed_time_to_500k_steps"] == "59.54"
    assert pre["set_b_final_reward"] == "280"
    wm = values("prose_world_model_rewards")
    assert (wm["trunk_512_128_cumulative_reward"], wm["trunk_128_128_cumulative_reward"]) == (
        "0.65",
        "0.62",
    )
    assert wm["trunk_extra_time_per_episode_pct"] == "10"


@pytest.mark.parametrize("prose_id", PROSE_IDS)
def test_every_prose_file_is_read_by_a_notebook_or_the_workbook(prose_id):
    root = DATA_DIR.parents[1]
    readers = [*(root / "notebooks").glob("*.ipynb"),
               *(root / "src" / "thesis_lib" / "workbook").glob("*.py")]
    assert any(prose_id in p.read_text() for p in readers), (
        f"{prose_id}.csv is read by no notebook: use it or remove it")
