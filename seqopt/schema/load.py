"""Loading TOML files into the strict schemas, with one-line errors.

Every failure (unreadable file, TOML syntax, unknown or misspelt key, wrong type, NaN,
impossible value, impossible layout) becomes an :class:`~seqopt.errors.InputError` naming
the field path and the reason; nothing is computed before the whole file validates.
"""

from __future__ import annotations

import difflib
import errno
import functools
import os
import re
import stat
import tomllib
import types
import typing
from pathlib import Path

from pydantic import BaseModel, ValidationError
from pydantic.fields import FieldInfo

from seqopt.errors import InputError

PACKAGE_ROOT = Path(__file__).resolve().parents[2]

MAX_INPUT_BYTES = 4 * 1024 * 1024
"""Largest input file read (model, problem, schedule): ten times the largest real one."""

MAX_NESTING = 32
"""Deepest nesting of arrays and tables in an input file (the schemas need three)."""

_BOM = b"\xef\xbb\xbf"


def _unwrap(annotation):
    """The BaseModel class inside Optional[...] / list[...] / Annotated[...], if any."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _unwrap(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType, list):
        for arg in typing.get_args(annotation):
            found = _unwrap(arg)
            if found is not None:
                return found
        return None
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def _fields_at(root: type[BaseModel], loc: tuple) -> list[str]:
    """Field names of the table at ``loc`` (the parent of an unknown key)."""
    cls = root
    for part in loc:
        if isinstance(part, int) or cls is None:
            continue
        field = cls.model_fields.get(part)
        if field is None:
            return []
        cls = _unwrap(field.annotation)
    return list(cls.model_fields) if cls is not None else []


def _path(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def format_validation_error(root: type[BaseModel], err: ValidationError) -> tuple[str, str]:
    """(field path, reason) of the first error pydantic found."""
    errors = err.errors()
    # a misspelt key also makes its correct name "missing": report the misspelling
    e = next((x for x in errors if x["type"] == "extra_forbidden"), errors[0])
    loc = tuple(e["loc"])
    kind = e["type"]
    if kind == "extra_forbidden":
        key = str(loc[-1])
        known = _fields_at(root, loc[:-1])
        close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return _path(loc), f"unknown key '{key}'{hint}"
    if kind == "missing":
        return _path(loc), "required but missing"
    msg = e["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if kind == "finite_number":
        msg = "must be a finite number (NaN and infinity are refused)"
    got = e.get("input")
    if kind.endswith("_type") or kind.startswith("literal") or kind == "finite_number":
        msg += f" (got {got!r})"
    return _path(loc), msg


def _stat_reason(exc: OSError) -> str:
    if exc.errno in (errno.ENOENT, errno.ENOTDIR):
        return "file not found"
    if exc.errno == errno.ENAMETOOLONG:
        return "file name too long"
    return f"cannot read file ({exc.strerror or exc.__class__.__name__})"


def _not_regular(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "is a directory, not a file"
    kind = "a FIFO" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode) else "a device"
    return f"is {kind}, not a regular file"


def read_input_text(path: str | Path) -> str:
    """The text of an input file, read within bounds; anything else raises InputError.

    Only a regular file is opened (a FIFO, a device such as /dev/zero, a directory are
    refused from their ``stat``), at most :data:`MAX_INPUT_BYTES` are read, and the text
    must be UTF-8 without a byte-order mark."""
    p = Path(path)
    src = str(p)
    try:
        st = os.stat(p)
    except OSError as exc:
        raise InputError(src, "", _stat_reason(exc)) from None
    except ValueError:  # an embedded NUL byte
        raise InputError(src, "", "not a valid file name") from None
    if not stat.S_ISREG(st.st_mode):
        raise InputError(src, "", _not_regular(st.st_mode))
    limit = f"an input file is at most {MAX_INPUT_BYTES // (1024 * 1024)} MB"
    if st.st_size > MAX_INPUT_BYTES:
        raise InputError(src, "", f"{st.st_size} bytes is too large; {limit}")
    try:
        # non-blocking: should the file have been swapped for a FIFO since the stat, the
        # open does not wait for a writer, and the fstat below refuses it
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            mode = os.fstat(fh.fileno()).st_mode
            if not stat.S_ISREG(mode):
                raise InputError(src, "", _not_regular(mode))
            data = fh.read(MAX_INPUT_BYTES + 1)
    except OSError as exc:
        raise InputError(src, "", _stat_reason(exc)) from None
    if len(data) > MAX_INPUT_BYTES:
        raise InputError(src, "", f"more than {MAX_INPUT_BYTES} bytes; {limit}")
    if data.startswith(_BOM):
        raise InputError(src, "", "starts with a UTF-8 byte-order mark; save it without one")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(src, "", f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                                  f"{exc.start})") from None


# tokens that open or close a string, a comment or a nesting level
_TOML_TOKENS = re.compile(r'"""|\'\'\'|["\'#\[\]{}\n\\]')
_JSON_TOKENS = re.compile(r'["\[\]{}\n\\]')


