"""A checkpoint's state as plain data: one ``.npz`` archive of a JSON tree and the arrays it
names, read back with ``allow_pickle=False``, so that loading one runs no code, whoever wrote it.

What a plain state may hold: ``None``, booleans, integers, floats (NaN and infinities too),
strings, ``bytes`` (a ``bytearray`` comes back as ``bytes``), lists, tuples, dicts (of any of
these as keys), NumPy arrays (plain ``ndarray``, not a subclass) of numbers or booleans and
NumPy scalars, and the dataclasses the caller names (by name, their fields only, the same
mapping for writing and reading). Anything else (an object, a function, an object array, a
masked array, a dataclass not named) is refused when it is written (:class:`NotPlain`, naming
where in the state it is), so a trainer that keeps something pickle would be needed for finds
out at its first checkpoint, not at its first resume.

The archive: ``state.npy``, the JSON tree as UTF-8 bytes (``uint8``); ``a0.npy``, ``a1.npy``, ...,
the arrays and byte strings the tree refers to as ``{"$": "array", "i": 0}`` and
``{"$": "bytes", "i": 1}``, each named once. Tuples, dicts whose keys are not all strings (or
that hold the key ``"$"``), NumPy scalars and dataclasses are tagged the same way.

Reading allocates no more than the file holds: every entry must be stored uncompressed, its
declared sizes equal and within the file, the entries apart (none overlapping another), every
array's header no larger than its entry, each array named by the tree once, and the tree at
most :data:`MAX_TREE_BYTES`. Anything this module did not write is one line
(:class:`PlainStateError`), whatever in it is broken.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import zipfile
from collections.abc import Mapping
from typing import Any

import numpy as np

from .run_files import RunFileError, read_npy_header

FORMAT = "humanoid-crawl plain state 1"
"""The ``format`` the archive's tree names; an archive of another is refused."""
_TAG = "$"
_ARRAY_KINDS = "biufc"
"""NumPy dtype kinds a plain array may have: booleans and numbers (no objects, strings or voids)."""
MAX_TREE_BYTES = 4 * 2**20
"""Bytes, the largest JSON tree read (``state.npy``); a SAC state's is tens of kB (its journals'
actions are arrays, a node each: 18 kB at the smoke budget). Parsed, JSON takes up to some 50
times its bytes, so a tree at this limit takes about 200 MB."""


class NotPlain(TypeError):
    """A state holding something that is not plain data (the message says what and where)."""


class PlainStateError(ValueError):
    """An archive that is not a plain state this module wrote (the message says why, in one line)."""


def encode(state: Any, types: Mapping[str, type] | None = None) -> bytes:
    """``state`` as the bytes of a plain-state archive (module docstring); :class:`NotPlain` for
    a state that holds anything else. ``types``: the dataclasses it may hold, by the names
    :func:`decode` is given."""
    names = {cls: name for name, cls in (types or {}).items()}
    blobs: list[np.ndarray] = []

    def blob(array: np.ndarray) -> int:
        blobs.append(array)
        return len(blobs) - 1

    def tree(x: Any, where: str) -> Any:
        if x is None or isinstance(x, (bool, str)):
            return x
        if isinstance(x, int) and not isinstance(x, np.integer):
            return int(x)
        if isinstance(x, float) and not isinstance(x, np.floating):
            return float(x) if math.isfinite(x) else {_TAG: "float", "v": repr(float(x))}
        if isinstance(x, (bytes, bytearray)):
            return {_TAG: "bytes", "i": blob(np.frombuffer(bytes(x), dtype=np.uint8))}
        if isinstance(x, np.ndarray):
            if type(x) is not np.ndarray:
                raise NotPlain(f"{where} is a {type(x).__module__}.{type(x).__qualname__}, not a plain ndarray")
            if x.dtype.kind not in _ARRAY_KINDS or x.dtype.fields is not None:
                raise NotPlain(f"{where} is an array of {x.dtype}, not of numbers or booleans")
            return {_TAG: "array", "i": blob(x)}
        if isinstance(x, np.generic):
            if x.dtype.kind not in _ARRAY_KINDS:
                raise NotPlain(f"{where} is a NumPy {x.dtype} scalar, not a number or boolean")
            return {_TAG: "scalar", "i": blob(np.asarray(x))}
        if isinstance(x, list):
            return [tree(v, f"{where}[{i}]") for i, v in enumerate(x)]
        if isinstance(x, tuple):
            return {_TAG: "tuple", "items": [tree(v, f"{where}[{i}]") for i, v in enumerate(x)]}
        if isinstance(x, Mapping):
            if all(isinstance(k, str) for k in x) and _TAG not in x:
                return {k: tree(v, f"{where}[{k!r}]") for k, v in x.items()}
            return {_TAG: "dict", "items": [[tree(k, f"{where} key {k!r}"), tree(v, f"{where}[{k!r}]")]
                                            for k, v in x.items()]}
        if dataclasses.is_dataclass(x) and not isinstance(x, type):
            if type(x) not in names:
                raise NotPlain(f"{where} is a {type(x).__module__}.{type(x).__qualname__}, a dataclass not among "
                               f"those a plain state may hold ({sorted(names.values()) or 'none'})")
            fields = {f.name: tree(getattr(x, f.name), f"{where}.{f.name}") for f in dataclasses.fields(x)}
            return {_TAG: "dataclass", "type": names[type(x)], "fields": fields}
        raise NotPlain(f"{where} is a {type(x).__module__}.{type(x).__qualname__}, not plain data (numbers, "
                       f"strings, bytes, numeric arrays, lists, tuples, dicts, named dataclasses)")

    header = json.dumps({"format": FORMAT, "state": tree(state, "the state")}, allow_nan=False).encode()
    stream = io.BytesIO()
    np.savez(stream, state=np.frombuffer(header, dtype=np.uint8), **{f"a{i}": a for i, a in enumerate(blobs)})
    return stream.getvalue()


