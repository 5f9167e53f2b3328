"""Published results copied into a private budget folder, then damaged as a hostile user
would (issue 36): for the report's and the site's tests, and ``benchmarks/hostile_inputs.py``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

from thesis_lib.foundation.paths import REPO_ROOT
from thesis_lib.workbook.registry import REGISTRY, Registry

#: Two quick artefacts with a figure, a table and claims each.
IDS = ("fig_3_2", "table_7_1")
#: What a damaged ``claims.json`` holds: an unknown field, not JSON, not a list, not
#: verdicts, a verdict of the wrong type, bytes that are not UTF-8.
BAD_CLAIMS: dict[str, bytes] = {
    "unknown-field": b'[{"foo": 1}]',
    "not-json": b'[{"claim": ',
    "not-a-list": b'{"claim": "x"}',
    "not-objects": b"[1, 2]",
    "wrong-type": json.dumps([{"claim": ["x"], "source": "s", "budget": "small",
                               "verdict": "holds", "check_result": True,
                               "detail": ""}]).encode(),
    "unknown-verdict": json.dumps([{"claim": "x", "source": "s", "budget": "small",
                                    "verdict": "maybe", "check_result": True,
                                    "detail": ""}]).encode(),
    "not-utf8": b"\xff\xfe[",
}


def published_copy(tmp_path: Path, ids: tuple[str, ...] = IDS, budget: str = "small",
                   digests: bool = True) -> tuple[Path, Registry, dict[str, dict[str, Any]]]:
    """A budget folder holding the published ``budget`` results of ``ids`` (copied) and a
    manifest of their records (without ``digests`` and ``outputs`` unless ``digests``)."""
    src = REPO_ROOT / "results" / budget
    dst = tmp_path / budget
    for a in ids:
        shutil.copytree(src / a, dst / a)
    runs = {a: r for a, r in json.loads((src / "manifest.json").read_text())["runs"].items()
            if a in ids}
    if not digests:
        runs = {a: {k: v for k, v in r.items() if k not in ("digests", "outputs")}
                for a, r in runs.items()}
    (dst / "manifest.json").write_text(json.dumps({"runs": runs, "training": {}}))
    return dst, Registry(tuple(REGISTRY.get(a) for a in ids)), runs


def truncate(path: Path, keep: float = 0.5) -> None:
    """Cut ``path`` to ``keep`` of its bytes."""
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])