def nesting_error(text: str, toml: bool = True) -> str | None:
    """Why ``text`` nests arrays or tables deeper than :data:`MAX_NESTING`, or None.

    A scan of the brackets outside strings (and TOML comments), before the parser, which
    recurses once per level, sees the text. ``toml``: TOML's strings and comments, else
    JSON's."""
    depth, line, state, skip = 0, 1, None, -1
    for m in (_TOML_TOKENS if toml else _JSON_TOKENS).finditer(text):
        tok = m.group()
        if tok == "\n":
            line += 1
            if state in ('"', "'", "#"):  # single-line strings and comments end here
                state = None
            continue
        if m.start() < skip or state == "#":
            continue
        if state is None:
            if tok in ("[", "{"):
                depth += 1
                if depth > MAX_NESTING:
                    return (f"arrays or {'tables' if toml else 'objects'} nested more than "
                            f"{MAX_NESTING} deep (line {line})")
            elif tok in ("]", "}"):
                depth = max(depth - 1, 0)
            elif tok != "\\":
                state = tok  # a string (or a TOML comment) opens
        elif tok == "\\":
            if state in ('"', '"""'):
                skip = m.end() + 1  # the escaped character
        elif tok == state:
            state = None
    return None


def read_toml(path: str | Path) -> dict:
    """Parse a TOML file; unreadable, oversized, too deeply nested or malformed files
    raise InputError."""
    p = Path(path)
    text = read_input_text(p)
    deep = nesting_error(text, toml=True)
    if deep:
        raise InputError(str(p), "", deep)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(str(p), "", f"malformed TOML: {exc}") from None
    except RecursionError:
        raise InputError(str(p), "", "arrays or tables nested too deeply") from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        raise InputError(str(p), "", f"malformed TOML: {exc}") from None


def validate(cls: type[BaseModel], data: dict, source: str):
    """Validate ``data`` against schema ``cls``; errors become InputError."""
    try:
        obj = cls.model_validate(data)
    except ValidationError as err:
        field, reason = format_validation_error(cls, err)
        raise InputError(source, field, reason) from None
    check = getattr(obj, "layout_errors", None)
    if check is not None:
        problems = check()
        if problems:
            field, reason = problems[0]
            raise InputError(source, field, reason)
    return obj


def is_bare_name(name: str | Path) -> bool:
    """Whether ``name`` is a file name alone, with no directory part (``x.toml``, not
    ``./x.toml`` or ``dir/x.toml``)."""
    text = str(name)
    return bool(text) and text not in (".", "..") and Path(text).name == text \
        and not any(sep and sep in text for sep in (os.sep, os.altsep))


def _exists(p: Path) -> bool:
    try:
        os.stat(p)
    except (OSError, ValueError):  # not there, a name too long, a NUL byte
        return False
    return True


