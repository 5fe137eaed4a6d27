"""The top-level guard: an exception that escapes a command is one ``error: internal error`` line, exit 2."""

from __future__ import annotations

import pytest

from robosr.cli.main import main
from robosr.errors import SchemaError


def _boom() -> dict[str, object]:
    raise ValueError("boom\nsecond line")


def test_unexpected_exception_is_one_line(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr("robosr.schema.jsonio.json_schema", _boom)
    monkeypatch.delenv("ROBOSR_TRACEBACK", raising=False)
    assert main(["schema"]) == 2
    err = capsys.readouterr().err
    assert err == "error: internal error (ValueError): boom second line\n"


def test_traceback_on_request(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("robosr.schema.jsonio.json_schema", _boom)
    monkeypatch.setenv("ROBOSR_TRACEBACK", "1")
    with pytest.raises(ValueError, match="boom"):
        main(["schema"])


def test_robosr_errors_are_one_bounded_line(monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    def huge() -> dict[str, object]:
        raise SchemaError("first\n  - " + "x" * 10_000)

    monkeypatch.setattr("robosr.schema.jsonio.json_schema", huge)
    assert main(["schema"]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("error: first - xxx") and len(line) < 2100 and line.endswith("more characters)")
