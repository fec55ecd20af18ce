"""The two optimiser shapes, their configs, and the checks the harness makes of a plugin.

* :class:`AskTellOptimizer` for black-box search over controllers. The harness owns the
  loop: it asks for a batch, evaluates it where the simulation runs (and charges the
  budget there), and tells the fitnesses back. The public :meth:`~AskTellOptimizer.ask` and
  :meth:`~AskTellOptimizer.tell` are the base class's: they check what goes in and out, keep
  the generation counter and the pending batch, and call the plugin's ``_ask`` and ``_tell``
  (evosax's pattern). The whole optimiser pickles, which is its checkpoint.
* :class:`Trainer` for methods that drive environments themselves (PPO). They get
  environments from the harness's :class:`TrainingContext`, which charges every
  environment step, and every evaluation, to the same budget.

Fitness is higher-better. Every optimiser is built as ``cls(config, problem, seed,
budget=budget)``; all its randomness must come from generators seeded by ``seed``.
Whatever a plugin returns is checked where it enters the harness, and a violation is a
:class:`PluginError`: one line naming the plugin, the method and what was expected.

The contract has a version, :data:`PLUGIN_CONTRACT`, that moves with the package's release
number (semantic versioning: while the package is 0.x, a contract change bumps the minor
version). A change deprecates before it removes: a plugin written to the previous contract
keeps working, with a :class:`PluginContractWarning` that names the change and the fix, for at
least one minor version (:data:`DEPRECATED_REMOVED_IN`). The changes and their migration are in
the CHANGELOG and on the docs' plugin page.
"""

from __future__ import annotations

import abc
import ast
import dataclasses
import inspect
import math
import textwrap
import warnings
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .bench_plan import BenchPlan
from .controllers import Controller, JsonController
from .problem import FITNESSES, Budget, EpisodeResult, Problem


PLUGIN_CONTRACT = 2
"""The plugin contract's version (package 0.2.0). 2: an ask/tell optimiser writes ``_ask`` and
``_tell`` (the base class's ``ask`` and ``tell`` check the batch and keep the generation count),
and the harness's own curve keys (:data:`RESERVED_STATISTICS`) are not a plugin's statistics.
1 (package 0.1.0 as first published): the plugin wrote ``ask`` and ``tell`` itself, and its
statistics could take any name."""
DEPRECATED_REMOVED_IN = "0.3.0"
"""The release from which contract 1's ways are refused instead of adapted with a warning."""


class PluginContractWarning(FutureWarning):
    """A plugin written to an earlier plugin contract: it still runs (adapted), until
    :data:`DEPRECATED_REMOVED_IN`; the message names the change and the fix. A ``FutureWarning``
    so that it is shown by default, in the CLI too."""


def contract_warning(owner: str, change: str, fix: str, stacklevel: int = 3) -> None:
    """Warn, once per place, that ``owner`` uses contract 1's ``change``, and how to move on
    (``stacklevel``: the frame to name, as in :func:`warnings.warn`, counted from the caller)."""
    warnings.warn(f"{owner}: {change} is plugin contract 1 (humanoid-crawl 0.1.0), deprecated in 0.2.0 and refused "
                  f"from {DEPRECATED_REMOVED_IN}; {fix}", PluginContractWarning, stacklevel=stacklevel)


class PluginError(Exception):
    """An optimiser plugin broke its contract, or raised: one line naming the plugin and the method."""


class BudgetSpent(RuntimeError):
    """Raised by a charged environment (or evaluation) that the budget cannot pay for."""


RESERVED_STATISTICS = ("generation", "sim_seconds", "wall_seconds", "best", "batch_best", "median", "diverged")
"""Curve-line keys the harness writes itself; a plugin's statistics may not use them."""


