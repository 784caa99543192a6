"""Files that a crash cannot leave half-written (write-then-rename, durable appends), and
the checks every reader of a scenario-like file shares (numbers, key names)."""

from __future__ import annotations

import difflib
import json
import numbers
import os
from pathlib import Path

import numpy as np


def is_number(x) -> bool:
    """A real number, not a boolean (YAML's ``yes`` is not a length)."""
    return isinstance(x, (numbers.Real, np.number)) and not isinstance(x, (bool, np.bool_))


def unknown_keys(data: dict, known) -> list[str]:
    """The keys of ``data`` not in ``known``, each with the nearest known key as a hint."""
    hints = []
    for key in (k for k in data if k not in known):
        close = difflib.get_close_matches(str(key), list(known), n=1)
        hints.append(f"{key!r} (did you mean {close[0]!r}?)" if close else repr(key))
    return hints


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Replace ``path`` with ``data`` in one step: readers see the old file or the new one."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    tmp.replace(path)


def atomic_write_text(path: str | Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def append_line(path: str | Path, line: str) -> None:
    """Append one line durably; a line cut by an earlier crash is closed off first."""
    with open(path, "a+b") as fh:
        fh.seek(0, os.SEEK_END)
        if fh.tell():
            fh.seek(-1, os.SEEK_END)
            if fh.read(1) != b"\n":
                fh.write(b"\n")
        fh.write(line.encode() + b"\n")
        fh.flush()
        os.fsync(fh.fileno())


def read_json_lines(path: str | Path) -> list[dict]:
    """The records of a JSON-lines log; a last line cut by a crash is skipped (it reruns)."""
    path = Path(path)
    if not path.exists():
        return []
    records = []
    for line in path.read_text().splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return records


def read_mapping(path: str | Path, what: str = "scenario", yaml_file: bool | None = None) -> dict:
    """The mapping a JSON or YAML file holds (YAML when ``yaml_file``, or by default when
    the suffix is ``.yaml``/``.yml``; else JSON).

    Every problem raises one line naming the file: ``FileNotFoundError`` for a missing
    file, ``ValueError`` for a directory, an unreadable file, malformed JSON or YAML (with
    its line and column) or a file that holds no mapping; ``what`` names the kind of file.
    """
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path} is a directory, not a {what} file (JSON or YAML)")
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such {what} file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"{path}: cannot read the {what} file ({error})") from None
    if yaml_file or (yaml_file is None and path.suffix.lower() in (".yaml", ".yml")):
        import yaml

        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as error:
            mark = getattr(error, "problem_mark", None)
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
            problem = getattr(error, "problem", None) or str(error).splitlines()[0]
            raise ValueError(f"{path}: not valid YAML{where}: {problem}") from None
    else:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise ValueError(f"{path}: not valid JSON at line {error.lineno}, column {error.colno}: "
                             f"{error.msg}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a {what} file must hold a mapping, got {type(data).__name__}")
    return data
