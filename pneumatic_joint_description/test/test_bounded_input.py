"""The one YAML loader (aliases, anchors, size, depth refused) and bounded file reads."""

import os

import pytest
import yaml

from pneumatic_joint_description import bounded_input
from pneumatic_joint_description.bounded_input import (
    MAX_YAML_BYTES,
    MAX_YAML_DEPTH,
    InputError,
    load_yaml,
    read_regular_file,
    read_yaml_file,
    shortened,
)

#: A "billion laughs" document: 9 levels of 9 aliases each, 9^9 strings once expanded.
BOMB = "a0: &a0 [lol]\n" + "".join(
    f"a{i}: &a{i} [{','.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 10))


def test_plain_yaml_reads_as_safe_load_reads_it():
    text = ("name: pick\ndt: 0.001\npreset: waypoints\nstart: {angle_deg: 0, hold: 0.5}\n"
            "segments:\n  - {angle_deg: 45, move_time: 0.7, hold: 0.8}\nflag: true\n"
            "empty:\nvalue: 7.0e5\n")
    assert load_yaml(text) == yaml.safe_load(text)
    assert load_yaml(text.encode()) == yaml.safe_load(text)


def test_a_billion_laughs_document_is_refused_at_its_first_anchor():
    assert len(BOMB) < 500
    with pytest.raises(InputError, match=r"trajectory definition: an anchor \(a0\) at line 1, "
                                         "column 5: aliases and anchors are not read"):
        load_yaml(BOMB, "the trajectory definition")


@pytest.mark.parametrize("text", ["a: &x 1\nb: 2\n", "a: *x\n", "- &x {k: 1}\n"])
def test_any_alias_or_anchor_is_refused(text):
    with pytest.raises(InputError, match="aliases and anchors are not read"):
        load_yaml(text)


def test_nesting_is_bounded():
    nested = "[" * MAX_YAML_DEPTH + "]" * MAX_YAML_DEPTH
    assert load_yaml(nested) is not None
    with pytest.raises(InputError, match=f"nesting deeper than {MAX_YAML_DEPTH} levels"):
        load_yaml("[" + nested + "]")
    with pytest.raises(InputError):
        load_yaml("[" * 100_000)  # never a RecursionError or a crash of the parser


def test_the_size_is_bounded_before_parsing():
    at_bound = "#" * MAX_YAML_BYTES
    assert load_yaml(at_bound) is None
    with pytest.raises(InputError, match=f"has {MAX_YAML_BYTES + 1} bytes, more than "
                                         f"the {MAX_YAML_BYTES}"):
        load_yaml(at_bound + "#")
    # Bytes, not characters: a text of two-byte characters is refused at half the count.
    with pytest.raises(InputError, match="bytes, more than"):
        load_yaml("#" + "é" * (MAX_YAML_BYTES // 2))


@pytest.mark.parametrize("text", ["a: [1, 2", "x: " + "1" * 5000, b"a: \xff"])
def test_what_is_not_yaml_is_an_input_error(text):
    with pytest.raises(InputError, match="the YAML text is not valid YAML"):
        load_yaml(text)


def test_shortened_cuts_long_texts_and_says_how_long():
    assert shortened("short") == "short"
    long = "x" * 10_000
    assert shortened(long) == "x" * bounded_input.MAX_ECHO + "... (10000 characters)"
    assert shortened(long, 5) == "xxxxx... (10000 characters)"


def test_a_fifo_device_or_directory_is_refused_without_blocking(tmp_path):
    os.mkfifo(tmp_path / "fifo.yaml")
    for path, kind in ((tmp_path / "fifo.yaml", "a FIFO"), ("/dev/zero", "a character device"),
                       (tmp_path, "a directory")):
        with pytest.raises(InputError, match=f"is not a regular file \\({kind}\\)"):
            read_regular_file(path, 100)


def test_a_file_over_the_limit_is_refused_and_links_are_followed_only_if_asked(tmp_path):
    (tmp_path / "f").write_bytes(b"x" * 100)
    assert read_regular_file(tmp_path / "f", 100) == b"x" * 100
    with pytest.raises(InputError, match="has 100 bytes, more than 99"):
        read_regular_file(tmp_path / "f", 99)
    (tmp_path / "link").symlink_to(tmp_path / "f")
    assert read_regular_file(tmp_path / "link", 100) == b"x" * 100
    with pytest.raises(InputError, match="is a symbolic link"):
        read_regular_file(tmp_path / "link", 100, follow_symlinks=False)
    with pytest.raises(FileNotFoundError):
        read_regular_file(tmp_path / "none", 100)


def test_read_yaml_file_names_the_file(tmp_path):
    (tmp_path / "ok.yaml").write_text("a: 1\n")
    assert read_yaml_file(tmp_path / "ok.yaml") == {"a": 1}
    (tmp_path / "bomb.yaml").write_text(BOMB)
    with pytest.raises(InputError, match=f"{tmp_path / 'bomb.yaml'}: an anchor"):
        read_yaml_file(tmp_path / "bomb.yaml")
    os.mkfifo(tmp_path / "fifo.yaml")
    with pytest.raises(InputError, match="a FIFO"):
        read_yaml_file(tmp_path / "fifo.yaml")
