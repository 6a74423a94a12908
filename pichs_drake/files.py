"""Files the tools read and write, made safe against hostile input and failed writes.

Reading: `read_input` takes only a regular file of at most `MAX_INPUT_BYTES` (a FIFO, a device
such as /dev/zero, a directory or a huge file is refused before anything is read); `load_yaml`
parses it with libyaml when present and refuses what YAML would otherwise accept silently or
slowly: duplicate keys (the last one would win), alias expansion beyond `MAX_YAML_NODES` values,
nesting deeper than `MAX_YAML_DEPTH`, recursive aliases and integers of more than
`MAX_INT_DIGITS` digits. `yaml_number` turns a loaded value into a finite float or says why not.
Every YAML file of the project (scenarios, controller configs) goes through `load_yaml`.

Writing: `check_outputs` checks every output of a command before its work starts (the folder
exists or can be made and takes a new file, the path is not a directory, a device or an input of
the same command, a picture has a known extension); `AtomicFile` / `atomic_write` write to a
temporary file in the destination folder and rename it over the destination, so a failed write
(a full disk) leaves the previous file, and no half-written one.

This module sits at the top level (beside errors.py and config.py) because every layer writes or
reads files: the scene format, the configs, the figures and recordings, the command line.
"""
from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path
from typing import Any, Iterable

import yaml

from pichs_drake.errors import InputFileError, OutputError, brief

# Largest input file read [bytes]: a scene of 1000 obstacles is about 200 kB; libyaml parses
# 1 MiB in about a second.
MAX_INPUT_BYTES = 1 << 20
# Values in a YAML document after alias expansion (a 1000-obstacle scene has about 60 000).
MAX_YAML_NODES = 500_000
# Nesting depth of a YAML document (a scene nests 5 deep).
MAX_YAML_DEPTH = 32
# Longest integer literal [digits]; anything longer is no physical quantity (and 1e309 is inf).
MAX_INT_DIGITS = 30
# Suffixes a picture may have (matplotlib's formats; none: PNG, under exactly the name given).
PICTURE_SUFFIXES = ("", ".png", ".pdf", ".svg", ".jpg", ".jpeg")

_BaseLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


# --------------------------------------------------------------------------------------------
# Reading


