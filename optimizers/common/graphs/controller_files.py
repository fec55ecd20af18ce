"""``best.json``: a controller saved as JSON, with the problem it was made for and the
optimiser that made it, so that any controller that was run can be replayed.

Layout (schema version 3)::

    {"schema_version": 3, "kind": "oscillator_graph",
     "optimizer": {"name": "ga", "entry_point": "optimizers.oscillator_ga:OscillatorGA"},
     "controller": {...},            # the kind's to_dict(); or a trainer's manifest keys
     "problem": {...}, "result": {...},
     "body": {"actuation": "torque", "joint_strength": [...20 N·m], "joint_springs": null}}

``body`` (:func:`~humanoid_crawl_env.body_record.body_record`) is the body the controller was
made for, from the problem's env keywords: a file whose body is not the one its problem builds
here (a changed default, an edited file), or whose controller drives other outputs than that
body's (a 20-motor graph on the 46 muscles), is refused by name. Files without it (made before
it) load as before.

Loading resolves ``kind`` among the registered controller kinds; a kind not yet registered
(a plugin's own) is found by importing the optimiser recorded in the file, by its *name*,
through this machine's registry (built-ins and installed entry points), never by importing
whatever module path the file names. Version-1 files (no ``optimizer``) and version-2 files
(whose graphs are all open loop) still load.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from . import oscillator_graph, sensory_graph  # noqa: F401  (register the built-in controller families)
from ..contract import registry
from ..contract.controllers import Controller, JsonController, controller_files_read, controller_kind, controller_kinds
from ..contract.plugin import PluginError
from ..contract.problem import TRUSTED_ENV_IDS, Problem, check_env_id
from ..storage.results import write_json
from ..storage.run_files import RunFileError, read_json

SCHEMA_VERSION = 3
"""Version of the controller JSON files (2: the optimiser that made it is recorded; 3: a graph
may have sensor nodes, the kind ``sensory_oscillator_graph``, so that a release that cannot run
one refuses the file by its version)."""
READABLE_VERSIONS = (1, 2, 3)

_BUILTIN_KINDS = {"sb3_ppo": "ppo"}
"""Kinds of version-1 files, which record no optimiser: the built-in optimiser that defines each."""
_PACKAGE_KINDS = {"steering": "optimizers.library.steering"}
"""Kinds this package defines outside ``optimizers.common`` (which cannot import them at its own
import without a cycle): the fixed module of each, imported when a file names the kind."""


def optimizer_record(name: str) -> dict[str, str]:
    """What a ``best.json`` records of the optimiser ``name``: its name and entry point."""
    return {"name": name, "entry_point": registry.source(name)}


def body_of(problem: Problem) -> dict[str, Any] | None:
    """The body ``problem``'s env builds (:func:`~humanoid_crawl_env.body_record.body_record`), or
    None for an env that is not this package's."""
    if problem.env_id not in TRUSTED_ENV_IDS:
        return None
    from humanoid_crawl_env.body_record import body_record

    return body_record(problem.env_kwargs)


def check_body(path: Any, recorded: Any, problem: Problem, controller: Any = None) -> None:
    """Refuse, naming what differs, a ``best.json`` whose recorded body is not the one its problem
    builds here, or whose controller's outputs (``controller.layout``) are another body's."""
    current = body_of(problem)
    if current is None:
        return
    if recorded is not None:
        from humanoid_crawl_env.body_record import body_mismatch

        if not isinstance(recorded, Mapping):
            raise ValueError(f"{path}: its 'body' must be a mapping; got {type(recorded).__name__}")
        differs = body_mismatch(recorded, current)
        if differs is not None:
            raise ValueError(f"{path} was made for another body than its problem builds here: {differs}")
    layout = getattr(controller, "layout", None)
    if layout is not None and layout.actuation != current["actuation"]:
        raise ValueError(f"{path}: its controller drives actuation={layout.actuation!r} ({layout.size} outputs), "
                         f"but the problem's body has actuation={current['actuation']!r}")


