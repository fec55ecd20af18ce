"""A plain checkpoint (storage.plain_state): what a plain trainer's state may hold comes back
exactly, anything else is refused when written, and reading one runs no code, even with
--trust-checkpoint."""

from __future__ import annotations

import io
import math
import pickle
import re
import struct
import zipfile

import numpy as np
import pytest

from custom_optimizer import RandomSearch, SineGait  # examples/ is on sys.path (conftest.py)
from optimizers import Budget, RunFailed, registry, run
from optimizers.common import Trainer
from optimizers.common.running import runner as harness
from optimizers.common.storage import plain_state
from optimizers.common.contract.problem import EpisodeResult
from optimizers.common.storage.journal import EpisodeJournal

TYPES = {"EpisodeJournal": EpisodeJournal, "EpisodeResult": EpisodeResult}


def _state() -> dict:
    rng = np.random.default_rng(3)
    return {
        "numbers": [0, -1, 2**130, 1.5, float("inf"), -math.inf, True, None, "text"],
        "bytes": b"\x00\x80PK\x03\x04",
        "arrays": {"f32": rng.standard_normal((3, 4)).astype(np.float32), "u1": np.arange(5, dtype=np.uint8),
                   "bool": np.array([True, False]), "fortran": np.asfortranarray(np.ones((2, 3))),
                   "empty": np.zeros((0, 7))},
        "scalars": [np.float32(0.1), np.int64(-7), np.bool_(True), np.float64(2.5)],
        "tuple": (1, (2, "x")),
        "int keys": {0: "a", 1: {"$": "not a tag"}},
        "journal": EpisodeJournal(rng.bit_generator.state, {"seed": 4, "options": None},
                                  [np.full(20, 0.25, np.float32), np.zeros(20, np.float32)]),
        "result": EpisodeResult(0.001, 2.0, 1000.0, 0.001, 20.0),
    }