def read_input(path: str | Path, what: str = "file", limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of a regular file of at most `limit` bytes; raises InputFileError otherwise.

    The file is opened non-blocking and checked with fstat before any read, so a FIFO does not
    block and /dev/zero is not read until memory runs out."""
    fd = _open_input(path, what, limit)
    try:
        chunks, n = [], 0
        while n <= limit:
            chunk = os.read(fd, min(1 << 16, limit + 1 - n))
            if not chunk:
                break
            chunks.append(chunk)
            n += len(chunk)
        if n > limit:
            raise InputFileError(str(path), "(file)", f"is more than the {limit} bytes allowed")
        return b"".join(chunks)
    except OSError as e:
        raise InputFileError(str(path), "(file)", f"cannot be read ({_reason(e)})") from None
    finally:
        os.close(fd)


def check_input(path: str | Path, what: str = "file", limit: int = MAX_INPUT_BYTES) -> None:
    """Refuse, as `read_input` would, a path that is no regular readable file of at most `limit`
    bytes, for inputs that another library opens itself (LCM event logs)."""
    os.close(_open_input(path, what, limit))


def _open_input(path: str | Path, what: str, limit: int) -> int:
    """A read-only descriptor of `path` after fstat found a regular file of at most `limit` bytes."""
    src = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputFileError(src, "(file)", "no such file") from None
    except IsADirectoryError:
        raise InputFileError(src, "(file)", f"is a directory, not a {what}") from None
    except (OSError, ValueError) as e:
        raise InputFileError(src, "(file)", f"cannot be read ({_reason(e)})") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise InputFileError(src, "(file)", f"is a directory, not a {what}")
        if not stat.S_ISREG(st.st_mode):
            raise InputFileError(src, "(file)", f"is not a regular file (a FIFO, device or socket), not a {what}")
        if st.st_size > limit:
            raise InputFileError(src, "(file)", f"is {st.st_size} bytes, more than the {limit} allowed")
    except BaseException:
        os.close(fd)
        raise
    return fd


def _reason(e: BaseException) -> str:
    """The short reason of an OS error ("Permission denied"), without the path repeated."""
    strerror = getattr(e, "strerror", None)
    if strerror:
        return strerror
    text = str(e)
    return text.splitlines()[0] if text else type(e).__name__


class _Loader(_BaseLoader):  # type: ignore[misc, valid-type]
    """YAML's safe loader (libyaml's when installed) that refuses duplicate keys and huge integers."""

    def construct_mapping(self, node, deep=False):
        """The mapping of `node`; a key written twice is an error (YAML would keep the last)."""
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, Any] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:
                    continue  # unhashable: the base class says so
                if first is not key_node:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {brief(key)} (first on line {first.start_mark.line + 1})",
                        key_node.start_mark)
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node):
        """An integer; refused beyond MAX_INT_DIGITS digits (no float could hold it usefully)."""
        text = str(node.value)
        if sum(c.isdigit() for c in text) > MAX_INT_DIGITS:
            raise yaml.constructor.ConstructorError(
                None, None, f"an integer of {sum(c.isdigit() for c in text)} digits is too large", node.start_mark)
        return super().construct_yaml_int(node)


_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)


def _check_tree(root: yaml.Node) -> None:
    """Refuse a composed document whose alias expansion exceeds MAX_YAML_NODES values, that nests
    deeper than MAX_YAML_DEPTH or whose aliases are recursive (raises yaml.YAMLError).

    Iterative, with sizes and depths memoised per node: an alias bomb is measured, never expanded."""
    done: dict[int, tuple[int, int]] = {}
    open_: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, finished = stack.pop()
        if id(node) in done:
            continue
        kids = _children(node)
        if not finished:
            if id(node) in open_:
                raise yaml.composer.ComposerError(None, None, "a recursive alias (a value that contains itself)",
                                                  node.start_mark)
            open_.add(id(node))
            stack.append((node, True))
            for k in kids:
                if id(k) in open_:
                    raise yaml.composer.ComposerError(None, None, "a recursive alias (a value that contains "
                                                      "itself)", k.start_mark)
                if id(k) not in done:
                    stack.append((k, False))
            if len(open_) > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(None, None, f"nested more than {MAX_YAML_DEPTH} levels deep",
                                                  node.start_mark)
            continue
        size = 1 + sum(done[id(k)][0] for k in kids)
        depth = 1 + max((done[id(k)][1] for k in kids), default=0)
        if size > MAX_YAML_NODES:
            raise yaml.composer.ComposerError(None, None, f"more than {MAX_YAML_NODES} values once aliases are "
                                              "expanded", node.start_mark)
        if depth > MAX_YAML_DEPTH:
            raise yaml.composer.ComposerError(None, None, f"nested more than {MAX_YAML_DEPTH} levels deep",
                                              node.start_mark)
        open_.discard(id(node))
        done[id(node)] = (size, depth)


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def parse_yaml(text: str | bytes, source: str = "<yaml>") -> Any:
    """The value of one YAML document (None when empty); raises InputFileError naming the line
    and column of what is wrong (see the module docstring for what is refused)."""
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_tree(node)
        return loader.construct_document(node)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "(file)"
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise InputFileError(source, where, f"not valid YAML: {problem}") from None
    except RecursionError:  # the pure-Python parser on deep nesting (libyaml stops earlier)
        raise InputFileError(source, "(file)", f"not valid YAML: nested more than {MAX_YAML_DEPTH} levels deep") \
            from None
    finally:
        loader.dispose()


def load_yaml(path: str | Path, what: str = "YAML file") -> Any:
    """Read and parse a YAML file with every limit of this module; raises InputFileError."""
    return parse_yaml_bytes(read_input(path, what), str(path))


def parse_yaml_bytes(data: bytes, source: str) -> Any:
    """`parse_yaml` of a file's bytes (`read_input`'s), which must be UTF-8 text; for a caller
    that also keeps the bytes (a controller set hashes what it loaded)."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputFileError(source, "(file)", f"is not UTF-8 text (byte {e.start})") from None
    return parse_yaml(text, source)


