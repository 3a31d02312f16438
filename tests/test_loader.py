"""The strict YAML loader: plain data, exact marks, and every forbidden construct refused."""

from __future__ import annotations

import time

import pytest

from missionlang.loader import MAX_DEPTH, Mark, decode, load_text


def codes(text: str) -> list[str]:
    return [d.code for d in load_text(text, "t.yaml").diagnostics]


def test_plain_data_and_scalars() -> None:
    r = load_text("a: 1\nb: 2.5\nc: true\nd: null\ne: '5'\nf: 500 ms\ng: [x, {h: ~}]\n"
                  "i: 0x1f\nj: -3e2\nk: false\nl: \"yes\"\n")
    assert r.ok
    assert r.data == {"a": 1, "b": 2.5, "c": True, "d": None, "e": "5", "f": "500 ms",
                      "g": ["x", {"h": None}], "i": 31, "j": -300.0, "k": False, "l": "yes"}


def test_source_map_points_at_values_and_keys() -> None:
    r = load_text("top:\n  list: [1, {k: v}]\n  other: x\n")
    src = r.source
    assert src.values[("top", "list", 1, "k")] == Mark(2, 17)
    assert src.keys[("top", "other")] == Mark(3, 3)
    assert src.mark(("top", "list", 0)) == Mark(2, 10)
    # A path with no mark of its own falls back to its nearest ancestor.
    assert src.mark(("top", "other", "missing")) == Mark(3, 10)


@pytest.mark.parametrize("word", ["yes", "no", "on", "off", "Yes", "OFF", "True", "FALSE"])
def test_only_true_and_false_are_booleans(word: str) -> None:
    assert codes(f"a: {word}\n") == ["ML103"]
    assert codes(f"{word}: 1\n") == ["ML103"]


@pytest.mark.parametrize("word", ["y", "n", "x", "z"])
def test_coordinate_keys_stay_text(word: str) -> None:
    assert load_text(f"{word}: 1\n").data == {word: 1}


def test_duplicate_key_names_first_line() -> None:
    r = load_text("a: 1\nb: 2\na: 3\n")
    assert [d.code for d in r.diagnostics] == ["ML102"]
    assert "line 1" in r.diagnostics[0].message
    assert (r.diagnostics[0].line, r.diagnostics[0].column) == (3, 1)


@pytest.mark.parametrize("tag", ["!!python/object:os.system", "!!python/name:os.system",
                                 "!custom", "!!binary", "!!set", "!!timestamp"])
def test_tags_that_build_objects_are_refused(tag: str) -> None:
    assert codes(f"a: {tag} x\n") == ["ML104"]


def test_core_tags_are_allowed() -> None:
    r = load_text("a: !!str 5\nb: !!int 3\n")
    assert r.ok and r.data == {"a": "5", "b": 3}


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf", ".NaN", "+.INF"])
def test_non_finite_numbers_are_refused(value: str) -> None:
    assert codes(f"a: {value}\n") == ["ML111"]


def test_billion_laughs_is_rejected_quickly() -> None:
    lines = ['l0: &l0 ["lol"]']
    for i in range(1, 10):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 10) + "]")
    start = time.perf_counter()
    result = codes("\n".join(lines))
    assert result == ["ML105"]
    assert time.perf_counter() - start < 2.0


def test_small_aliases_are_fine() -> None:
    r = load_text("base: &b {x: 1}\nother: *b\n")
    assert r.ok and r.data == {"base": {"x": 1}, "other": {"x": 1}}


def test_deep_nesting_is_bounded_not_a_crash() -> None:
    assert codes("a: " + "[" * 10_000 + "]" * 10_000) == ["ML107"]
    ok = "a: " + "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1)
    assert codes(ok) == []


def test_empty_and_comment_only_files() -> None:
    assert codes("") == ["ML108"]
    assert codes("# only a comment\n\n") == ["ML108"]


def test_multiple_documents_are_refused() -> None:
    assert codes("a: 1\n---\nb: 2\n") == ["ML110"]


def test_syntax_error_and_tabs() -> None:
    assert codes("a: [1, 2\n") == ["ML100"]
    r = load_text("a:\n\tb: 1\n")
    assert [d.code for d in r.diagnostics] == ["ML101"]
    assert r.diagnostics[0].line == 2


def test_mapping_as_key_is_refused() -> None:
    assert codes("? {a: 1}\n: x\n") == ["ML100"]


def test_non_utf8_bytes_give_a_position() -> None:
    text, problems = decode(b"a: 1\nb: caf\xe9\n", "t.yaml")
    assert text is None
    assert [(d.code, d.line, d.column) for d in problems] == [("ML109", 2, 7)]


def test_bom_is_accepted() -> None:
    text, problems = decode("\ufeffa: 1\n".encode(), "t.yaml")
    assert problems == [] and text == "a: 1\n"


def test_integer_keys_become_text() -> None:
    assert load_text("{15: [28], 25: [1]}").data == {"15": [28], "25": [1]}


def test_overflowing_numbers_are_not_finite() -> None:
    assert codes("a: 1e400\n") == ["ML111"]


def test_merge_keys_are_refused() -> None:
    assert codes("base: &b {x: 1}\nother:\n  <<: *b\n  y: 2\n") == ["ML113"]


def test_deep_flow_nesting_is_caught_before_libyaml() -> None:
    # Same answer whatever libyaml's own limits are: the first bracket past the bound.
    r = load_text("a: " + "{b: " * 100 + "1" + "}" * 100 + "\n")
    assert [(d.code, d.line, d.column) for d in r.diagnostics] == [("ML107", 1, 4 + 4 * 64)]


def test_brackets_in_quotes_and_comments_do_not_count() -> None:
    text = "a: '" + "[" * 100 + "'\n# " + "{" * 100 + "\nb: \"" + "[" * 100 + "\"\n"
    assert load_text(text).ok