def check_statistics(owner: str, stats: Any) -> dict[str, float]:
    """A plugin's statistics as ``{name: float}``: names are non-empty strings, values finite real
    numbers (``None`` means none). A name of :data:`RESERVED_STATISTICS` (allowed by contract 1)
    is kept as ``plugin_<name>``, with a :class:`PluginContractWarning`."""
    if stats is None:
        return {}
    if not isinstance(stats, Mapping):
        raise PluginError(f"{owner} must return a dict of statistics (str -> float) or None; "
                          f"got {type(stats).__name__}")
    out: dict[str, float] = {}
    for key, value in stats.items():
        if not isinstance(key, str) or not key:
            raise PluginError(f"{owner}: a statistic's name must be a non-empty str; got {key!r}")
        if key in RESERVED_STATISTICS:
            contract_warning(owner, f"statistic {key!r}, a name the harness's curve now keeps for itself",
                             f"it is kept as 'plugin_{key}'; give it another name (reserved: "
                             f"{', '.join(RESERVED_STATISTICS)})")
            key = f"plugin_{key}"
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise PluginError(f"{owner}: statistic {key!r} must be a finite float; got {type(value).__name__} {value!r}")
        if not math.isfinite(float(value)):
            raise PluginError(f"{owner}: statistic {key!r} must be a finite float; got {value!r}")
        out[key] = float(value)
    return out


# -- configs ----------------------------------------------------------------------------------------

@dataclass
class OptimizerConfig:
    """Base of every optimiser's config dataclass; each field has a default and a docstring."""


def recorded_config(config: OptimizerConfig) -> dict[str, Any]:
    """A config's fields as ``run.json`` records them: every one, but for an option added after
    runs had been recorded, whose field says ``metadata={"unrecorded_when": VALUE}``: VALUE is
    what those runs ran with, and the field is left out while it holds it. Their ``run.json``
    still names exactly the runs they are (a campaign's command reuses them), and if the default
    ever changes, a run with the new default names the option and is not taken for an old one."""
    values = dataclasses.asdict(config)
    for f in dataclasses.fields(config):
        if "unrecorded_when" in f.metadata and values[f.name] == f.metadata["unrecorded_when"]:
            del values[f.name]
    return values


def config_from_dict(config_cls: type[OptimizerConfig], values: Mapping[str, Any] | None) -> OptimizerConfig:
    """Build a config dataclass, with a clear error naming unknown fields and the accepted ones."""
    values = dict(values or {})
    fields = {f.name for f in dataclasses.fields(config_cls)}
    unknown = sorted(set(values) - fields)
    if unknown:
        raise ValueError(f"unknown option(s) {unknown} for {config_cls.__name__}; accepted: {sorted(fields)}")
    types = {f.name: str(f.type) for f in dataclasses.fields(config_cls)}
    for key, value in values.items():
        if not _fits(types[key], value):
            raise ValueError(f"{config_cls.__name__}.{key} must be {types[key]}; got {value!r}")
    try:
        return config_cls(**values)
    except ValueError:
        raise
    except Exception as e:  # a config's own checks that fail on a value of the wrong kind (bounds=5)
        raise ValueError(f"{config_cls.__name__}({', '.join(f'{k}={v!r}' for k, v in values.items())}) "
                         f"failed: {type(e).__name__}: {e}") from None


_SIMPLE = {"int": (int,), "float": (int, float), "bool": (bool,), "str": (str,), "None": (type(None),)}


def _fits(annotation: str, value: Any) -> bool:
    """Whether ``value`` fits a simple annotation such as ``int``, ``float | None``; others pass."""
    parts = [a.strip() for a in annotation.split("|")]
    if not all(a in _SIMPLE for a in parts):
        return True
    if isinstance(value, bool) and "bool" not in parts:
        return False
    return any(isinstance(value, _SIMPLE[a]) for a in parts)


@dataclass(frozen=True)
class ConfigField:
    """One config field, as ``humanoid-crawl describe`` shows it."""

    name: str
    type: str
    default: str
    doc: str


