"""Strict YAML reading for every file ftctrl reads (scenarios, sweeps, ladders, suites, robots):
``yaml.safe_load`` rules with YAML 1.2 exponent floats, no duplicate keys, and size and node
limits checked before and after parsing (:mod:`ftctrl.limits`)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from . import limits as limits_mod
from .config import ConfigError, convert


class _Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that also reads ``1e-4`` as a float (YAML 1.2; PyYAML's 1.1 rules
    read it as a string). Nothing else changes: no tags, no object construction."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _construct_mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False):
    """Refuse duplicate keys (YAML says keys are unique; PyYAML would keep the last one)."""
    seen: dict = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=True)
        try:
            if key in seen:
                raise DuplicateKey(key, key_node.start_mark.line + 1, seen[key])
            seen[key] = key_node.start_mark.line + 1
        except TypeError:  # an unhashable key: SafeLoader reports it below
            continue
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


class DuplicateKey(yaml.YAMLError):
    def __init__(self, key, line: int, first: int):
        super().__init__(f"duplicate key {key!r}")
        self.key, self.line, self.first = key, line, first


_Loader.add_constructor("tag:yaml.org,2002:map", _construct_mapping)


def safe_load(text: str):
    """``yaml.safe_load`` with YAML 1.2 exponent floats and no duplicate keys (see :class:`_Loader`)."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader


def read_yaml(path: str | Path, limits: limits_mod.Limits = limits_mod.DEFAULT, what: str = "scenario") -> Any:
    """Parse a YAML file with ``yaml.safe_load`` rules, strictly: a regular UTF-8 file of at most
    ``limits.file_size`` bytes (checked before reading), no duplicate keys, at most
    ``limits.yaml_nodes`` values (aliases expanded). Errors name the file (and line)."""
    path = Path(path)
    src = str(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise ConfigError("", f"an existing {what} file", src, source=src) from None
    except OSError as err:
        raise ConfigError("", f"!cannot be read ({err.strerror})", source=src) from None
    import stat as stat_mod

    if not stat_mod.S_ISREG(st.st_mode):
        raise ConfigError("", f"!is not a regular file (a {what} file must be one)", source=src)
    if st.st_size > limits.file_size:
        raise ConfigError("", f"!is {limits_mod.human_bytes(st.st_size)}; the limit for a {what} file is "
                          f"{limits_mod.human_bytes(limits.file_size)} (raise it with --limit file_size=BYTES)", source=src)
    try:
        with open(path, "rb") as f:
            raw = f.read(int(limits.file_size) + 1)
    except OSError as err:
        raise ConfigError("", f"!cannot be read ({err.strerror})", source=src) from None
    if len(raw) > limits.file_size:
        raise ConfigError("", f"!is larger than the limit for a {what} file, {limits_mod.human_bytes(limits.file_size)} "
                          "(raise it with --limit file_size=BYTES)", source=src)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise ConfigError(f"line {line}", f"!is not UTF-8 text (byte 0x{raw[err.start]:02x} at offset {err.start}); "
                          f"save the {what} file as UTF-8", source=src) from None
    data = parse_text(text, src)
    n = limits_mod.count_nodes(data, limits.yaml_nodes)
    if n > limits.yaml_nodes:
        raise ConfigError("", f"!holds more than {limits.yaml_nodes:.0f} values (aliases expanded); the limit can be "
                          "raised with --limit yaml_nodes=N", source=src)
    return data


def parse_text(text: str, source: str) -> Any:
    """Parse YAML text; syntax errors and duplicate keys are a :class:`ConfigError` naming ``source``."""
    try:
        return safe_load(text)
    except DuplicateKey as err:
        raise ConfigError(f"line {err.line}", f"!duplicate key {err.key!r} (first at line {err.first}); "
                          "every key may appear once", source=source) from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "<parse>"
        problem = getattr(err, "problem", None) or "valid YAML"
        raise ConfigError(where, f"valid YAML ({problem})", source=source) from None
    except RecursionError:
        raise ConfigError("", "!is nested too deeply to parse", source=source) from None


def read_typed(path: str | Path, cls: type, limits: limits_mod.Limits, what: str) -> tuple[Any, dict]:
    """A YAML file (:func:`read_yaml`) whose top level is a mapping: (the typed config ``cls`` of
    it, the mapping itself); every error names the file."""
    source = str(path)
    data = read_yaml(path, limits, what=what)
    if not isinstance(data, dict):
        raise ConfigError("", "a mapping at the top level", data, source=source)
    try:
        return convert(cls, data), data
    except ConfigError as err:
        raise err.with_source(source) from None
