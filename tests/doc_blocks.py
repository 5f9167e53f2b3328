"""The generated blocks of the README and the ``docs/`` pages: what sits between
``<!-- NAME:start (the command that prints it) -->`` and ``<!-- NAME:end -->``, which tests
keep equal to what their generator prints."""

from __future__ import annotations

import re

from thesis_lib.foundation.paths import REPO_ROOT


def block(page: str, name: str) -> str | None:
    """The block ``name`` (e.g. ``plan:small``) of ``page`` (relative to the repository root),
    or None where the page lacks it."""
    text = (REPO_ROOT / page).read_text()
    m = re.search(rf"<!-- {re.escape(name)}:start.*?-->\n(.*?)\n<!-- {re.escape(name)}:end -->",
                  text, flags=re.S)
    return m.group(1) if m else None
