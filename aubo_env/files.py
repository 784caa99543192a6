"""Files that a crash cannot leave half-written (write-then-rename, durable appends), and
the checks every reader of a scenario-like file shares (numbers, key names)."""

from __future__ import annotations

import difflib
import functools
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


#: The suffixes of the two file formats; any other suffix (or none) is told by content.
JSON_SUFFIXES = (".json",)
YAML_SUFFIXES = (".yaml", ".yml")


@functools.cache
def _yaml_loader():
    """PyYAML's safe loader, with two changes (a class built once, on first use: PyYAML is
    imported only when a YAML file is read).

    * Numbers in exponent form without a dot or an exponent sign (``1e-1``, ``1E5``,
      ``-2e+3``, ``.5e1``) are floats.  YAML 1.1's resolver reads them as strings (it wants
      ``1.0e-1``), which every reader then refused as "not a number"; YAML 1.2 and JSON
      read them as numbers, and so does every file here.
    * A key given twice in one mapping is an error, at any depth: PyYAML keeps the last
      one silently, and a scenario with two ``obstacles:`` keys planned with the second.
      Merge keys (``<<: *anchor``) still override, as YAML means them to.
    """
    import re

    import yaml

    class Loader(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            if isinstance(node, yaml.MappingNode):
                first = {}
                for key_node, _ in node.value:
                    if key_node.tag == "tag:yaml.org,2002:merge":
                        continue
                    key = self.construct_object(key_node, deep=True)
                    try:
                        seen = first.setdefault(key, key_node.start_mark)
                    except TypeError:  # an unhashable key: the base class says so
                        continue
                    if seen is not key_node.start_mark:
                        raise yaml.constructor.ConstructorError(
                            None, None, f"duplicate key {key!r} (first given at line {seen.line + 1}; "
                            "each key may appear once)", key_node.start_mark)
            return super().construct_mapping(node, deep)

    # add_implicit_resolver copies the resolver table into Loader first: SafeLoader, and
    # every other user of PyYAML, keep YAML 1.1's rules.
    Loader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
        list("-+0123456789."))
    return Loader


def load_yaml(text: str):
    """The data of a YAML document, read as :func:`_yaml_loader` says (exponent numbers
    are floats, a duplicate key is a ``yaml.YAMLError``)."""
    import yaml

    return yaml.load(text, Loader=_yaml_loader())  # a SafeLoader subclass: no arbitrary objects


def _unique_keys(pairs: list) -> dict:
    """A JSON object's pairs as a dict; ValueError for a key given twice (json keeps the last)."""
    out = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r} in a JSON object (each key may appear once)")
        out[key] = value
    return out


def _parse_json(path: Path, text: str):
    try:
        return json.loads(text, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not valid JSON at line {error.lineno}, column {error.colno}: "
                         f"{error.msg}") from None
    except ValueError as error:  # a duplicate key
        raise ValueError(f"{path}: {error}") from None


def _parse_yaml(path: Path, text: str):
    import yaml

    try:
        return load_yaml(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(error, "problem", None) or str(error).splitlines()[0]
        raise ValueError(f"{path}: not valid YAML{where}: {problem}") from None


def read_mapping(path: str | Path, what: str = "scenario", yaml_file: bool | None = None) -> dict:
    """The mapping a JSON or YAML file holds.

    The format: YAML when ``yaml_file``; else by the suffix, JSON for ``.json``, YAML for
    ``.yaml``/``.yml``; any other suffix (or none) by content: JSON when the text is valid
    JSON, else YAML (whose error is the one reported when it is neither).  YAML is read
    with :func:`load_yaml`: ``1e-1`` is a number, as in JSON.  A key given twice in one
    mapping, at any depth, is refused in both formats (both would keep the last silently).

    Every problem raises one line naming the file: ``FileNotFoundError`` for a missing
    file, ``ValueError`` for a directory, an unreadable file, malformed JSON or YAML (with
    its line and column), a duplicate key (and, in YAML, its line) or a file that holds no
    mapping; ``what`` names the kind of file.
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
    suffix = path.suffix.lower()
    if yaml_file or (yaml_file is None and suffix in YAML_SUFFIXES):
        data = _parse_yaml(path, text)
    elif suffix in JSON_SUFFIXES or yaml_file is False:
        data = _parse_json(path, text)
    else:
        try:
            data = json.loads(text, object_pairs_hook=_unique_keys)
        except json.JSONDecodeError:  # not JSON: YAML, then
            data = _parse_yaml(path, text)
        except ValueError as error:  # JSON, with a duplicate key
            raise ValueError(f"{path}: {error}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a {what} file must hold a mapping, got {type(data).__name__}")
    return data
