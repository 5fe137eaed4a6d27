"""robosr.textio and robosr.fsio: hostile files and paths become one RobosrError naming the file."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from robosr.errors import ConfigError, FileAccessError, SchemaError
from robosr.fsio import append_jsonl, atomic_write_text, ensure_dir
from robosr.textio import MAX_DEPTH, load_json, load_yaml, parse_json, parse_yaml, read_text, unsafe_character


def test_yaml_alias_bomb_is_refused_without_expanding() -> None:
    levels = ["&a [x, x, x, x, x, x, x, x, x]"] + [
        f"&{chr(98 + i)} [" + ", ".join([f"*{chr(97 + i)}"] * 9) + "]" for i in range(8)]
    with pytest.raises(ConfigError, match="alias bomb"):
        parse_yaml("name: [" + ", ".join(levels) + "]\n", "r.yaml", ConfigError)


def test_yaml_shared_aliases_within_limits_load() -> None:
    assert parse_yaml("a: &x [1, 2]\nb: *x\n", "s") == {"a": [1, 2], "b": [1, 2]}


def test_yaml_recursive_alias_is_refused() -> None:
    with pytest.raises(SchemaError, match="refers to itself"):
        parse_yaml("a: &x [1, *x]\n", "s.yaml")


def test_yaml_depth_integer_length_and_duplicate_keys() -> None:
    deep = "a:\n" + "".join("  " * i + "- \n" for i in range(1, MAX_DEPTH + 5))
    with pytest.raises(SchemaError, match=r"deeper than|nesting depth"):
        parse_yaml(deep, "d.yaml")
    with pytest.raises(SchemaError, match=r"\$\.n \(line 1\) is an integer of 5,000 digits"):
        parse_yaml("n: " + "7" * 5000 + "\n", "i.yaml")
    with pytest.raises(SchemaError, match=r"key 'k' appears twice \(lines 1 and 3\)"):
        parse_yaml("k: 1\nj: 2\nk: 3\n", "k.yaml")
    assert parse_yaml("", "empty") is None


def test_json_limits() -> None:
    with pytest.raises(SchemaError, match="nested too deeply"):
        parse_json("[" * 100_000 + "]" * 100_000, "d.json")
    with pytest.raises(SchemaError, match="number robosr does not read"):
        parse_json("9" * 5000, "i.json")
    with pytest.raises(SchemaError, match="'a' appears twice"):
        parse_json('{"b": {"a": 1, "a": 2}}', "k.json")
    with pytest.raises(SchemaError, match="not UTF-8"):
        parse_json(b'"\xff"', "b.json")


def test_reading_paths(tmp_path: Path) -> None:
    with pytest.raises(SchemaError, match="is a directory"):
        read_text(tmp_path)
    (tmp_path / "f").write_text("x")
    with pytest.raises(SchemaError, match="parent of this path is a file"):
        load_json(tmp_path / "f" / "g.json")
    with pytest.raises(ConfigError, match="file not found"):
        load_yaml(tmp_path / "none.yaml", ConfigError)
    (tmp_path / "b").write_bytes(b"ok\xc3\x28")
    with pytest.raises(SchemaError, match=r"not UTF-8 text \(byte 2"):
        read_text(tmp_path / "b")


def test_writing_paths(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    with pytest.raises(FileAccessError, match="it is a directory"):
        atomic_write_text(tmp_path, "x")
    with pytest.raises(FileAccessError, match=r"cannot write .*f/o\.txt: .*f exists and is not a folder"):
        atomic_write_text(tmp_path / "f" / "o.txt", "x")
    with pytest.raises(FileAccessError, match="cannot append"):
        append_jsonl(tmp_path, {"a": 1})
    with pytest.raises(FileAccessError, match="cannot create folder"):
        ensure_dir(tmp_path / "f" / "d")
    assert (tmp_path / "f").read_text() == "x"  # nothing was clobbered
    assert not [p for p in os.listdir(tmp_path) if ".tmp" in p]  # no temporary file left behind


def test_unsafe_characters() -> None:
    assert unsafe_character("red_cube1") is None and unsafe_character("配置_1") is None
    assert unsafe_character("a\u202eb") == "U+202E at 1"
    assert unsafe_character("a\nb") == "U+000A at 1" and unsafe_character("a\nb", allow="\n") is None
    assert unsafe_character("a\x00") == "U+0000 at 1" and unsafe_character("\u2028") == "U+2028 at 0"


def test_byte_order_mark_is_not_content(tmp_path: Path) -> None:
    (tmp_path / "g.json").write_bytes(b'\xef\xbb\xbf{"a": 1}')
    assert load_json(tmp_path / "g.json") == {"a": 1}