def controller_document(controller: JsonController, problem: Problem, optimizer: Mapping[str, str] | None = None,
                        extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The JSON document of a controller: schema version, kind, optimiser, the controller, its
    problem, and the body it was made for (:func:`body_of`). A controller whose outputs
    (``controller.layout``) are another body's than the problem's is refused (ValueError, one
    line), so no file is written that :func:`load_controller` would refuse."""
    check_body(f"cannot save a {controller.kind} controller", None, problem, controller)
    doc: dict[str, Any] = {"schema_version": SCHEMA_VERSION, "kind": controller.kind}
    if optimizer is not None:
        doc["optimizer"] = dict(optimizer)
    body = body_of(problem)
    return doc | {"controller": controller.to_dict(), "problem": problem.to_dict(),
                  **({"body": body} if body is not None else {}), **(extra or {})}


def save_controller(path: str | Path, controller: JsonController, problem: Problem,
                    extra: Mapping[str, Any] | None = None, optimizer: Mapping[str, str] | None = None) -> None:
    """Write ``controller`` to ``path`` as JSON (atomically); :func:`load_controller` reads it back."""
    write_json(Path(path), controller_document(controller, problem, optimizer, extra))


def _resolve_kind(path: Path, doc: Mapping[str, Any], kind: Any) -> Any:
    """The loader of ``kind``, importing the optimiser the file says made it if need be."""
    loader = controller_kind(kind) if isinstance(kind, str) else None
    if loader is not None:
        return loader
    if isinstance(kind, str) and kind in _PACKAGE_KINDS:
        import importlib

        importlib.import_module(_PACKAGE_KINDS[kind])  # this package's own module, never one a file names
        return controller_kind(kind)
    record = doc.get("optimizer")
    if isinstance(record, Mapping) and isinstance(record.get("name"), str):
        name, recorded = record["name"], record.get("entry_point")
    elif kind in _BUILTIN_KINDS:
        name, recorded = _BUILTIN_KINDS[kind], None
    else:
        raise ValueError(f"{path}: unknown controller kind {kind!r}; known: {controller_kinds()}")
    try:
        here = registry.source(name)
    except ValueError:
        raise ValueError(f"{path} was made by optimizer {name!r} ({recorded!r}), which is not installed here; "
                         f"install the package that provides it") from None
    if recorded is not None and recorded != here:
        raise ValueError(f"{path} was made by optimizer {name!r} from {recorded!r}, but {name!r} here is {here}")
    try:
        registry.get(name)  # its module registers its controller kinds on import
    except PluginError as e:
        raise ValueError(f"{path}: {e}") from None
    loader = controller_kind(kind) if isinstance(kind, str) else None
    if loader is None:
        raise ValueError(f"{path}: unknown controller kind {kind!r}: optimizer {name!r} ({here}) does not "
                         f"register it; known: {controller_kinds()}")
    return loader


def files_read(path: Path, doc: Mapping[str, Any]) -> tuple[str, ...] | None:
    """The keys of the ``best.json`` document ``doc`` naming the files its controller is loaded
    from, as its kind registered them (importing the optimiser that made it, by name, if need be:
    the answer must not depend on what this process imported before); None where the kind says
    nothing or cannot be resolved here."""
    try:
        _resolve_kind(Path(path), doc, doc.get("kind"))
    except ValueError:
        return None
    return controller_files_read(doc.get("kind"))


def _check_kind_of_optimizer(path: Path, doc: Mapping[str, Any], kind: Any) -> None:
    """A file whose optimiser declares the kinds it makes (``CONTROLLER_KINDS``) may hold only those."""
    record = doc.get("optimizer")
    if not (isinstance(record, Mapping) and isinstance(record.get("name"), str)):
        return
    try:
        declared = registry.get(record["name"]).CONTROLLER_KINDS
    except (PluginError, ValueError):
        return  # resolving the kind already said what is missing
    if declared and kind not in declared:
        raise ValueError(f"{path} says it was made by optimizer {record['name']!r}, which makes controllers of kind "
                         f"{', '.join(declared)}, not {kind!r}; it is not loaded")


def load_controller(path: str | Path, allow_env_ids: tuple[str, ...] = (),
                    follow: bool = False) -> tuple[Controller, Problem]:
    """Read a controller file written by :func:`save_controller` (or a trainer's ``best.json``).

    Nothing in the file runs code, and it is read only as a regular file (never a FIFO or a
    device; through a link only with ``follow``, for the path a user named) of at most
    :data:`~.run_files.LIMITS`' bytes: its env id must be this package's (or in ``allow_env_ids``),
    its controller kind one the optimiser that made it declares, and a kind kept in files
    loads them as plain data (see each loader)."""
    path = Path(path)
    try:
        doc = read_json(path, follow=follow)  # a regular file within its limit (:mod:`.run_files`); a link
        # only where ``follow`` (a path the user named on the command line)
    except FileNotFoundError:
        raise ValueError(f"controller file not found: {path}") from None
    except RunFileError as e:
        raise ValueError(f"controller file {e}") from None
    if not isinstance(doc, dict) or doc.get("schema_version") not in READABLE_VERSIONS:
        raise ValueError(f"{path}: not a controller file of schema version {', '.join(map(str, READABLE_VERSIONS))}")
    problem_doc = doc.get("problem")
    if isinstance(problem_doc, dict):
        check_env_id(problem_doc.get("env_id", Problem.env_id), str(path), allow_env_ids)
    try:
        problem = Problem.from_dict(doc["problem"])
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"{path}: missing or corrupt problem: {e}") from None
    try:  # its env keywords within their ranges (physics_hz, render sizes, pushes...) before anything else
        problem.check()
    except ValueError as e:
        raise ValueError(f"{path}: {' '.join(str(e).split())}") from None
    check_body(path, doc.get("body"), problem)
    kind = doc.get("kind")
    _check_kind_of_optimizer(path, doc, kind)
    loader = _resolve_kind(path, doc, kind)
    if isinstance(loader, type) and issubclass(loader, JsonController):
        try:
            controller = loader.from_dict(doc["controller"])
        except (KeyError, TypeError, ValueError, IndexError, AttributeError, OverflowError) as e:
            raise ValueError(f"{path}: corrupt {kind} controller: {type(e).__name__}: {e}") from None
        check_body(path, None, problem, controller)
        return controller, problem
    try:
        return loader(path, doc), problem
    except ValueError:
        raise
    except Exception as e:  # a plugin's file loader that fails: one line
        raise ValueError(f"{path}: cannot load its {kind} controller: {type(e).__name__}: {e}") from None