def config_fields(config_cls: type[OptimizerConfig]) -> list[ConfigField]:
    """Every field of a config dataclass: name, type, default and its docstring (the string
    literal right below the field, as in Gymnasium's and this project's configs)."""
    docs: dict[str, str] = {}
    for klass in reversed(config_cls.__mro__):
        if klass is object or not dataclasses.is_dataclass(klass):
            continue
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        except (OSError, TypeError, SyntaxError):
            continue
        body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
        for node, after in zip(body, body[1:] + [None]):
            if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) \
                    and isinstance(after, ast.Expr) and isinstance(getattr(after, "value", None), ast.Constant) \
                    and isinstance(after.value.value, str):
                docs[node.target.id] = inspect.cleandoc(after.value.value)
    out = []
    for f in dataclasses.fields(config_cls):
        if f.default is not dataclasses.MISSING:
            default = repr(f.default)
        elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
            default = repr(f.default_factory())  # type: ignore[misc]
        else:
            default = "(required)"
        out.append(ConfigField(f.name, str(f.type) if not isinstance(f.type, type) else f.type.__name__,
                               default, docs.get(f.name, "")))
    return out


# -- the optimiser shapes ---------------------------------------------------------------------------

class Optimizer(ABC):
    """What both optimiser shapes share: a name, a one-line description, a config dataclass,
    named presets, and options for a tiny run. Higher fitness is better. All randomness must
    come from generators seeded by ``seed`` (never a global one): one seed, one result.

    The harness builds it as ``cls(config, problem, seed, budget=budget)``: ``budget`` is the
    run's :class:`~optimizers.common.contract.problem.Budget` (None when built by hand), for methods
    that plan by it; the harness, not the optimiser, enforces it."""

    name: ClassVar[str]
    """The registered name; set by the registry."""
    description: ClassVar[str]
    """One line for ``humanoid-crawl list``."""
    Config: ClassVar[type[OptimizerConfig]]
    PRESETS: ClassVar[dict[str, dict[str, Any]]] = {}
    """Named config overrides, chosen as ``name:preset`` (e.g. ``ga:annealed``)."""
    PRESET_FITNESS: ClassVar[dict[str, str]] = {}
    """Preset -> the ``Problem.fitness`` it is meant for; a problem with another is refused."""
    SMOKE_OPTIONS: ClassVar[dict[str, Any]] = {}
    """Config overrides that keep a run tiny: applied by the harness on the ``smoke`` budget,
    and used by the conformance test."""
    CONTROLLER_KINDS: ClassVar[tuple[str, ...]] = ()
    """The controller kinds this optimiser saves; a ``best.json`` that names this optimiser and
    another kind is refused. Empty: not declared (any kind)."""

    def __init__(self, config: OptimizerConfig, problem: Problem, seed: int, budget: Budget | None = None) -> None:
        self.config, self.problem, self.seed, self.budget = config, problem, seed, budget

    @classmethod
    def label(cls) -> str:
        return getattr(cls, "name", cls.__name__)

    @classmethod
    def run_info(cls, config: OptimizerConfig, problem: Problem, budget: Budget) -> Mapping[str, Any] | None:
        """What a run will do that its config alone does not say, worked out from the config,
        problem and budget before it starts (for example a schedule fitted to the budget): the
        harness writes it to ``run.json`` as ``run_info``. None (the default): nothing to add."""
        return None


def _batch_problem(owner: str, batch: Any) -> str | None:
    """Why ``batch`` is not a non-empty list of JSON controllers, or None."""
    if not isinstance(batch, (list, tuple)):
        return f"got {type(batch).__name__}"
    if not batch:
        return "got an empty list"
    for i, c in enumerate(batch):
        if not isinstance(c, JsonController):
            return f"item {i} is {type(c).__name__}"
    return None