def is_plain(data: bytes) -> bool:
    """Whether ``data`` begins as a plain-state archive does (a zip file; a pickle never does)."""
    return data[:4] == b"PK\x03\x04"


def decode(data: bytes, where: str, types: Mapping[str, type] | None = None) -> Any:
    """The state the archive ``data`` holds (``where`` names it in messages); ``types``: the
    dataclasses it may hold, by class name (built from their fields, nothing else run).
    :class:`PlainStateError` of one line for an archive this module did not write."""
    try:
        return _decode(data, where, dict(types or {}))
    except PlainStateError:
        raise
    except (Exception, MemoryError) as e:  # anything else broken in a file this module did not write: one line
        raise PlainStateError(f"{where} is not a plain state this tool wrote ({type(e).__name__})") from None


def _short(x: Any) -> str:
    text = repr(x)
    return text if len(text) <= 60 else text[:57] + "..."


def _decode(data: bytes, where: str, types: dict[str, type]) -> Any:
    if not is_plain(data):  # a zip found further in (a pickle holding one, say) is not the archive
        raise PlainStateError(f"{where} is not a plain state (not a zip archive from its first byte)")
    arrays = _read_arrays(data, where)
    if "state" not in arrays:
        raise PlainStateError(f"{where} holds no state.npy: not a plain state")
    tree = arrays.pop("state")
    if tree.dtype != np.uint8 or tree.ndim != 1 or tree.size > MAX_TREE_BYTES:
        raise PlainStateError(f"{where}: its state.npy is not a JSON tree of at most {MAX_TREE_BYTES:,} bytes")
    try:
        doc = json.loads(tree.tobytes().decode())
    except (UnicodeDecodeError, ValueError, RecursionError) as e:
        raise PlainStateError(f"{where}: its state.npy is not JSON ({type(e).__name__})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        found = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise PlainStateError(f"{where} is of format {_short(found)}, not {FORMAT!r}")
    used: set[str] = set()

    def array(node: Mapping[str, Any]) -> np.ndarray:
        index = node.get("i")
        name = f"a{index}" if isinstance(index, int) and not isinstance(index, bool) else None
        if name not in arrays:
            raise PlainStateError(f"{where} names an array {_short(index)} it does not hold")
        if name in used:  # each is named once when written: a second name would copy it again
            raise PlainStateError(f"{where} names its array {index} twice")
        used.add(name)
        return arrays[name]

    def value(node: Any) -> Any:
        if isinstance(node, list):
            return [value(v) for v in node]
        if not isinstance(node, dict):
            return node
        if _TAG not in node:
            return {k: value(v) for k, v in node.items()}
        tag = node[_TAG]
        if tag == "array":
            return array(node)
        if tag == "bytes":
            a = array(node)
            if a.dtype != np.uint8 or a.ndim != 1:
                raise PlainStateError(f"{where}: a byte string is stored as {a.dtype} of shape {a.shape}")
            return a.tobytes()
        if tag == "scalar":
            a = array(node)
            if a.ndim != 0:
                raise PlainStateError(f"{where}: a scalar is stored with shape {a.shape}")
            return a[()]
        if tag == "float" and node.get("v") in ("nan", "inf", "-inf"):
            return float(node["v"])
        if tag == "tuple" and isinstance(node.get("items"), list):
            return tuple(value(v) for v in node["items"])
        if tag == "dict" and isinstance(node.get("items"), list) and all(
                isinstance(kv, list) and len(kv) == 2 for kv in node["items"]):
            out = {}
            for k, v in node["items"]:
                key = value(k)
                try:
                    hash(key)
                except TypeError:
                    raise PlainStateError(f"{where}: a dict key is a {type(key).__name__}") from None
                out[key] = value(v)
            return out
        if tag == "dataclass" and isinstance(node.get("fields"), dict):
            cls = types.get(node.get("type")) if isinstance(node.get("type"), str) else None
            if cls is None:
                raise PlainStateError(f"{where} holds a {_short(node.get('type'))}, not one of "
                                      f"{sorted(types) or 'no dataclass'}")
            names = {f.name for f in dataclasses.fields(cls)}
            if set(node["fields"]) != names:  # every field is written
                raise PlainStateError(f"{where}: its {cls.__name__} has fields {_short(sorted(node['fields']))}, "
                                      f"not {sorted(names)}")
            return cls(**{k: value(v) for k, v in node["fields"].items()})
        raise PlainStateError(f"{where} holds a node tagged {_short(tag)}, which a plain state does not")

    try:
        state = value(doc.get("state"))
    except RecursionError:
        raise PlainStateError(f"{where}: its state is nested too deeply") from None
    if used != set(arrays):
        raise PlainStateError(f"{where} holds arrays its state does not name ({sorted(set(arrays) - used)[:3]})")
    return state


def _read_arrays(data: bytes, where: str) -> dict[str, np.ndarray]:
    """Every array of the archive, once each entry is stored uncompressed, named once, and its
    header declares no more bytes than the entry holds (none is allocated before)."""
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        infos = archive.infolist()
    except (zipfile.BadZipFile, ValueError, OSError) as e:
        raise PlainStateError(f"{where} is not a plain state (not a zip archive: {e})") from None
    names = [i.filename for i in infos]
    if len(set(names)) != len(names):
        raise PlainStateError(f"{where} names an entry twice; it is not a file this tool wrote")
    end = 0
    for info in sorted(infos, key=lambda i: i.header_offset):  # each entry's bytes its own, within the file
        if not info.filename.endswith(".npy") or info.compress_type != zipfile.ZIP_STORED \
                or info.file_size != info.compress_size:
            raise PlainStateError(f"{where}: its entry {_short(info.filename)} is not an uncompressed .npy array")
        if info.header_offset < end or info.header_offset + info.compress_size > len(data):
            raise PlainStateError(f"{where}: its entries overlap or run past its end; it is not a file this tool wrote")
        end = info.header_offset + 30 + len(info.filename.encode()) + info.compress_size
    out: dict[str, np.ndarray] = {}
    for info in infos:
        with archive.open(info) as f:
            try:
                shape, _, dtype = read_npy_header(f, f"{where}: its entry {info.filename!r}")
            except RunFileError as e:
                raise PlainStateError(str(e)) from None
            if dtype.kind not in _ARRAY_KINDS or dtype.fields is not None:
                raise PlainStateError(f"{where}: its entry {_short(info.filename)} is of {dtype}, not numbers")
            if math.prod(shape) * dtype.itemsize > info.file_size:
                raise PlainStateError(f"{where}: its entry {_short(info.filename)} declares more bytes than it holds")
        with archive.open(info) as f:
            try:
                out[info.filename[:-4]] = np.lib.format.read_array(f, allow_pickle=False)
            except (ValueError, OSError, EOFError) as e:
                raise PlainStateError(f"{where}: its entry {info.filename!r} cannot be read ({e})") from None
    return out
