"""One schema for every file a user writes: the keys declared as data, read
by one reader.

A schema is a dict of key name -> ``Key``: its type, unit, bounds, default
and a one-line doc. Tables nest (``table``), arrays of tables repeat one
(``tables``), and a table whose key names are the user's (``[axes.TARGET]``,
``[vary.NAME]``, ``[buttons]``) gives every entry the same declaration
(``entries``). ``read`` reads a TOML file and ``check`` checks a parsed
dict; both refuse, with the file, the key and the line:

* unknown keys, naming the nearest known one ("did you mean ...");
* wrong types, NaN and infinities, integers too large for a float, text
  with control characters (a NUL from ``"\\u0000"``);
* values out of bounds;
* missing keys that have no default.

and return a plain dict with the defaults filled in (numbers as float,
integers as int). The error class is the caller's, so each file keeps its
own. ``markdown`` writes a schema's table for the README
(``python -m bikesim.schema --markdown NAME``). Imports only
``bikesim.files`` and ``bikesim.errors`` of the project.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import tomllib
from dataclasses import dataclass, field

from bikesim.errors import InputError
from bikesim.files import read_text, shown

REQUIRED = object()      # a key without a default: it must be given
OPTIONAL = None          # absent stays absent (the reader decides)


@dataclass(frozen=True)
class Key:
    """One key's declaration.

    Parameters
    ----------
    kind : str
        ``number`` (read as float), ``integer``, ``flag``, ``text``,
        ``choice``, ``texts`` (a list of text), ``table``, ``tables`` (an
        array of tables), ``entries`` (user-named entries, each as
        ``item``) or ``value`` (checked by ``check`` alone).
    doc, unit : str
        One line for the README; a number's SI unit.
    low, high : float
        A number's bounds (inclusive unless ``low_open``/``high_open``).
    default : object
        The value when absent; ``REQUIRED``; ``OPTIONAL`` (stays absent).
    keys, item, names, noun
        A table's keys; an entries table's declaration for each entry, the
        names it allows (empty: any) and what a name is ("input").
    check : callable
        value -> None when valid, else what was expected.
    expected, needs, default_doc : str
        A ``value``'s or text's kind in words; the message for a table
        missing a required key; the default as the README says it.
    """
    kind: str
    doc: str = ""
    unit: str = ""
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    default: object = OPTIONAL
    choices: tuple = ()
    keys: dict = field(default_factory=dict)
    item: "Key | None" = None
    names: tuple = ()
    noun: str = "key"
    check: object = None
    expected: str = ""
    needs: str = ""
    default_doc: str = ""


def number(doc, unit="", low=-math.inf, high=math.inf, default=OPTIONAL, **kw) -> Key:
    """A finite number (read as float) from low to high, in unit."""
    return Key("number", doc, unit, low, high, default=default, **kw)


def integer(doc, low=-math.inf, high=math.inf, default=OPTIONAL, unit="", **kw) -> Key:
    """A whole number from low to high."""
    return Key("integer", doc, unit, low, high, default=default, **kw)


def flag(doc, default=OPTIONAL, **kw) -> Key:
    return Key("flag", doc, default=default, **kw)


def text(doc, default=OPTIONAL, **kw) -> Key:  # no control characters
    return Key("text", doc, default=default, **kw)


def choice(doc, choices, default=OPTIONAL, **kw) -> Key:
    return Key("choice", doc, choices=tuple(choices), default=default, **kw)


def texts(doc, default=OPTIONAL, expected="a list of names") -> Key:
    return Key("texts", doc, default=default, expected=expected)


_EMPTY = object()


def table(doc, keys, default=_EMPTY, **kw) -> Key:
    """A table [name]; absent, read as an empty one (every key's default),
    unless default is REQUIRED or OPTIONAL (absent stays absent)."""
    return Key("table", doc, keys=keys, default={} if default is _EMPTY else default, **kw)


def tables(doc, keys) -> Key:
    return Key("tables", doc, keys=keys, default=())


def entries(doc, item, names=(), noun="key", default=None) -> Key:
    return Key("entries", doc, item=item, names=tuple(names), noun=noun,
               default={} if default is None else default)


def value(doc, check, expected, default=OPTIONAL, unit="", **kw) -> Key:
    return Key("value", doc, unit, default=default, check=check, expected=expected, **kw)


# --- where each key is in the text: (key, ..., array index, ...) -> line
_BARE = r"[A-Za-z0-9_-]+|\"(?:[^\"\\]|\\.)*\"|'[^']*'"
_DOTTED = rf"(?:{_BARE})(?:\s*\.\s*(?:{_BARE}))*"
_HEADER = re.compile(rf"\s*(\[\[?)\s*({_DOTTED})\s*\]\]?")
_ASSIGN = re.compile(rf"\s*({_DOTTED})\s*=")


def _parts(dotted: str) -> tuple:
    return tuple(p[1:-1] if p[:1] in "\"'" else p
                 for p in re.findall(_BARE, dotted))


def key_lines(text: str) -> dict:
    """The line where each key (and table) of a TOML text is first written:
    (name, ..., index in an array of tables, ...) -> line number. A best
    effort for messages: keys inside multi-line strings are skipped."""
    lines, arrays, current, in_string = {}, {}, (), None
    for number_, line in enumerate(text.splitlines(), start=1):
        if in_string:
            if line.count(in_string) % 2:
                in_string = None
            continue
        header = _HEADER.match(line)
        if header:
            path = ()
            for part in _parts(header[2]):
                path += (part,)
                if path in arrays and (header[1] == "[" or path != _parts(header[2])):
                    path += (arrays[path],)
            if header[1] == "[[":
                arrays[path] = arrays.get(path, -1) + 1
                path += (arrays[path],)
            current = path
            lines.setdefault(current, number_)
            continue
        assign = _ASSIGN.match(line)
        if assign:
            path = current
            for part in _parts(assign[1]):
                path += (part,)
                lines.setdefault(path, number_)
        for quote in ('"""', "'''"):
            if line.count(quote) % 2:
                in_string = quote
    return lines


# --- checking
@dataclass
class _Reading:
    """What a message needs: the source (file, --set), key lines, error."""
    source: str
    error: type
    lines: dict
    defaults: bool = True

    def refuse(self, path: tuple, message: str):
        raise self.error(f"{self.source}: {message}{self.where(path)}")

    def where(self, path: tuple) -> str:
        while path:
            if path in self.lines:
                return f" (line {self.lines[path]})"
            path = path[:-1]
        return ""


def name_of(path: tuple) -> str:
    """A key's name in messages: dotted, with array indices from 1
    (gates[2].at); a top-level key in quotes."""
    out = ""
    for part in path:
        out += f"[{part + 1}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out if len(path) > 1 else repr(out)


def _dotted(path: tuple) -> str:
    name = name_of(path)
    return name[1:-1] if len(path) == 1 else name


def show(v) -> str:
    """A value as a message shows it: short, on one line."""
    if isinstance(v, int) and not isinstance(v, bool) and abs(v) >= 10 ** 20:
        return f"a {len(str(abs(v)))}-digit integer"
    text_ = repr(v)
    return text_ if len(text_) <= 60 else text_[:50] + ("...'" if isinstance(v, str) else "...")


def _bound(x, whole=False) -> str:
    if whole:
        return str(int(x))
    return repr(float(x)) if abs(x) < 1e16 else f"{x:g}"


def range_expected(key: Key, side: str = "both") -> str:
    """The bounds of a number key as a message says them (side "low" or
    "high": that bound alone, the one a value broke)."""
    unit = f" {key.unit}" if key.unit else ""
    whole = key.kind == "integer"
    low, high = _bound(key.low, whole), _bound(key.high, whole)
    lo = f"{'>' if key.low_open else '>='} {low}" if key.low > -math.inf else ""
    hi = f"{'<' if key.high_open else '<='} {high}" if key.high < math.inf else ""
    if side != "both":
        return (lo if side == "low" else hi) + unit
    if lo and hi:
        return f"from {low}{' (exclusive)' if key.low_open else ''} to " \
               f"{high}{' (exclusive)' if key.high_open else ''}{unit}"
    return (lo or hi) + unit if (lo or hi) else unit.strip()


def expected_of(key: Key) -> str:
    """What a key's value must be, in words."""
    if key.kind in ("number", "integer"):
        kind = "a number" if key.kind == "number" else "a whole number"
        bounds = range_expected(key)
        return f"{kind} {bounds}" if bounds else kind
    return {"flag": "true or false", "text": key.expected or "text (in quotes)",
            "choice": "one of " + ", ".join(repr(c) for c in key.choices),
            "texts": key.expected, "value": key.expected,
            "table": "a table", "tables": "tables", "entries": "a table"}[key.kind]


def _number_problem(key: Key, v) -> str | None:
    whole = key.kind == "integer"
    if isinstance(v, bool) or not isinstance(v, int if whole else (int, float)):
        return "expected a whole number" if whole else (
            f"expected a number{' of ' + key.unit if key.unit else ''}")
    try:
        finite = math.isfinite(v)
    except OverflowError:            # an integer beyond any float
        return f"out of range: expected a number {range_expected(key)}".rstrip()
    if not finite:
        bounds = range_expected(key)
        return "expected a finite number" + (f" {bounds}" if bounds else "")
    low_bad = v <= key.low if key.low_open else v < key.low
    high_bad = v >= key.high if key.high_open else v > key.high
    if low_bad or high_bad:
        side = range_expected(key, "low" if low_bad else "high")
        return f"expected {'a whole number' if whole else 'a number'} {side}"
    return None


def _text_problem(v) -> str | None:
    if not isinstance(v, str):
        return "expected text (in quotes)"
    if any(ord(c) < 32 or ord(c) == 127 for c in v):
        return "expected text without control characters"
    return None


def problem(key: Key, v) -> str | None:
    """None when v is a valid value for a (non-table) key, else what was
    expected ("expected ...")."""
    if key.kind in ("number", "integer"):
        found = _number_problem(key, v)
    elif key.kind == "flag":
        found = None if isinstance(v, bool) else "expected true or false"
    elif key.kind == "text":
        found = _text_problem(v)
    elif key.kind == "choice":
        found = None if v in key.choices and not isinstance(v, bool) else \
            "expected " + expected_of(key)
    elif key.kind == "texts":
        found = None if isinstance(v, list) and all(
            _text_problem(x) is None for x in v) else f"expected {key.expected}"
    else:
        found = None
    if found is None and key.check is not None:
        what = key.check(v)
        found = f"expected {what}" if what else None
    return found


def _unknown(reading: _Reading, path: tuple, known, noun="key", sections=False):
    near = difflib.get_close_matches(str(path[-1]), [str(k) for k in known], n=1, cutoff=0.6)
    options = ", ".join(known)
    if sections:
        hint = f"did you mean [{near[0]}]? " if near else ""
        reading.refuse(path, f"unknown section [{path[-1]}]: {hint}expected one of {options}")
    hint = f"did you mean {_dotted(path[:-1] + (near[0],))}? " if near else ""
    if noun == "key":
        reading.refuse(path, f"unknown key {name_of(path)}: {hint}expected one of {options}")
    reading.refuse(path, f"{_dotted(path)}: unknown {noun}: {hint}expected one of {options}")


def _check_table(reading: _Reading, path: tuple, keys: dict, data, needs="") -> dict:
    if not isinstance(data, dict):
        label = _dotted(path)
        reading.refuse(path, f"{label} = {show(data)}: expected a table [{label}]")
    sections = bool(keys) and all(k.kind in ("table", "entries") for k in keys.values())
    for k in data:
        if k not in keys:
            _unknown(reading, path + (k,), list(keys), sections=sections and not path)
    out = {}
    for k, key in keys.items():
        if k in data:
            out[k] = _check_value(reading, path + (k,), key, data[k])
        elif key.default is REQUIRED and reading.defaults:
            _missing(reading, path, keys, data, needs)
        elif key.default is not OPTIONAL and reading.defaults:
            out[k] = _check_value(reading, path + (k,), key, key.default)
    return out


def _missing(reading: _Reading, path: tuple, keys: dict, data: dict, needs: str):
    """Refuse a table for the required keys it lacks (all of them named)."""
    lacking = [k for k, key in keys.items() if key.default is REQUIRED and k not in data]
    first = path + (lacking[0],)
    if needs:
        reading.refuse(path, f"{_dotted(path)}: {needs}")
    if keys[lacking[0]].kind == "table":
        reading.refuse(path, f"missing table [{_dotted(first)}]")
    if len(lacking) == 1:
        reading.refuse(first, f"{_dotted(first)}: missing: expected "
                       f"{expected_of(keys[lacking[0]])}")
    reading.refuse(path, f"{_dotted(path) if path else 'the file'}: missing "
                   f"{', '.join(lacking)}")


def _check_value(reading: _Reading, path: tuple, key: Key, v):
    if key.kind == "table":
        return _check_table(reading, path, key.keys, v, key.needs)
    if key.kind == "tables":
        label = _dotted(path)
        if not isinstance(v, (list, tuple)) or not all(isinstance(x, dict) for x in v):
            reading.refuse(path, f"{label}: expected tables [[{label}]]")
        return [_check_table(reading, path + (i,), key.keys, x) for i, x in enumerate(v)]
    if key.kind == "entries":
        if not isinstance(v, dict):
            reading.refuse(path, f"{_dotted(path)} = {show(v)}: expected a table "
                           f"[{_dotted(path)}]")
        for name in v:
            if key.names and name not in key.names:
                _unknown(reading, path + (name,), list(key.names), key.noun)
        return {name: _check_value(reading, path + (name,), key.item, x)
                for name, x in v.items()}
    found = problem(key, v)
    if found:
        reading.refuse(path, f"{_dotted(path)} = {show(v)}: {found}")
    if key.kind == "number":
        return float(v)
    return list(v) if key.kind == "texts" else v


def check(data: dict, schema: dict, source: str, error=InputError, text: str = "",
          defaults: bool = True) -> dict:
    """data (a parsed TOML table) checked against schema: the checked dict
    with defaults filled in, or ``error`` naming source, key and (from the
    text, if given) line. defaults=False: only what data gives (a file
    that overrides another), nothing required."""
    reading = _Reading(str(source), error, key_lines(text) if text else {}, defaults)
    return _check_table(reading, (), schema, data)


def parse(path, what: str, error=InputError) -> tuple[dict, str]:
    """(the parsed TOML, its text) of a user's file; every problem raises
    ``error`` naming the file."""
    text_ = read_text(path, what, error)
    try:
        return tomllib.loads(text_), text_
    except ValueError as e:      # TOMLDecodeError, or an integer of 4300+ digits
        raise error(f"{path}: not valid TOML: {e}") from None


def read(path, schema: dict, what: str, error=InputError) -> tuple[dict, str]:
    """A user's TOML file read and checked: (the checked dict, its text)."""
    data, text_ = parse(path, what, error)
    return check(data, schema, str(path), error, text_), text_


def refuse(error, source, text_: str, path: tuple, message: str):
    """Raise error for a check a reader makes beyond the schema (values
    that must agree), naming the source, the key's name and its line."""
    _Reading(str(source), error, key_lines(text_) if text_ else {}).refuse(path, message)


def check_number(error, source, text_: str, path: tuple, v, key: Key) -> float:
    """One number checked against bounds known only while reading (a
    finish line within the road)."""
    found = problem(key, v)
    if found:
        refuse(error, source, text_, path, f"{_dotted(path)} = {show(v)}: {found}")
    return float(v) if key.kind == "number" else v


# --- the README's tables
_TYPES = {"number": "number", "integer": "integer", "flag": "true/false", "text": "text",
          "choice": "choice", "texts": "list of text", "value": "value"}


def _rows(schema: dict, prefix: str):
    for name, key in schema.items():
        full = f"{prefix}{name}"
        if key.kind == "table":
            yield from _rows(key.keys, f"{full}.")
        elif key.kind == "tables":
            yield from _rows(key.keys, f"{full}[].")
        elif key.kind == "entries":
            label = key.noun.upper() if key.noun != "key" else "NAME"
            if key.item.kind in ("table", "tables"):
                yield from _rows(key.item.keys, f"{full}.{label}.")
            else:
                yield f"{full}.{label}", key.item
        else:
            yield full, key


def documented_keys(schema: dict) -> list[str]:
    """Every key of a schema as the README names it (road.width,
    gates[].at, axes.INPUT.range)."""
    return [name for name, _ in _rows(schema, "")]


def _default_text(key: Key) -> str:
    if key.default_doc:
        return key.default_doc
    if key.default is REQUIRED:
        return "required"
    if key.default is OPTIONAL:
        return ""
    if isinstance(key.default, bool):
        return "true" if key.default else "false"
    if isinstance(key.default, str):
        return f'"{key.default}"'
    if isinstance(key.default, (list, tuple)):
        return "[" + ", ".join(f'"{x}"' for x in key.default) + "]"
    return f"{key.default:g}" if isinstance(key.default, float) else str(key.default)


def _type_text(key: Key) -> str:
    if key.kind in ("number", "integer"):
        return f"{key.kind} {range_expected(dataclasses.replace(key, unit=''))}".strip()
    return " or ".join(f'"{c}"' for c in key.choices) if key.kind == "choice" else (
        key.expected if key.kind == "value" else _TYPES[key.kind])


def markdown(schema: dict) -> str:
    """A schema as the README's table: key, type, unit, default, doc."""
    lines = ["| key | type | unit | default | what it is |", "|---|---|---|---|---|"]
    for name, key in _rows(schema, ""):
        cells = (f"`{name}`", _type_text(key), key.unit, _default_text(key), key.doc)
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    """``python -m bikesim.schema MODULE:NAME``: that schema's README table
    (the schema module knows no reader: it is named by the caller)."""
    import argparse
    import importlib
    parser = argparse.ArgumentParser(prog="python -m bikesim.schema")
    parser.add_argument("schema", help="MODULE:NAME, e.g. bikesim.world.course:SCHEMA")
    parser.add_argument("--markdown", action="store_true", help="the README's table (default)")
    args = parser.parse_args(argv)
    module, _, name = args.schema.partition(":")
    # run as __main__, this file is a second module: the readers' keys are
    # declared with bikesim.schema's, so its markdown reads them
    me = importlib.import_module("bikesim.schema")
    print(me.markdown(getattr(importlib.import_module(module), name or "SCHEMA")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