class AskTellOptimizer(Optimizer):
    """Black-box search over controllers (evosax/pycma style). Write ``_ask`` and ``_tell``.

    The harness calls :meth:`ask`, evaluates every controller once, and calls :meth:`tell`
    with the fitnesses in the same order. The base class checks both, once, for every plugin:

    * ``_ask()`` must return a non-empty list of :class:`JsonController` (plain-data
      controllers the harness can save as ``best.json``); it is called once per generation:
      asking again before ``tell`` returns the same batch.
    * ``tell`` takes exactly the asked controllers, in order, and one finite fitness each;
      ``_tell`` may return statistics for the curve (a dict of finite floats, names not in
      :data:`RESERVED_STATISTICS`).
    * :attr:`generation` counts the generations told; a run ends when :attr:`done` (override
      it: ``False`` by default, the budget then ends the run) or when the next batch would
      overspend the budget.

    The object must pickle: its pickle is the run's checkpoint, and an unpickled copy must
    continue exactly as the original would.
    """

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Adapt a contract-1 plugin, which writes ``ask`` and ``tell`` and no ``_ask``/``_tell``:
        its methods become ``_ask``/``_tell`` under the base class's checks, with a warning. A class
        with both (its own ``ask`` over an inherited ``_ask``) is refused at registration."""
        super().__init_subclass__(**kwargs)
        own = cls.__dict__
        inherited = {name: any(name in k.__dict__ and not getattr(k.__dict__[name], "__isabstractmethod__", False)
                               for k in cls.__mro__[1:] if k is not AskTellOptimizer) for name in ("_ask", "_tell")}
        if not (("ask" in own or "tell" in own) and "_ask" not in own and "_tell" not in own
                and not any(inherited.values())):
            return
        for old, new in (("ask", "_ask"), ("tell", "_tell")):
            if old in own:
                setattr(cls, new, own[old])
                setattr(cls, old, getattr(AskTellOptimizer, old))
        abc.update_abstractmethods(cls)
        contract_warning(cls.__name__, "overriding ask() and tell()",
                         "rename them _ask() and _tell(): the base class's ask() and tell() call them, check the "
                         "batch and the fitnesses, and keep the generation count",
                         stacklevel=4)  # the class statement: __init_subclass__ is called from ABCMeta.__new__

    def __init__(self, config: OptimizerConfig, problem: Problem, seed: int, budget: Budget | None = None) -> None:
        super().__init__(config, problem, seed, budget)
        self.generation = 0
        """Generations told so far."""
        self._asked_batch: list[JsonController] | None = None

    @property
    def done(self) -> bool:
        """Whether the optimiser has finished (e.g. its ``generations`` are told)."""
        return False

    @abstractmethod
    def _ask(self) -> list[JsonController]:
        """The next batch of controllers to evaluate (one generation); never empty."""

    @abstractmethod
    def _tell(self, controllers: list[JsonController], fitness: list[float]) -> dict[str, float] | None:
        """Learn from the fitness of each controller of the last batch (finite floats, in
        order); return extra statistics for this generation's curve line, or None."""

    def ask(self) -> list[JsonController]:
        """The batch to evaluate next; the same batch until it is told."""
        pending = getattr(self, "_asked_batch", None)
        if pending is not None:
            return list(pending)
        if self.done:
            raise RuntimeError(f"{self.label()}.ask() after the run is done")
        batch = self._ask()
        problem = _batch_problem(self.label(), batch)
        if problem is not None:
            raise PluginError(f"{self.label()}._ask() must return a non-empty list of JsonController; {problem}")
        self._asked_batch = list(batch)
        return list(batch)

    def tell(self, controllers: Sequence[JsonController], fitness: Sequence[float]) -> dict[str, float]:
        """Report the fitness of each asked controller, in ask order; returns the checked statistics."""
        pending = getattr(self, "_asked_batch", None)
        if pending is None:
            raise ValueError(f"{self.label()}.tell() without a pending ask()")
        if len(controllers) != len(pending) or len(fitness) != len(pending):
            raise ValueError(f"{self.label()}.tell() needs the {len(pending)} asked controllers and one fitness "
                             f"each; got {len(controllers)} controllers and {len(fitness)} fitnesses")
        for i, (told, asked) in enumerate(zip(controllers, pending)):
            if told is not asked and (type(told) is not type(asked) or told.to_dict() != asked.to_dict()):
                raise ValueError(f"{self.label()}.tell(): controller {i} is not controller {i} asked; "
                                 f"tell them in ask order")
        values = []
        for i, f in enumerate(fitness):
            if isinstance(f, (bool, np.bool_)) or not isinstance(f, (int, float, np.integer, np.floating)) \
                    or not math.isfinite(float(f)):
                raise ValueError(f"{self.label()}.tell(): fitness {i} must be a finite float; got {f!r}")
            values.append(float(f))
        stats = check_statistics(f"{self.label()}._tell()", self._tell(list(pending), values))
        self._asked_batch = None
        self.generation = getattr(self, "generation", 0) + 1
        return stats


