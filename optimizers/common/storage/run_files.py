"""Reading the files of a run or comparison folder, as of a folder a user may have been sent.

The rule (the docs' trust page states it to users):

* A file is read only if it is a **regular file**: never through a symbolic link, and never a
  FIFO, a device or a socket (checked with ``lstat`` before opening, opened with
  ``O_NOFOLLOW | O_NONBLOCK``, checked again with ``fstat``). A folder found by listing (a
  run folder, ``report_media/``) is used only if it is a real folder, not a link, so every
  file read or written in it is inside the folder the user named, and every write lands
  where the printed path says. The folder the user names may itself be reached through a
  link of theirs.
* Every file has a **byte limit** (:data:`LIMITS`), checked before it is read: no file makes
  the tool allocate more than its limit.
* A malformed file or field ends in **one line naming the file and the field**
  (:class:`RunFileError`, a ``ValueError``), from the typed readers below, which every caller
  shares instead of a ``try`` of its own.
* Measures must be finite and below :data:`ABSURD`: a fitness of 1e308 is refused by name.
"""

from __future__ import annotations

import json
import math
import os
import stat
import unicodedata
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

KiB = 1024
MiB = 1024 * KiB

GiB = 1024 * MiB
CHECKPOINT_NPZ_LIMIT = 4 * GiB
"""Bytes, the most read of a plain checkpoint (``checkpoint.npz``): a SAC run's holds its replay
buffer, 516 bytes a transition, so rl-zoo3's million transitions take about 0.5 GB; SAC refuses
a buffer whose checkpoint could not be read back under this limit before it starts."""

LIMITS: dict[str, int] = {
    "run.json": 1 * MiB,
    "result.json": 1 * MiB,
    "best.json": 16 * MiB,
    "final.json": 4 * MiB,
    "transfer.json": 1 * MiB,
    "comparison.json": 4 * MiB,
    "sweep.json": 4 * MiB,
    "curve.jsonl": 16 * MiB,
    "sessions.jsonl": 1 * MiB,
    "checkpoint.pkl": 256 * MiB,
    "checkpoint.npz": CHECKPOINT_NPZ_LIMIT,
    "config.toml": 1 * MiB,
    ".pt": 64 * MiB,
    ".npz": 4 * MiB,
    ".gif": 64 * MiB,
    ".png": 16 * MiB,
}
"""Bytes, the most read of each file (by name, else by suffix). Each is at least 30 times the
largest file of its kind that the committed campaigns hold (a paper-budget GA's ``curve.jsonl``
is 139 kB, a PPO ``best.json`` 18 kB, its policy 75 kB), so no honest run meets one."""
DEFAULT_LIMIT = 1 * MiB
"""Bytes, for a file :data:`LIMITS` does not name."""

ABSURD = 1e9
"""No measure of a trial comes near this (a 20 s trial covers metres and spends at most 20
motors x 50 N·m x 20 s = 20,000 N·m·s of energy): a larger magnitude in a run file is a corrupt
or crafted value, refused by name."""


class RunFileError(ValueError):
    """A file of a folder refused: the message names the file (and the field) and why, in one line."""


def limit_of(path: Path) -> int:
    """The byte limit of ``path`` (:data:`LIMITS`)."""
    name = Path(path).name
    return LIMITS.get(name, LIMITS.get(Path(name).suffix.lower(), DEFAULT_LIMIT))


