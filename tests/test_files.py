"""files.py: inputs refused before they are read, YAML refused where it would mislead or explode,
outputs checked before the work and written whole or not at all."""
import os
import re
import stat

import pytest
import yaml

from pichs_drake import files
from pichs_drake.errors import InputFileError, OutputError, brief
from pichs_drake.files import (
    MAX_INPUT_BYTES,
    MAX_YAML_DEPTH,
    AtomicFile,
    atomic_write,
    check_output,
    check_outputs,
    parse_yaml,
    read_input,
    yaml_number,
)


# --------------------------------------------------------------------------------------------
# Resource exhaustion: what is read at all


def test_only_regular_files_are_read(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)  # opening it for reading would block forever without O_NONBLOCK
    for path, word in ((fifo, "not a regular file"), ("/dev/zero", "not a regular file"),
                       (tmp_path, "is a directory"), (tmp_path / "none.yaml", "no such file")):
        with pytest.raises(InputFileError, match=word) as e:
            read_input(path)
        assert e.value.field == "(file)"


def test_size_cap_before_reading(tmp_path):
    big = tmp_path / "big.yaml"
    with open(big, "wb") as fh:  # sparse: 50 MB on paper, nothing on disk
        fh.truncate(50 << 20)
    with pytest.raises(InputFileError, match=f"more than the {MAX_INPUT_BYTES} allowed"):
        read_input(big)
    ok = tmp_path / "ok.yaml"
    ok.write_bytes(b"a: 1\n" * 1000)
    assert read_input(ok) == b"a: 1\n" * 1000


def test_libyaml_is_used_when_installed():
    if yaml.__with_libyaml__:
        assert issubclass(files._Loader, yaml.CSafeLoader)


def _bomb(levels: int) -> str:
    """The billion-laughs document: 10**levels values from a few hundred bytes."""
    lines = ["l0: &l0 [x, x, x, x, x, x, x, x, x, x]"]
    for k in range(1, levels):
        lines.append(f"l{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * 10) + "]")
    return "\n".join(lines) + "\n"


def test_alias_expansion_is_bounded_and_never_performed():
    assert len(parse_yaml(_bomb(3))["l2"]) == 10  # 1000 values: fine
    with pytest.raises(InputFileError, match="values once aliases are expanded"):
        parse_yaml(_bomb(9), "bomb.yaml")  # 10^9 values: measured on the node graph, not built


def test_recursive_alias_and_depth_are_refused():
    with pytest.raises(InputFileError, match="recursive alias"):
        parse_yaml("a: &a [1, *a]\n")
    parse_yaml("[" * MAX_YAML_DEPTH + "]" * MAX_YAML_DEPTH)
    with pytest.raises(InputFileError, match="nested more than"):
        parse_yaml("[" * (MAX_YAML_DEPTH + 1) + "]" * (MAX_YAML_DEPTH + 1))
    with pytest.raises(InputFileError, match="nested more than"):
        parse_yaml("[" * 600 + "]" * 600)  # was a RecursionError (exit 1)
    # depth through aliases: each alias level adds the depth of what it names
    chain = "a0: &a0 [[[[[[[[1]]]]]]]]\n" + "".join(f"a{k}: &a{k} [[[[[[[[*a{k - 1}]]]]]]]]\n" for k in range(1, 6))
    with pytest.raises(InputFileError, match="nested more than"):
        parse_yaml(chain)


def test_duplicate_keys_are_refused_naming_both_lines():
    with pytest.raises(InputFileError, match=r"duplicate key 'width' \(first on line 2\)") as e:
        parse_yaml("vehicle:\n  width: 1.0\n  width: 0.1\n", "d.yaml")
    assert e.value.field.startswith("line 3")
    # a YAML merge may override what it merges: that is no duplicate
    assert parse_yaml("base: &b {w: 1, h: 2}\nx: {<<: *b, w: 3}\n")["x"] == {"w": 3, "h": 2}


def test_integers_are_converted_safely():
    with pytest.raises(InputFileError, match="an integer of 400 digits is too large"):
        parse_yaml("mass: " + "9" * 400 + "\n")
    assert parse_yaml("mass: 12\n")["mass"] == 12
    with pytest.raises(ValueError, match="too large"):
        yaml_number(10**400)  # float() would raise OverflowError
    with pytest.raises(ValueError, match="finite"):
        yaml_number(float("nan"))
    assert yaml_number(3) == 3.0