class TrainingContext(ABC):
    """What the harness gives a :class:`Trainer`: charged environments and evaluations, logging, checkpoints."""

    problem: Problem
    budget: Budget
    seed: int
    run_dir: Path

    @property
    @abstractmethod
    def sim_seconds_used(self) -> float: ...

    @property
    def sim_seconds_left(self) -> float:
        return self.budget.sim_seconds - self.sim_seconds_used

    @abstractmethod
    def make_vec_env(self, n_envs: int, reward: Mapping[str, float] | None = None) -> Any:
        """A stable-baselines3 VecEnv of ``n_envs`` environments of the problem, their reward's
        keywords set from ``reward`` (only :data:`~optimizers.common.contract.problem.REWARD_ENV_KWARGS`,
        e.g. ``{"energy_weight": 2e-4}``: the trainer's own surrogate; the fitness and
        :meth:`evaluate` stay the problem's) (with more than
        one, an equal share a core, the trainer's own process stepping one share when there are
        more environments than cores: :func:`optimizers.common.running.runner.vec_env_layout`; each
        bit-identical to SB3's ``SubprocVecEnv``: see :mod:`optimizers.common.trials.vec_env`), every step of which is charged to the budget; a step that would
        overspend it raises :class:`BudgetSpent`. Its ``episode_journals()`` and
        ``restore_episodes(journals)`` save and restore the environments mid-episode
        (:class:`optimizers.common.contract.charging.ChargedVecEnv`)."""

    @abstractmethod
    def evaluate(self, controller: Controller) -> EpisodeResult:
        """One evaluation of the problem by the harness's protocol (the mean over its K
        scenarios), charged to the budget like any other (``problem.evaluation_seconds``);
        :class:`BudgetSpent` if it does not fit."""

    @abstractmethod
    def log(self, result: EpisodeResult, **extra: float) -> None:
        """Add a point to the run's curve (fitness of the current policy now); ``extra`` are
        statistics (finite floats, names not in :data:`RESERVED_STATISTICS`)."""

    @abstractmethod
    def save_best(self, kind: str, manifest: Mapping[str, Any], result: EpisodeResult,
                  files: Mapping[str, bytes] | None = None) -> bool:
        """Offer a policy evaluated to ``result``; if it is the best so far (and its trial did
        not blow up), write its ``files`` (plain name -> bytes) into ``run_dir`` and
        ``best.json`` = ``{schema_version, kind, optimizer, problem, result, **manifest}``,
        loaded back by the loader registered for ``kind``
        (:func:`~optimizers.common.contract.controllers.register_controller_kind`), and return True.
        The files go into every later checkpoint, so a resumed run's best files always match
        its ``best.json``."""

    @abstractmethod
    def save_checkpoint(self, state: Any) -> None:
        """Save the trainer's whole state (any picklable object) together with the harness's
        counters, atomically; include ``vec.episode_journals()`` to resume the environments
        mid-episode. A killed run resumes from the last one saved."""

    @abstractmethod
    def load_checkpoint(self) -> Any | None:
        """The state of this run's last ``save_checkpoint``, or None on a fresh start."""


CHECKPOINT_FORMATS = ("pickle", "plain")
"""How a trainer's checkpoint is kept (:attr:`Trainer.CHECKPOINT_FORMAT`)."""
CHECKPOINT_FILES = {"pickle": "checkpoint.pkl", "plain": "checkpoint.npz"}
"""A run folder's checkpoint file by format: an ask/tell optimiser's is always ``checkpoint.pkl``."""