def _kind(mode: int) -> str:
    for test, what in ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISCHR, "a device"), (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return what
    return "not a regular file"


def is_regular(path: Path) -> bool:
    """Whether ``path`` is a regular file itself, not a link to one (``lstat``)."""
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except OSError:
        return False


def exists(path: Path) -> bool:
    """Whether anything is at ``path``, a dangling link included (``lstat``)."""
    return os.path.lexists(path)


def is_real_dir(path: Path) -> bool:
    """Whether ``path`` is a folder itself, not a link to one (``lstat``)."""
    try:
        return stat.S_ISDIR(os.lstat(path).st_mode)
    except OSError:
        return False


def read_bytes(path: Path, limit: int | None = None, *, follow: bool = False) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` (default :func:`limit_of`).

    ``follow``: a link the user named on the command line (``--config``) may be followed, to a
    regular file only; a file found in a folder never is. Raises :class:`RunFileError` for a
    link, a FIFO, a device, a folder or a file over the limit, ``FileNotFoundError`` for none."""
    path = Path(path)
    limit = limit_of(path) if limit is None else limit
    try:
        before = os.stat(path) if follow else os.lstat(path)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path} is missing") from None
    if not stat.S_ISREG(before.st_mode):
        raise RunFileError(f"{path} is {_kind(before.st_mode)}; only regular files are read"
                           + ("" if follow else ", never through a link"))
    if before.st_size > limit:
        raise RunFileError(f"{path} is {before.st_size:,} bytes, over the limit of {limit:,} for this file")
    flags = os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | (0 if follow else os.O_NOFOLLOW)
    try:
        fd = os.open(path, flags)
    except OSError as e:  # swapped for a link since the lstat: ELOOP
        raise RunFileError(f"{path} cannot be opened as a regular file ({e.strerror})") from None
    try:
        now = os.fstat(fd)
        if not stat.S_ISREG(now.st_mode) or (now.st_dev, now.st_ino) != (before.st_dev, before.st_ino):
            raise RunFileError(f"{path} changed while it was opened; only regular files are read")
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(limit + 1)
    finally:
        os.close(fd)
    if len(data) > limit:
        raise RunFileError(f"{path} grew over the limit of {limit:,} bytes while it was read")
    return data


def read_text(path: Path, limit: int | None = None, *, follow: bool = False) -> str:
    """:func:`read_bytes` as UTF-8 text (a file that is not is refused by name)."""
    try:
        return read_bytes(path, limit, follow=follow).decode("utf-8")
    except UnicodeDecodeError as e:
        raise RunFileError(f"{path} is not UTF-8 text (byte {e.start})") from None


def _parsed(text: str, where: str) -> Any:
    """``text`` as JSON, or a :class:`RunFileError` saying what ``where`` (a file, or a file's line) is not."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise RunFileError(f"{where} is not valid JSON ({e.msg.removesuffix(' at')} at line {e.lineno} "
                           f"column {e.colno})") from None
    except RecursionError:
        raise RunFileError(f"{where} nests too deep to be a file of this tool") from None
    except ValueError as e:  # an integer of thousands of digits
        raise RunFileError(f"{where} is not a file of this tool ({printable(e)})") from None


def read_json(path: Path, limit: int | None = None, *, follow: bool = False) -> Any:
    """The JSON document in ``path`` (:func:`read_bytes`'s rules; ``follow`` for a path the user
    named); invalid JSON is refused by name."""
    return _parsed(read_text(path, limit, follow=follow), str(path))


def read_json_if_any(path: Path, limit: int | None = None) -> Any:
    """:func:`read_json`, or None where nothing is at ``path`` (a link, even dangling, is refused)."""
    return read_json(path, limit) if exists(path) else None


def read_jsonl(path: Path, limit: int | None = None) -> list[dict[str, Any]]:
    """The JSON objects of a JSON-lines file, one a line (blank lines skipped); refused by name
    and line where a line is not an object."""
    rows = []
    for n, line in enumerate(read_text(path, limit).splitlines(), 1):
        if not line.strip():
            continue
        row = _parsed(line, f"{path}: line {n}")
        if not isinstance(row, dict):
            raise RunFileError(f"{path}: line {n} must be a JSON object; got {_short(row)}")
        rows.append(row)
    return rows


def run_dirs(folder: Path) -> list[Path]:
    """The run folders in ``folder`` (folders holding a ``run.json``), sorted by name. A link to
    a folder there is refused by name: a run folder is a real folder inside the one named."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    found = []
    for child in sorted(folder.iterdir()):
        if child.is_symlink():
            if exists(child / "run.json"):  # a link to a run folder; other links are not run folders
                raise RunFileError(f"{child} is a symbolic link to a run folder; a run folder must be a real "
                                   f"folder inside {folder}, so nothing outside it is read or written")
            continue
        if is_real_dir(child) and exists(child / "run.json"):
            found.append(child)
    return found


def check_real_dir(path: Path) -> None:
    """Refuse ``path`` if it is a link or anything but a folder (where a folder is expected inside
    a folder: ``report_media/``)."""
    if exists(path) and not is_real_dir(path):
        raise RunFileError(f"{path} is {_kind(os.lstat(path).st_mode)}; it must be a real folder, so nothing "
                           f"outside the folder is read or written")


# -- fields -----------------------------------------------------------------------------------

def printable(text: Any) -> str:
    """``text`` with every control and format character (escape sequences, carriage returns,
    newlines, bidirectional overrides) written as its ``\\x``/``\\u`` escape: safe to print to a
    terminal or into one cell of a table."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() and unicodedata.category(c) != "Cf" else c.encode("unicode_escape").decode()
                   for c in text)


def _short(value: Any) -> str:
    text = printable(repr(value))
    return text if len(text) <= 80 else text[:77] + "..."


_WHAT = {str: "a string", int: "an integer", float: "a number", bool: "true or false", dict: "an object",
         list: "a list", type(None): "null"}


def field(doc: Mapping[str, Any], key: str, types: type | tuple[type, ...], path: Path,
          required: bool = True, default: Any = None) -> Any:
    """``doc[key]`` if it is of ``types`` (an int is a number; a bool is not), else a
    :class:`RunFileError` naming ``path`` and ``key``. Missing: the default, or refused if ``required``."""
    if not isinstance(doc, Mapping):
        raise RunFileError(f"{path} must hold a JSON object; got {_short(doc)}")
    if key not in doc:
        if required:
            raise RunFileError(f"{path}: field {key!r} is missing")
        return default
    value = doc[key]
    types = types if isinstance(types, tuple) else (types,)
    if float in types and int not in types:
        types = (*types, int)
    if (isinstance(value, bool) and bool not in types) or not isinstance(value, types):
        wanted = " or ".join(dict.fromkeys(_WHAT.get(t, t.__name__) for t in types
                                           if not (t is int and float in types)))
        raise RunFileError(f"{path}: field {key!r} must be {wanted}; got {_short(value)}")
    return value


def measure(doc: Mapping[str, Any], key: str, path: Path, required: bool = True, allow_nan: bool = False) -> float:
    """A measure field: a finite number of magnitude below :data:`ABSURD` (NaN where ``allow_nan``:
    no value), refused by name otherwise."""
    value = field(doc, key, float, path, required, math.nan)
    try:
        value = float(value)
    except OverflowError:
        value = math.inf
    if math.isnan(value) and allow_nan:
        return value
    if not math.isfinite(value) or abs(value) >= ABSURD:
        raise RunFileError(f"{path}: field {key!r} must be a finite number of magnitude below {ABSURD:g}; "
                           f"got {_short(doc.get(key))}")
    return value


def ratio(doc: Mapping[str, Any], key: str, path: Path) -> float:
    """A ratio field (``retention``, ``kept``): a number, finite or NaN (no value); missing is NaN.
    Ratios of small fitnesses may be large, so only infinity is refused."""
    value = field(doc, key, float, path, required=False, default=math.nan)
    try:
        value = float(value)
    except OverflowError:
        value = math.inf
    if math.isinf(value):
        raise RunFileError(f"{path}: field {key!r} must be a finite number or NaN; got {_short(doc.get(key))}")
    return value


def label_field(doc: Mapping[str, Any], key: str, path: Path, required: bool = True) -> str | None:
    """A name or label: a string of at most 200 printable characters."""
    value = field(doc, key, str, path, required)
    if value is not None and (len(value) > 200 or not value.isprintable()):
        raise RunFileError(f"{path}: field {key!r} must be at most 200 printable characters; got {_short(value)}")
    return value


# -- the files of a run -----------------------------------------------------------------------

def read_run_spec(run_dir: Path) -> dict[str, Any]:
    """``run.json``: the run's plan; its ``optimizer``, ``problem`` and ``options`` checked by type."""
    path = Path(run_dir) / "run.json"
    doc = read_json(path)
    label_field(doc, "optimizer", path)
    field(doc, "preset", (str, type(None)), path, required=False)
    field(doc, "problem", dict, path)
    field(doc, "options", dict, path, required=False)
    field(doc, "budget_sim_seconds", (float, type(None)), path, required=False)
    return doc


def read_result(run_dir: Path) -> dict[str, Any]:
    """``result.json``: how the run ended, every field checked by type (a failed run's fitness may be NaN)."""
    path = Path(run_dir) / "result.json"
    doc = read_json(path)
    label_field(doc, "label", path)
    field(doc, "seed", int, path)
    status = field(doc, "status", str, path)
    if status not in ("done", "failed"):
        raise RunFileError(f"{path}: field 'status' must be 'done' or 'failed'; got {_short(status)}")
    measure(doc, "best_fitness", path, required=False, allow_nan=True)
    for key in ("sim_seconds_used", "wall_seconds"):
        if key in doc and measure(doc, key, path) < 0:
            raise RunFileError(f"{path}: field {key!r} must be >= 0; got {_short(doc[key])}")
    field(doc, "generations", int, path, required=False)
    field(doc, "best", (dict, type(None)), path, required=False)
    field(doc, "error", (str, type(None)), path, required=False)
    return doc


FINAL_MEASURES = ("fitness", "distance", "energy", "efficiency")


def _check_suite(doc: Mapping[str, Any], path: Path, prefix: str = "") -> None:
    """A final evaluation's ``suite`` (optional): an object of conditions each with a finite ``fitness``."""
    suite = field(doc, "suite", dict, path, required=False, default={})
    for name, condition in suite.items():
        if not isinstance(condition, dict):
            raise RunFileError(f"{path}: field '{prefix}suite.{printable(name)}' must be an object; "
                               f"got {_short(condition)}")
        where = Path(f"{path}: {prefix}suite.{printable(name)}")
        measure(condition, "fitness", where, required="skipped" not in condition, allow_nan=True)
        field(condition, "diverged", int, where, required=False)


def read_final(run_dir: Path) -> dict[str, Any]:
    """``final.json``: the final evaluation; its measures finite and below :data:`ABSURD`, its
    suite an object of conditions each with a finite ``fitness``; a cross-engine one's
    ``engines`` the same per engine, and its ``transfer`` and ``robust_transfer`` ratios."""
    path = Path(run_dir) / "final.json"
    doc = read_json(path)
    for key in FINAL_MEASURES:
        measure(doc, key, path)
    measure(doc, "robust_fitness", path, required=False, allow_nan=True)
    ratio(doc, "retention", path)
    _check_suite(doc, path)
    for engine, one in field(doc, "engines", dict, path, required=False, default={}).items():
        where = Path(f"{path}: engines.{printable(engine)}")
        if not isinstance(one, dict):
            raise RunFileError(f"{where} must be an object; got {_short(one)}")
        measure(one, "fitness", where)
        measure(one, "robust_fitness", where, required=False, allow_nan=True)
        _check_suite(one, path, f"engines.{printable(engine)}.")
    for key in ("transfer", "robust_transfer"):
        ratios = field(doc, key, dict, path, required=False, default={})
        for name in ratios:
            ratio(ratios, name, Path(f"{path}: {key}"))
    field(doc, "episodes", int, path, required=False)
    field(doc, "diverged", int, path, required=False)
    field(doc, "divergence", str, path, required=False)
    field(doc, "protocol", dict, path, required=False)
    return doc


def read_transfer(run_dir: Path) -> dict[str, dict[str, Any]]:
    """``transfer.json``: {engine: measures}, each with a finite ``fitness`` and a ``kept`` (NaN allowed);
    with the suite run there (``transfer --suite-episodes``), its ``suite`` checked as a final
    evaluation's, a finite ``robust_fitness`` and a ``robust_kept`` ratio."""
    path = Path(run_dir) / "transfer.json"
    doc = read_json(path)
    if not isinstance(doc, dict):
        raise RunFileError(f"{path} must hold a JSON object of engines; got {_short(doc)}")
    for engine, t in doc.items():
        where = Path(f"{path}: {printable(engine)}")
        if not isinstance(t, dict):
            raise RunFileError(f"{where} must be an object; got {_short(t)}")
        measure(t, "fitness", where)
        ratio(t, "kept", where)
        field(t, "diverged", int, where, required=False)
        _check_suite(t, Path(str(path)), f"{printable(engine)}.")
        measure(t, "robust_fitness", where, required="suite" in t, allow_nan=True)
        ratio(t, "robust_kept", where)
    return doc


def read_curve(run_dir: Path) -> list[dict[str, Any]]:
    """``curve.jsonl``: a line per generation or update, each with numeric ``sim_seconds`` and
    ``best`` (NaN before a best), and ``diverged`` an integer where present."""
    path = Path(run_dir) / "curve.jsonl"
    rows = read_jsonl(path)
    for n, row in enumerate(rows, 1):
        where = Path(f"{path}: line {n}")
        measure(row, "sim_seconds", where)
        measure(row, "best", where, allow_nan=True)
        if "mean" in row:
            measure(row, "mean", where, allow_nan=True)
        if "diverged" in row and (field(row, "diverged", int, where) < 0):
            raise RunFileError(f"{where}: field 'diverged' must be >= 0")
    return rows


def read_comparison(folder: Path) -> dict[str, Any] | None:
    """A comparison folder's ``comparison.json`` (None where there is none), its lists checked by type."""
    path = Path(folder) / "comparison.json"
    doc = read_json_if_any(path)
    if doc is None:
        return None
    if not isinstance(doc, dict):
        raise RunFileError(f"{path} must hold a JSON object; got {_short(doc)}")
    for key, kind in (("entries", str), ("seeds", int)):
        values = field(doc, key, list, path, required=False, default=[])
        if not all(isinstance(v, kind) and not isinstance(v, bool) for v in values):
            raise RunFileError(f"{path}: field {key!r} must be a list of {_WHAT[kind].split()[-1]}s; got {_short(values)}")
    return doc


# -- array files, checked from their headers before any allocation ------------------------------

def _zip_entries(path: Path, data: bytes) -> dict[str, zipfile.ZipInfo]:
    """The entries of the zip archive ``data`` by name; an archive naming an entry twice (a reader
    would see only one of them checked) is refused."""
    import io

    try:
        infos = zipfile.ZipFile(io.BytesIO(data)).infolist()
    except (zipfile.BadZipFile, ValueError, OSError) as e:
        raise RunFileError(f"{path} is not a zip archive ({printable(e)})") from None
    entries = {i.filename: i for i in infos}
    if len(entries) != len(infos):
        raise RunFileError(f"{path} names an entry twice; it is not a file this tool wrote")
    return entries


def read_npy_header(f: Any, what: str) -> tuple[tuple[int, ...], bool, Any]:
    """The (shape, fortran order, dtype) of the ``.npy`` array whose file ``f`` is at its start,
    read from its header alone (at most 4 KiB of it), or :class:`RunFileError` naming ``what``."""
    import numpy as np

    try:
        version = np.lib.format.read_magic(f)
        read_header = np.lib.format.read_array_header_1_0 if version == (1, 0) \
            else np.lib.format.read_array_header_2_0
        return read_header(f, max_header_size=4 * KiB)
    except (ValueError, SyntaxError) as e:
        raise RunFileError(f"{what} has no valid .npy header ({printable(e)})") from None


def check_npz(path: Path, expected: Mapping[str, tuple[tuple[int, ...], Sequence[str]]], *,
              data: bytes | None = None) -> bytes:
    """The bytes of the ``.npz`` file ``path`` once its arrays, read from their headers, are
    exactly ``expected``'s: {name: (shape, accepted dtype strings)}; no array is allocated before.
    ``data``: the archive's bytes, already read (a part of a checkpoint), ``path`` naming it in messages."""
    import io

    import numpy as np

    data = read_bytes(path) if data is None else data
    entries = _zip_entries(path, data)
    if set(entries) != {f"{name}.npy" for name in expected}:
        raise RunFileError(f"{path} must hold exactly the arrays {sorted(expected)} (as .npy entries); holds "
                           f"{_short(sorted(entries))}")
    archive = zipfile.ZipFile(io.BytesIO(data))
    for name, (shape, dtypes) in expected.items():
        info = entries[f"{name}.npy"]
        itemsize = max(np.dtype(d).itemsize for d in dtypes)
        if info.file_size > 4 * KiB + itemsize * math.prod(shape):
            raise RunFileError(f"{path}: array {name!r} declares {info.file_size:,} bytes, more than shape {shape} holds")
        with archive.open(info) as f:
            header = read_npy_header(f, f"{path}: array {name!r}")
        got_shape, _, dtype = header
        if tuple(got_shape) != tuple(shape) or dtype.str.lstrip("<>=|") not in {np.dtype(d).str.lstrip("<>=|")
                                                                               for d in dtypes}:
            raise RunFileError(f"{path}: array {name!r} must have shape {tuple(shape)} and dtype "
                               f"{' or '.join(dtypes)}; has {tuple(got_shape)} {dtype}")
    return data


def check_torch_archive(path: Path, tensor_bytes: int, *, data: bytes | None = None) -> bytes:
    """The bytes of the ``torch.save`` file ``path`` once its zip entries, stored uncompressed as
    ``torch.save`` writes them, declare at most ``tensor_bytes`` (the policy's own state) plus
    1 MiB for the records: a file that would make ``torch.load`` allocate more is refused before
    it is loaded. Load the bytes returned (the file is read once). ``data``: the archive's bytes,
    already read (a part of a checkpoint), ``path`` naming it in messages."""
    data = read_bytes(path) if data is None else data
    entries = _zip_entries(path, data)
    if any(i.compress_type != zipfile.ZIP_STORED for i in entries.values()):
        raise RunFileError(f"{path} holds compressed entries; torch.save stores them as they are, so it is not "
                           f"this policy's weights")
    declared = sum(i.file_size for i in entries.values())
    if declared > tensor_bytes + 1 * MiB:
        raise RunFileError(f"{path} declares {declared:,} bytes; the policy holds {tensor_bytes:,}: it is not this "
                           f"policy's weights")
    return data