def _equal(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    if isinstance(a, np.generic):
        return type(a) is type(b) and a == b
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return list(a) == list(b) and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b))
    if isinstance(a, (EpisodeJournal, EpisodeResult)):
        return all(_equal(getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__)
    return a == b


def test_a_state_comes_back_exactly_types_and_order_included():
    state = _state()
    state["nan"] = float("nan")
    data = plain_state.encode(state, TYPES)
    assert plain_state.is_plain(data) and not plain_state.is_plain(pickle.dumps(state))
    back = plain_state.decode(data, "test", TYPES)
    assert _equal(state, back)
    assert plain_state.encode(back, TYPES) == data  # and encodes to the same bytes again


@pytest.mark.parametrize("value, where", [
    (object(), "the state['x'] is a builtins.object"),
    (np.array([object()], dtype=object), "the state['x'] is an array of object"),
    ({"ok": [1, lambda: 0]}, "the state['x']['ok'][1] is a"),
    (np.array(["a"]), "the state['x'] is an array of <U1"),
])
def test_what_is_not_plain_is_refused_when_written_naming_where(value, where):
    with pytest.raises(plain_state.NotPlain, match="^" + re.escape(where)):
        plain_state.encode({"x": value})


def test_a_dataclass_not_named_is_refused_when_written_and_when_read():
    result = {"r": EpisodeResult(0.0, 0.0, 0.0, 0.0, 0.0)}
    with pytest.raises(plain_state.NotPlain, match=r"the state\['r'\] is a .*EpisodeResult, a dataclass not among"):
        plain_state.encode(result, {"EpisodeJournal": EpisodeJournal})
    data = plain_state.encode(result, TYPES)
    with pytest.raises(plain_state.PlainStateError, match="holds a 'EpisodeResult', not one of"):
        plain_state.decode(data, "test", {"EpisodeJournal": EpisodeJournal})


def test_a_subclass_of_ndarray_is_refused_rather_than_losing_what_it_adds():
    with pytest.raises(plain_state.NotPlain, match="is a numpy.ma.*MaskedArray, not a plain ndarray"):
        plain_state.encode({"m": np.ma.masked_array([1.0, 2.0], mask=[True, False])})


def _archive(entries: dict[str, bytes], compress: int = zipfile.ZIP_STORED) -> bytes:
    stream = io.BytesIO()
    with zipfile.ZipFile(stream, "w", compress) as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return stream.getvalue()


def _npy(array: np.ndarray) -> bytes:
    stream = io.BytesIO()
    np.save(stream, array)
    return stream.getvalue()


def test_a_foreign_or_broken_archive_is_one_line_and_allocates_nothing():
    header = np.frombuffer(b'{"format": "humanoid-crawl plain state 1", "state": {"$": "array", "i": 0}}', np.uint8)
    stream = io.BytesIO()  # an array that declares 80 GB and holds 8 bytes
    np.lib.format.write_array_header_1_0(stream, {"descr": "<f8", "fortran_order": False, "shape": (10**10,)})
    huge = stream.getvalue() + bytes(8)
    cases = {
        b"\x80\x04junk": "not a zip archive",
        _archive({"state.npy": _npy(header)}): "names an array 0 it does not hold",
        _archive({"state.npy": _npy(header), "a0.npy": huge}): "declares more bytes than it holds",
        _archive({"state.npy": _npy(header), "a0.npy": _npy(np.zeros(3))}, zipfile.ZIP_DEFLATED):
            "not an uncompressed .npy array",
        _archive({"state.npy": _npy(np.frombuffer(b'{"format": "other"}', np.uint8))}): "of format 'other'",
        _archive({"state.npy": _npy(header), "a0.npy": _npy(np.zeros(3)), "a1.npy": _npy(np.zeros(1))}):
            "holds arrays its state does not name",
    }
    for data, match in cases.items():
        with pytest.raises(plain_state.PlainStateError, match=match) as e:
            plain_state.decode(data, "checkpoint x", TYPES)
        assert "\n" not in str(e.value)


class _Payload:
    """Unpickling this writes a file: what a hostile checkpoint would do."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def test_a_plain_checkpoint_is_never_unpickled_even_trusted(tmp_path):
    """A trusted checkpoint.npz holding a pickle (one that would run code) is refused in one
    line, and nothing of it ran; the same file as a pickle trainer's checkpoint would have run."""
    marker = tmp_path / "ran"
    path = tmp_path / "checkpoint.npz"
    path.write_bytes(pickle.dumps({"version": harness.CHECKPOINT_VERSION, "x": _Payload(marker)}))
    with pytest.raises(harness.RunRefused, match="not a plain state .*; delete it to restart the run") as e:
        harness._load_checkpoint(path, trust=True, plain=True)
    assert "\n" not in str(e.value) and not marker.exists()
    harness._load_checkpoint(path, trust=True)["x"].close()  # the pickle path: the file runs its code
    assert marker.exists()


def test_a_plain_checkpoint_round_trips_through_the_harness_signed(tmp_path):
    path = tmp_path / "checkpoint.npz"
    state = {"run": "r", "optimizer_class": "c", "trainer": _state(), "curve": [{"sim_seconds": 1.0}],
             "best_result": EpisodeResult(0.5, 1.0, 2.0, 0.5, 20.0), "best_doc": None, "best_files": {"a.pt": b"x"},
             "sim_seconds_used": 1.0, "wall_seconds": 2.0, "evaluations": 1}
    harness._save_checkpoint(path, state, plain=True)
    back = harness._load_checkpoint(path, plain=True)
    assert back.pop("version") == harness.CHECKPOINT_VERSION and _equal(state, back)
    foreign = path.read_bytes()
    path.write_bytes(foreign[:20] + bytes([foreign[20] ^ 1]) + foreign[21:])  # the signature broken
    with pytest.raises(harness.RunRefused, match=r"signed with another key .*\(it is plain data, but of a run this "
                                                 r"key did not make\)"):
        harness._load_checkpoint(path, plain=True)


class _PlainCounter(Trainer):
    """A plain trainer: one evaluation, then one checkpoint of :attr:`STATE`."""

    description = "One evaluation and a plain checkpoint (for tests)."
    CHECKPOINT_FORMAT = "plain"
    Config = RandomSearch.Config
    STATE: dict = {"steps": np.int64(1)}

    def train(self, ctx):
        ctx.log(ctx.evaluate(SineGait(np.full(20, 0.3), np.zeros(20))))
        ctx.save_checkpoint(self.STATE)


class _PlainButNot(_PlainCounter):
    """Promises a plain state and saves an object: what a plugin author may get wrong."""

    STATE = {"steps": 1, "model": object()}


def test_a_plain_trainer_saving_an_object_fails_its_run_in_one_line_naming_it(tmp_path, tiny_problem):
    with registry.registered("plain_but_not", _PlainButNot):
        with pytest.raises(RunFailed, match=r"the state\['trainer'\]\['model'\] is a builtins.object, not plain "
                                            r"data") as e:
            run("plain_but_not", tiny_problem, Budget(8.0), seed=0, run_dir=tmp_path / "run", evaluator="serial")
    assert "\n" not in str(e.value) and not (tmp_path / "run" / "checkpoint.npz").exists()


def test_an_array_named_twice_is_refused_rather_than_copied_again():
    """A tree naming one byte blob many times would decode to many copies of it (found on review)."""
    data = plain_state.encode({"b": b"x" * 1000})
    header = np.frombuffer(b'{"format": "humanoid-crawl plain state 1", "state": [{"$": "bytes", "i": 0}, '
                           b'{"$": "bytes", "i": 0}]}', np.uint8)
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        blob = z.read("a0.npy")
    with pytest.raises(plain_state.PlainStateError, match="names its array 0 twice"):
        plain_state.decode(_archive({"state.npy": _npy(header), "a0.npy": blob}), "checkpoint x")


def _central_records(data: bytes) -> dict[str, int]:
    """Where each entry's central directory record starts in ``data``, by name."""
    out, at = {}, zipfile.ZipFile(io.BytesIO(data)).start_dir
    while data[at:at + 4] == b"PK\x01\x02":
        name_len, extra_len, comment_len = struct.unpack("<3H", data[at + 28:at + 34])
        out[data[at + 46:at + 46 + name_len].decode()] = at
        at += 46 + name_len + extra_len + comment_len
    return out


def test_entries_that_overlap_or_claim_more_than_they_hold_are_refused_before_reading():
    """Stored zip entries may share bytes (each then "quotes" the next), or an entry may claim
    more bytes than it stores: neither may make the reader allocate more than the file holds."""
    data = plain_state.encode({"a": np.zeros(64), "b": np.zeros(64)})
    records = _central_records(data)
    a0 = zipfile.ZipFile(io.BytesIO(data)).getinfo("a0.npy").header_offset
    shared = bytearray(data)  # a1.npy's record pointing at a0.npy's bytes
    shared[records["a1.npy"] + 42:records["a1.npy"] + 46] = struct.pack("<I", a0)
    claims = bytearray(data)  # a1.npy's uncompressed size a gigabyte, its stored bytes as they were
    claims[records["a1.npy"] + 24:records["a1.npy"] + 28] = struct.pack("<I", 2**30)
    for broken, match in ((shared, "its entries overlap"), (claims, "not an uncompressed .npy array")):
        with pytest.raises(plain_state.PlainStateError, match=match) as e:
            plain_state.decode(bytes(broken), "checkpoint x")
        assert "\n" not in str(e.value)


def test_a_checkpoints_best_files_are_named_as_save_bests_must_be(tmp_path, tiny_problem):
    """On resume a trainer's best files are written back from its checkpoint: a checkpoint (one
    trusted from another machine, say) naming a path outside the run folder is refused in one
    line, and nothing is written there (found on review)."""
    run_dir, outside = tmp_path / "run", tmp_path / "outside.txt"
    with registry.registered("plain_counter", _PlainCounter):
        assert run("plain_counter", tiny_problem, Budget(8.0), seed=0, run_dir=run_dir,
                   evaluator="serial").status == "done"
        (run_dir / "result.json").unlink()  # as if killed after its checkpoint: the next run resumes
        state = harness._load_checkpoint(run_dir / "checkpoint.npz", plain=True)
        assert state["trainer"] == {"steps": np.int64(1)} and type(state["trainer"]["steps"]) is np.int64
        for name in (str(outside), "../outside.txt", "run.json"):
            harness._save_checkpoint(run_dir / "checkpoint.npz", {**{k: v for k, v in state.items() if k != "version"},
                                                                  "best_files": {name: b"pwned"}}, plain=True)
            with pytest.raises(harness.RunRefused, match="a best file needs a plain file name") as e:
                run("plain_counter", tiny_problem, Budget(8.0), seed=0, run_dir=run_dir, evaluator="serial",
                    trust_checkpoint=True)
            assert "\n" not in str(e.value) and not outside.exists()
            assert (run_dir / "run.json").read_text().startswith("{")