def builtin_file(name: str | Path, folder: str) -> Path | None:
    """The project's ``folder/name`` or ``folder/name.toml`` for a bare name, or None."""
    if not is_bare_name(name):
        return None
    for candidate in (PACKAGE_ROOT / folder / str(name),
                      PACKAGE_ROOT / folder / f"{name}.toml"):
        if _exists(candidate):
            return candidate
    return None


def resolve_path(name: str | Path, folder: str) -> Path:
    """A file path as given, or a bare name looked up in the project's ``folder``.

    A path with a directory part is taken as it is: when it is not there, reading it says
    so (it is never replaced by a built-in file of the same name). A bare name
    (``robinson2016_pouch_1km`` or ``robinson2016_pouch_1km.toml``) is a file in the
    current folder if there is one, else ``folder/NAME`` or ``folder/NAME.toml`` of the
    checkout (seqopt is installed in editable mode from its checkout); when it is neither,
    an InputError says where it was looked for.
    """
    p = Path(name)
    if not is_bare_name(name):
        return p
    try:
        os.stat(p)
        return p
    except FileNotFoundError:
        pass
    except (OSError, ValueError):  # a name too long, a NUL byte: reading it says so
        return p
    found = builtin_file(name, folder)
    if found is None:
        raise InputError(str(name), "", f"file not found (a bare name is looked for in the "
                                        f"current folder, then in {folder}/)")
    return found


def load_model(path: str | Path, resolve: bool = True):
    """Load and validate a conveyor description (``models/*.toml``): a path, or with
    ``resolve`` a bare name in ``models/`` (see :func:`resolve_path`)."""
    from seqopt.schema.model import ConveyorModel

    p = resolve_path(path, "models") if resolve else Path(path)
    return validate(ConveyorModel, read_toml(p), str(p))


# ------------------------------------------------------------------- command-line values
@functools.lru_cache(maxsize=None)
def _field_model(cls: type[BaseModel], name: str) -> type[BaseModel]:
    """A one-field schema holding ``cls.name``'s type and constraints, for validating a
    single value by the same rules as the file field."""
    from pydantic import create_model

    from seqopt.schema.model import Strict

    info = cls.model_fields[name]
    return create_model(f"{cls.__name__}_{name}", __base__=Strict,
                        value=(info.annotation, info))


def check_value(value, cls: type[BaseModel], name: str, flag: str, source: str = ""):
    """``value`` validated by the bounds of schema field ``cls.name`` (e.g. a command-line
    flag that overrides a file field); a bad one raises InputError naming ``flag``."""
    try:
        _field_model(cls, name).model_validate({"value": value})
    except ValidationError as err:
        _, reason = format_validation_error(_field_model(cls, name), err)
        if "(got " not in reason:
            reason += f" (got {value!r})"
        raise InputError(source, flag, reason) from None
    return value


def field_bound(cls: type[BaseModel], name: str, kind: str = "le") -> float:
    """The ``le``, ``lt``, ``ge`` or ``gt`` bound of schema field ``cls.name``."""
    import annotated_types

    want = {"le": annotated_types.Le, "lt": annotated_types.Lt, "ge": annotated_types.Ge,
            "gt": annotated_types.Gt}[kind]

    def search(annotation, metadata):
        for m in metadata:
            if isinstance(m, want):
                return getattr(m, kind)
            if isinstance(m, FieldInfo):  # Annotated[float, Field(...)]
                found = search(None, m.metadata)
                if found is not None:
                    return found
        for arg in typing.get_args(annotation):
            found = search(arg, getattr(arg, "__metadata__", ()))
            if found is not None:
                return found
        return None

    info = cls.model_fields[name]
    found = search(info.annotation, info.metadata)
    if found is None:
        raise KeyError(f"{cls.__name__}.{name} has no '{kind}' bound")
    return found