def yaml_number(value: Any) -> float:
    """`value` (as loaded from YAML) as a finite float; raises ValueError with the reason, including
    the hint for YAML 1.1's exponents (`1e9` loads as text; `1.0e+9` is the number)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = _yaml11_float(value) if isinstance(value, str) else None
        if hint is not None:
            raise ValueError(f"expected a number, got the text {brief(value)} (YAML reads it as text: "
                             f"write {hint})")
        raise ValueError(f"expected a number, got {kind(value)}")
    try:
        v = float(value)
    except OverflowError:
        raise ValueError(f"is too large, got {brief(value)}") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise ValueError(f"must be finite, got {value}")
    return v


def _yaml11_float(text: str) -> str | None:
    """`text` rewritten as a YAML 1.1 float when it is a finite number YAML left as text (`1e9` ->
    `1.0e+9`); None when it is no number."""
    t = text.strip().lower()
    try:
        finite = abs(float(t)) < float("inf")
    except ValueError:
        return None
    if not finite or "e" not in t:
        return None
    mant, _, exp = t.partition("e")
    if "." not in mant:
        mant += ".0"
    if exp[:1] not in ("+", "-"):
        exp = "+" + exp
    return f"{mant}e{exp}"


def kind(value: Any) -> str:
    """What a value is, for messages: its type and a short repr ("nothing" for None)."""
    if value is None:
        return "nothing"
    return f"{type(value).__name__} {brief(value)}"


# --------------------------------------------------------------------------------------------
# Writing


def check_output(path: str | Path, inputs: Iterable[str | Path] = (), suffixes: Iterable[str] | None = None) -> Path:
    """The real destination of an output file, after checking, before any work, that it can be
    written there: not a directory, device or FIFO, not one of the command's `inputs`, a suffix in
    `suffixes` (if given), and a folder that exists (or can be made) and takes a new file.
    Raises OutputError (exit 2, one line)."""
    src = str(path)
    if not src.strip():
        raise OutputError("an output file name is empty")
    dest = Path(os.path.realpath(src))
    if os.path.lexists(dest):
        try:
            st = os.stat(dest)
        except OSError as e:
            raise OutputError(f"{src}: cannot be written ({_reason(e)})") from None
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{src}: is a directory; name a file to write")
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(f"{src}: is not a regular file (a device, FIFO or socket); name a file to write")
        for inp in inputs:
            if inp and _same_file(dest, inp):
                raise OutputError(f"{src}: is an input of this command; writing it would overwrite the input")
    if suffixes is not None and dest.suffix.lower() not in tuple(suffixes):
        allowed = ", ".join(s or "none" for s in suffixes)
        raise OutputError(f"{src}: unsupported file type {dest.suffix!r} (extensions: {allowed})")
    _check_folder(dest.parent, src)
    return dest


def check_output_dir(path: str | Path, names: Iterable[str], inputs: Iterable[str | Path] = ()) -> list[Path]:
    """Check an output folder (a directory, or a path where one can be made) and the files
    `names` a command writes into it (as `check_output`); returns their destinations."""
    src = str(path)
    if not src.strip():
        raise OutputError("an output folder name is empty")
    d = Path(os.path.realpath(src))
    if d.exists() and not d.is_dir():
        raise OutputError(f"{src}: is not a directory; name a folder to write into")
    return [check_output(d / n, inputs) for n in names]


def check_outputs(inputs: Iterable[str | Path | None] = (), files: Iterable[str | Path | None] = (),
                  pictures: Iterable[str | Path | None] = (),
                  folders: Iterable[tuple[str | Path | None, Iterable[str]]] = ()) -> list[Path]:
    """Every output of one command checked before its work (`files`, `pictures` with a picture
    suffix, `folders` with the names written into them; None entries are skipped), and no two
    outputs the same file. Returns the destinations; raises OutputError."""
    ins = [i for i in inputs if i]
    out: list[tuple[str, Path]] = []
    for f in files:
        if f is not None:
            out.append((str(f), check_output(f, ins)))
    for f in pictures:
        if f is not None:
            out.append((str(f), check_output(f, ins, PICTURE_SUFFIXES)))
    for d, names in folders:
        if d is not None:
            out += [(str(d), p) for p in check_output_dir(d, names, ins)]
    seen: dict[Path, str] = {}
    for name, dest in out:
        if dest in seen:
            raise OutputError(f"{name}: names the same file as {seen[dest]}; give each output its own file")
        seen[dest] = name
    return [d for _, d in out]


def _same_file(a: Path, b: str | Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _check_folder(folder: Path, src: str) -> None:
    """The folder exists (or its nearest existing ancestor does, a directory) and a new file can
    be created in it: a probe file is made and removed (the only test that holds for root too)."""
    d = folder
    while not d.exists():
        if d.parent == d:
            break
        d = d.parent
    if not d.is_dir():
        raise OutputError(f"{src}: {d} is not a directory")
    try:
        fd, probe = tempfile.mkstemp(dir=d, prefix=".pichs-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise OutputError(f"{src}: cannot write in {d} ({_reason(e)})") from None


class AtomicFile:
    """An output written all at once or not at all: write to `tmp` (a new file in the destination
    folder), then `commit()` renames it over the destination; `discard()` (or leaving the `with`
    block on an exception) removes it and keeps the previous file. A failed write or rename is an
    OutputError naming the destination."""

    def __init__(self, path: str | Path):
        self.name = str(path)
        self.dest = Path(os.path.realpath(path))
        try:
            self.dest.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=self.dest.parent, prefix=f".{self.dest.name}.", suffix=".tmp")
            os.close(fd)
        except OSError as e:
            raise OutputError(f"{self.name}: cannot be written ({_reason(e)})") from None
        self.tmp = Path(tmp)

    def commit(self) -> Path:
        """Flush the temporary file to disk and rename it over the destination; returns the path as given."""
        try:
            with open(self.tmp, "rb") as fh:
                os.fsync(fh.fileno())
            os.chmod(self.tmp, _mode_for(self.dest))
            os.replace(self.tmp, self.dest)
        except OSError as e:
            self.discard()
            raise OutputError(f"{self.name}: cannot be written ({_reason(e)})") from None
        return Path(self.name)

    def discard(self) -> None:
        """Remove the temporary file (the destination is left as it was)."""
        try:
            os.unlink(self.tmp)
        except FileNotFoundError:
            pass

    def __enter__(self) -> Path:
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.discard()
            if isinstance(exc, OSError):
                raise OutputError(f"{self.name}: cannot be written ({_reason(exc)})") from None
            return
        self.commit()


def _mode_for(dest: Path) -> int:
    """The permissions of the file being replaced, or the usual ones of a new file (umask applied)."""
    try:
        return stat.S_IMODE(os.stat(dest).st_mode)
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write(path: str | Path, data: str | bytes) -> Path:
    """Write `data` (text as UTF-8) to `path` atomically (see AtomicFile); returns the path as given."""
    with AtomicFile(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data.encode("utf-8") if isinstance(data, str) else data)
    return Path(str(path))