@pytest.mark.parametrize("text,hint", [("1e9", "1.0e+9"), ("2.5E3", "2.5e+3"), ("-4e-2", "-4.0e-2")])
def test_yaml11_exponent_hint(text, hint):
    value = parse_yaml(f"mass: {text}\n")["mass"]
    assert isinstance(value, str)  # YAML 1.1 reads it as text
    with pytest.raises(ValueError, match=re.escape(f"write {hint}")):
        yaml_number(value)
    assert isinstance(parse_yaml(f"mass: {hint}\n")["mass"], float)  # the hint is a number


def test_messages_cut_a_value_before_formatting_it():
    x: list = ["a"] * 10
    for _ in range(60):  # 10^60 values when repr'd in full: repr(x) would never return
        x = [x] * 10
    s = brief(x)
    assert len(s) <= 40 and s.startswith("[")
    assert len(brief("y" * 10**7)) <= 40
    assert "digits" in brief(10**5000)  # str() of it would raise ValueError (Python's digit limit)
    assert brief({"k": [1, 2]}) == "{'k': [1, 2]}"


# --------------------------------------------------------------------------------------------
# Outputs: checked before the work


def test_bad_output_paths_are_refused_before_the_work(tmp_path):
    a_file = tmp_path / "scene.yaml"
    a_file.write_text("x: 1\n")
    for path, word in ((tmp_path, "is a directory"), ("/dev/full", "not a regular file"),
                       (a_file / "x.json", "is not a directory"), ("/proc/x/y.json", "cannot write in"),
                       ("", "empty")):
        with pytest.raises(OutputError, match=word):
            check_output(path)
    with pytest.raises(OutputError, match="is an input of this command"):
        check_output(tmp_path / "." / "scene.yaml", inputs=[a_file])
    os.link(a_file, tmp_path / "hard.yaml")  # the same file under another name
    with pytest.raises(OutputError, match="is an input"):
        check_output(tmp_path / "hard.yaml", inputs=[a_file])
    with pytest.raises(OutputError, match="unsupported file type '.gif'"):
        check_output(tmp_path / "x.gif", suffixes=files.PICTURE_SUFFIXES)
    # a folder that does not exist yet is fine (it is made at the write); nothing is left behind
    assert check_output(tmp_path / "new" / "deep" / "r.json") == tmp_path / "new" / "deep" / "r.json"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hard.yaml", "scene.yaml"]


def test_two_outputs_may_not_be_one_file(tmp_path):
    with pytest.raises(OutputError, match="names the same file"):
        check_outputs(files=[tmp_path / "a.json", tmp_path / "b.html"], folders=[(tmp_path, ["a.json"])])
    assert len(check_outputs(files=[tmp_path / "a.json", None], pictures=[tmp_path / "a.png"])) == 2


# --------------------------------------------------------------------------------------------
# Outputs: written whole or not at all


def test_atomic_write_replaces_whole_and_keeps_the_mode(tmp_path):
    out = tmp_path / "r.json"
    out.write_text("old")
    out.chmod(0o640)
    assert atomic_write(out, "new") == out
    assert out.read_text() == "new" and stat.S_IMODE(out.stat().st_mode) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]  # no temporary file left


def test_a_failed_write_keeps_the_previous_file(tmp_path):
    out = tmp_path / "r.json"
    out.write_text("previous")
    with pytest.raises(OutputError, match="No space left"):
        with AtomicFile(out) as tmp:
            tmp.write_text("half of the new")
            raise OSError(28, "No space left on device")  # what a full disk does mid-write
    assert out.read_text() == "previous"
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]
    with pytest.raises(KeyError):  # any other failure: also no partial file, and it propagates
        with AtomicFile(tmp_path / "n.json") as tmp:
            tmp.write_text("x")
            raise KeyError("boom")
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


def test_writing_to_a_full_device_is_refused_not_truncated(tmp_path):
    """/dev/full cannot be a destination (it is no regular file), and writing into a folder on a
    device that fails leaves nothing: the temporary file is removed."""
    with pytest.raises(OutputError):
        check_output("/dev/full")
    if os.path.exists("/dev/full"):
        with pytest.raises(OutputError, match="No space left"):
            with AtomicFile(tmp_path / "x.bin"):
                with open("/dev/full", "wb") as dev:
                    dev.write(b"x" * 10)
                    dev.flush()
        assert list(tmp_path.iterdir()) == []
