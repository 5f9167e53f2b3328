"""The thesis' published numbers, transcribed into ``data/thesis/<id>.csv``.

Each file starts with one ``# source: ...`` line naming the thesis table or section it
was transcribed from (see ``data/thesis/README.md``); ``tests/workbook/test_thesis.py``
checks the numbers against the thesis text.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from thesis_lib.foundation.paths import THESIS_DATA_DIR, not_a_checkout


def path(table_id: str) -> Path:
    """The CSV of ``table_id`` (e.g. ``"table_7_3"``), or a clear error naming the fix."""
    p = THESIS_DATA_DIR / f"{table_id}.csv"
    if not p.exists():
        if problem := not_a_checkout():
            raise FileNotFoundError(problem)
        known = ", ".join(available()) or "none"
        raise FileNotFoundError(
            f"no transcription of the thesis' {table_id!r} at {p}. Restore it with "
            f"`git checkout -- data/thesis/` or pick one of: {known}"
        )
    return p


def load(table_id: str) -> pd.DataFrame:
    """The thesis table as a DataFrame (numbers as printed, ``N/A`` kept as text)."""
    return pd.read_csv(path(table_id), comment="#", keep_default_na=False, na_values=[""])


def source(table_id: str) -> str:
    """Where in the thesis the numbers come from (the file's ``# source:`` line)."""
    first = path(table_id).read_text(encoding="utf-8").splitlines()[0]
    return first.removeprefix("# source:").strip()


def available() -> list[str]:
    return sorted(p.stem for p in THESIS_DATA_DIR.glob("*.csv"))
