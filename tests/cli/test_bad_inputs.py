"""Every bad input of :mod:`tests.cli.bad_inputs` ends in one clear ``error:`` line (or succeeds where it must)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.cli.bad_input_cases import CASES
from tests.cli.bad_inputs import Case, classify


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input(case: Case, tmp_path: Path) -> None:
    category, detail = classify(case, tmp_path)
    wanted = "correct" if case.expect == "ok" else "clear error"
    assert category == wanted, f"{case.id}: {category}: {detail}"
