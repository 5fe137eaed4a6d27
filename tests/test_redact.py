"""Secret redaction: every leak shape seen in run files, as examples and as hypothesis properties."""

from __future__ import annotations

import json

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from robosr.redact import REDACTED, redact, redact_json

TOKEN = st.text(alphabet="abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._~-", min_size=8,
                max_size=40).filter(lambda s: s[0].isalnum() and "REDACTED" not in s.upper())
TEXT = st.text(max_size=60)
# ordinary text: no URL, header, key=value or token shape can form in it
SAFE = st.text(alphabet="abcdefghijklmnopqrstuvwxyz0123456789 .,()_\n", max_size=200)

SHAPES = [
    "Authorization: Bearer {s}",
    '{{"headers": {{"authorization": "Bearer {s}"}}}}',
    "'Authorization': 'Basic {s}'",
    "http://user:{s}@example.org/v1",
    "https://{s}@host:8000/v1/chat",
    "https://host/v1?api-version=2&token={s}",
    "https://host/v1?key={s}&x=1",
    "http://h/v1/chat/completions?access_token={s}",
    '{{"api_key": "{s}"}}',
    "x-api-key: {s}",
    "password={s}",
    "Bearer {s}",
]


@pytest.mark.parametrize("shape", SHAPES)
def test_each_leak_shape_is_redacted(shape: str) -> None:
    secret = "Zx9secretValue42"
    out = redact(shape.format(s=secret))
    assert secret not in out and REDACTED in out


def test_well_known_key_shapes_and_known_values() -> None:
    for key in ("sk-proj-abcdefghijklmnop1234", "hf_abcdefghijklmnopqrstu", "ghp_" + "a1" * 12, "AKIAABCDEFGHIJKLMNOP"):
        assert key not in redact(f"the key is {key}.")
    assert redact("echo: plainvalue99 end", known=("plainvalue99",)) == f"echo: {REDACTED} end"
    assert redact("abc", known=("abc",)) == "abc"  # too short to be told from text


def test_what_is_kept() -> None:
    text = ("HTTP 503 from http://127.0.0.1:8000/v1: overloaded; max_tokens: 2048, prompt_tokens=10; "
            "move red_cube1 in blue_box; Bearer")
    assert redact(text) == text
    assert redact("http://alice:pw@h/v1") == f"http://{REDACTED}@h/v1"  # host and path stay readable
    done = f"Authorization: Bearer {REDACTED}"
    assert redact("Authorization: Bearer abcdefgh") == done and redact(done) == done  # the scheme stays


@settings(max_examples=200, deadline=None)
@given(secret=TOKEN, shape=st.sampled_from(SHAPES), before=TEXT, after=TEXT)
def test_secrets_never_survive(secret: str, shape: str, before: str, after: str) -> None:
    assume(secret not in before and secret not in after)
    assume(not (before[-1:].isalnum() or before[-1:] in "_-."))  # the shape starts at a word boundary
    leaked = before + " " + shape.format(s=secret) + " " + after
    assume(leaked.count(secret) == 1)
    assert secret not in redact(leaked)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=300))
def test_redaction_is_idempotent(text: str) -> None:
    once = redact(text)
    assert redact(once) == once


@settings(max_examples=200, deadline=None)
@given(SAFE)
def test_ordinary_text_is_unchanged(text: str) -> None:
    assert redact(text) == text


JSONISH = st.recursive(st.none() | st.booleans() | st.integers() | st.text(max_size=40),
                       lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=8), kids, max_size=4),
                       max_leaves=20)


@settings(max_examples=150, deadline=None)
@given(doc=JSONISH, secret=TOKEN)
def test_json_documents_stay_valid_and_lose_the_secret(doc: object, secret: str) -> None:
    assume(secret not in json.dumps(doc))
    wrapped = {"doc": doc, "error": f"HTTP 500: {{\"authorization\": \"Bearer {secret}\"}}",
               "base_url": f"http://u:{secret}@h/v1"}
    out = redact_json(wrapped, known=(secret,))
    text = json.dumps(out)
    assert secret not in text and json.loads(text) == out
    assert set(out) == set(wrapped)