class Trainer(Optimizer):
    """A method that drives environments itself (PPO). Stops when ``ctx.sim_seconds_left`` is spent.

    To resume after a kill, it saves its state with ``ctx.save_checkpoint`` at points it can
    continue from (PPO: after every update), and starts from ``ctx.load_checkpoint()`` when
    that is not None; the harness restores the budget used, the curve and the best. A trainer
    that never saves starts again from the beginning.

    ``CHECKPOINT_FORMAT``: ``"pickle"`` (the default) keeps any picklable state in a signed
    ``checkpoint.pkl``; ``"plain"`` promises a state of plain data only (numbers, strings, bytes,
    numeric arrays, lists, tuples, dicts, :class:`~optimizers.common.storage.journal.EpisodeJournal`:
    :mod:`~optimizers.common.storage.plain_state`), kept in a signed ``checkpoint.npz`` that is
    read without unpickling, even with ``--trust-checkpoint``, so a checkpoint that came from
    another machine runs no code. A state that is not plain fails the run at its first
    checkpoint, in one line naming what is not."""

    CHECKPOINT_FORMAT: ClassVar[str] = "pickle"

    @abstractmethod
    def train(self, ctx: TrainingContext) -> None: ...

    def min_budget_seconds(self) -> float:
        """Simulated seconds the smallest useful run needs (``compare`` refuses a budget below
        it before any run starts). Default: one control step."""
        return 1.0 / self.problem.control_hz

    @classmethod
    def bench(cls) -> BenchPlan | None:
        """What ``humanoid-crawl bench`` times of this trainer: the settings it runs through the
        harness, the ratios it prints between them, and ``timed_phases``, a context manager inside
        which the trainer reports the wall seconds of its own phases (training, each update) to
        the bench's timer (:class:`~optimizers.common.contract.bench_plan.BenchPlan`). The bench calls it
        for every registered trainer when it starts, and never imports or patches a plugin.
        None (the default): the bench leaves the trainer out."""
        return None


def class_problems(cls: Any) -> list[str]:
    """What is wrong with ``cls`` as an optimiser plugin class (empty if nothing)."""
    if not (isinstance(cls, type) and issubclass(cls, (AskTellOptimizer, Trainer))):
        return [f"{cls!r} is neither an AskTellOptimizer nor a Trainer"]
    problems = []
    description = getattr(cls, "description", None)
    if not isinstance(description, str) or not description.strip():
        problems.append("has no `description` (a one-line str)")
    config = getattr(cls, "Config", None)
    if not (isinstance(config, type) and issubclass(config, OptimizerConfig) and dataclasses.is_dataclass(config)):
        problems.append("has no `Config` (a dataclass subclass of OptimizerConfig)")
    for attr in ("PRESETS", "SMOKE_OPTIONS", "PRESET_FITNESS"):
        if not isinstance(getattr(cls, attr, None), dict):
            problems.append(f"`{attr}` must be a dict")
    kinds = getattr(cls, "CONTROLLER_KINDS", ())
    if not (isinstance(kinds, tuple) and all(isinstance(k, str) for k in kinds)):
        problems.append("`CONTROLLER_KINDS` must be a tuple of kind names")
    presets = getattr(cls, "PRESETS", {})
    if isinstance(presets, dict) and not all(isinstance(v, dict) for v in presets.values()):
        problems.append("every preset in `PRESETS` must be a dict of config overrides")
    fitness = getattr(cls, "PRESET_FITNESS", {})
    if isinstance(fitness, dict) and isinstance(presets, dict):
        bad = {k: v for k, v in fitness.items() if k not in presets or v not in FITNESSES}
        if bad:
            problems.append(f"`PRESET_FITNESS` must map presets to one of {FITNESSES}; got {bad}")
    if issubclass(cls, AskTellOptimizer) and (cls.ask is not AskTellOptimizer.ask or cls.tell is not AskTellOptimizer.tell):
        problems.append("overrides ask()/tell(): write _ask()/_tell() instead (the base class's ask and tell "
                        "check the batch and keep the generation count)")
    return problems
