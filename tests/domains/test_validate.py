"""Strict loading: unknown keys, wrong types and bad cross-references are DomainErrors naming file, path, expectation."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml

from robosr.domains import load_domain, load_task, shipped_domains, shipped_tasks
from robosr.domains.load import read_document, shipped_path
from robosr.domains.validate import schema
from robosr.errors import DomainError, RobosrError


def test_shipped_files_match_the_reference_validator() -> None:
    for kind in ("domain", "task"):
        jsonschema.Draft202012Validator.check_schema(schema(kind))
    for name in shipped_domains():
        jsonschema.validate(read_document(shipped_path(name)), schema("domain"))
        folder = shipped_tasks(name)
        if folder.is_dir():
            for f in folder.iterdir():
                jsonschema.validate(read_document(f), schema("task"))


def _household() -> dict[str, Any]:
    doc = read_document(shipped_path("household"))
    assert isinstance(doc, dict)
    return doc


def _write(tmp_path: Path, doc: Any) -> Path:
    p = tmp_path / "d.json"
    p.write_text(json.dumps(doc))
    return p


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (lambda d: d.update(colour="red"), r"\$: unknown key 'colour'"),
        (lambda d: d.update(version=2), r"\$\.version: expected 1, got 2"),
        (lambda d: d["actions"]["open"].update(params=[]), r"\$\.actions\.open\.params: expected object, got array"),
        (lambda d: d["actions"]["open"]["pre"][0].update(resons="x"),
         r"\$\.actions\.open\.pre\[0\]: unknown key 'resons'"),
        (lambda d: d["actions"]["open"]["pre"][0].update(require={"fact": ["opened", "$z"]}),
         r"\$\.actions\.open\.pre\[0\]\.require\.fact: unknown relation or state 'opened'"),
        (lambda d: d["actions"]["open"]["pre"][0].update(require={"fcat": ["open", "$z"]}),
         r"\$\.actions\.open\.pre\[0\]\.require: unknown key 'fcat'"),
        (lambda d: d["actions"]["open"]["pre"][0].update(message="{w!r} is open"),
         r"\$\.actions\.open\.pre\[0\]\.message: \['w'\] are neither parameters nor variables"),
        (lambda d: d["actions"]["open"].update(syntax=["open it"]), r"must name every parameter once"),
        (lambda d: d["actions"]["open"].update(effects=[{"add": ["on", "$z", "table"]}]),
         r"'on' is a location relation: use 'place'"),
        (lambda d: d["relations"].update(above={"kind": "derived", "hook": "nope"}),
         r"\$\.relations\.above\.hook: no relation hook 'nope' is registered"),
        (lambda d: d["actions"]["open"]["pre"][0].update(reason="Bad Reason"),
         r"\$\.actions\.open\.pre\[0\]\.reason: 'Bad Reason' does not match"),
        (lambda d: d.update(reader={"match": "prefix", "name": "[a-z"}), r"\$\.reader\.name: not a regular expression"),
        (lambda d: d.update(reader={"match": "suffix"}), r"\$\.reader\.match: expected one of \['full', 'prefix'\], got .suffix."),
        (lambda d: d.update(notes={"spilled": "exploded"}), r"\$\.notes\.spilled: expected one of .*exploded"),
        (lambda d: d["actions"]["open"]["params"]["z"].update(if_unknown={
            "when": [{"hook": {"name": "edge_text_contains", "args": ["$z"]}}], "reason": "nope",
            "message": "{q!r} is not {z!r}"}), r"if_unknown\.message: \['q'\] are not known"),
        (lambda d: d["actions"]["open"]["params"]["z"].update(if_unknown={
            "when": [{"hook": {"name": "no_such_hook"}}], "reason": "nope", "message": "{z!r}"}),
         r"no condition hook 'no_such_hook' is registered"),
    ],
)
def test_bad_domains_are_refused(tmp_path: Path, edit: Any, expected: str) -> None:
    doc = copy.deepcopy(_household())
    edit(doc)
    path = _write(tmp_path, doc)
    with pytest.raises(DomainError, match=expected) as info:
        load_domain(path)
    assert str(path) in str(info.value) and isinstance(info.value, RobosrError)


def test_yaml_keeps_on_and_off_as_strings(tmp_path: Path) -> None:
    p = tmp_path / "d.yaml"
    p.write_text(yaml.safe_dump(_household()).replace("'on':", "on:"))
    assert "on" in load_domain(p).relations


def test_unknown_domain_name_lists_shipped() -> None:
    with pytest.raises(DomainError, match="shipped: \\['gsr', 'household', 'robosr'\\]"):
        load_domain("kitchen")


def test_bad_tasks_are_refused(tmp_path: Path) -> None:
    domain = load_domain("household")
    base = read_document(shipped_tasks("household") / "lid_box.yaml")
    cases = [
        (lambda t: t["scene"]["objects"][1].update(size=3), r"\$\.scene\.objects\[1\]: unknown key 'size'"),
        (lambda t: t["scene"]["relations"].append(["red_cube", "under", "table"]),
         r"\$\.scene\.relations\[2\]: 'under' is not a relation"),
        (lambda t: t["scene"]["relations"].append(["ghost", "on", "table"]), r"'ghost' is not an object"),
        (lambda t: t.update(goal="in(red_cube, green_box)"), r"\$\.goal\.all\[0\]: 'green_box' is not in the scene"),
        (lambda t: t.update(goal="inside(red_cube, lid_box)"), r"unknown relation or state 'inside'"),
        (lambda t: t.update(goal={"each": {"select": {"category": "cup"}, "fact": ["in", "*", "lid_box"]}}),
         r"picks no object"),
    ]
    for edit, expected in cases:
        doc = copy.deepcopy(base)
        edit(doc)
        p = _write(tmp_path, doc)
        with pytest.raises(DomainError, match=expected):
            load_task(p, domain)
