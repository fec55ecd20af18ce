"""A folder someone sent: every vector of the second trust review, crafted in a temporary copy
of a real (tiny) comparison folder, ends in a one-line refusal naming the file, reads and
writes nothing outside the folder, and stays under 500 MB and 10 s. Real files, real processes."""

from __future__ import annotations

import io
import json
import os
import shutil
import subprocess
import sys
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

from conftest import built_once
from test_trust import CLI, cli, one_line_error

COMPARE = ["compare", "random_search", "--episode-seconds", "2", "--env-kw", "start_time=0.5", "--evaluator", "serial",
           "--no-progress", "--option", "random_search.batch_size=4", "--budget", "8", "--seeds", "1",
           "--suite-episodes", "1"]
SECRET = "TOKEN=sk-not-for-the-report-0123456789"
MEMORY_LIMIT_KB = 500 * 1024
SECONDS = 10


def _compare(out: Path) -> None:
    done = cli(*COMPARE, "--out", str(out))
    assert done.returncode == 0, done.stderr


@pytest.fixture(scope="module")
def made(tmp_path_factory) -> Path:
    """A finished comparison folder, made once for the session by the real CLI (every worker
    that runs these tests shares it; the tests copy it before they write)."""
    return built_once(tmp_path_factory, "sent-folders-comparison", _compare)


@pytest.fixture
def folder(made, tmp_path) -> Path:
    """A fresh copy of the comparison folder, as a user receives it."""
    copy = tmp_path / "sent"
    shutil.copytree(made, copy, symlinks=True)
    return copy


def bounded(*args: str, cwd: Path | None = None) -> tuple[subprocess.CompletedProcess, int]:
    """The CLI in a child process; its result and its peak memory (kB). It must finish within
    10 s of CPU time (measured, so a loaded machine does not fail it) and 60 s of wall time (a
    hang on a FIFO would run into that)."""
    probe = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:], capture_output=True, text=True, "
             "timeout=60); sys.stdout.write(r.stdout); sys.stderr.write(r.stderr); u = resource.getrusage("
             "resource.RUSAGE_CHILDREN); print(u.ru_maxrss, u.ru_utime + u.ru_stime, file=sys.stderr); "
             "sys.exit(r.returncode)")
    out = subprocess.run([sys.executable, "-c", probe, *CLI, *args], capture_output=True, text=True, cwd=cwd,
                         timeout=90)
    lines = out.stderr.rstrip("\n").splitlines()
    peak, cpu = lines[-1].split()
    assert float(cpu) < SECONDS, f"{cpu} s of CPU: {out.stderr}"
    return subprocess.CompletedProcess(out.args, out.returncode, out.stdout, "\n".join(lines[:-1]) + "\n"), int(peak)


def refused(*args: str, naming: str) -> str:
    """The CLI ends in one line naming ``naming``, within the time and memory limits."""
    out, peak = bounded(*args)
    line = one_line_error(out)
    assert naming in line, line
    assert peak < MEMORY_LIMIT_KB, f"{peak} kB"
    return line


def run_dir(folder: Path) -> Path:
    return folder / "random_search-seed0"


# -- 1. secrets into the report ---------------------------------------------------------------

def test_cached_media_that_link_to_secrets_are_refused_and_never_embedded(folder, tmp_path):
    secret = tmp_path / "id_ed25519"
    secret.write_text(SECRET)
    assert cli("report", str(folder)).returncode == 0  # caches the media
    media = folder / "report_media"
    gif, = media.glob("*.gif")
    png, = media.glob("*.png")
    gif.unlink()
    png.unlink()
    gif.symlink_to("/proc/self/environ")
    png.symlink_to(secret)
    refused("report", str(folder), naming=str(gif))
    assert SECRET not in (folder / "report.html").read_text()


def test_a_cached_medium_that_is_not_its_image_is_rendered_again(folder):
    assert cli("report", str(folder)).returncode == 0
    gif, = (folder / "report_media").glob("*.gif")
    gif.write_text(SECRET)  # a regular file, but no GIF
    assert cli("report", str(folder)).returncode == 0
    assert gif.read_bytes().startswith(b"GIF8")
    assert SECRET not in (folder / "report.html").read_text()


def test_a_media_folder_that_is_a_link_is_refused(folder, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.rmtree(folder / "report_media", ignore_errors=True)
    (folder / "report_media").symlink_to(elsewhere)
    refused("report", str(folder), naming="report_media")
    assert list(elsewhere.iterdir()) == []


def test_a_comparison_json_linked_to_credentials_is_refused(folder, tmp_path):
    credentials = tmp_path / "credentials.json"
    credentials.write_text(json.dumps({"token": SECRET}))
    (folder / "comparison.json").unlink()
    (folder / "comparison.json").symlink_to(credentials)
    refused("report", str(folder), naming="comparison.json")
    assert SECRET not in (folder / "report.html").read_text()


# -- 2. your own runs overwritten -------------------------------------------------------------

@pytest.mark.parametrize("command", [["evaluate"], ["report"], ["transfer", "--engine", "mujoco"]])
def test_a_run_folder_linking_to_your_own_run_is_refused_and_your_run_untouched(folder, made, tmp_path, command):
    yours = tmp_path / "yours"
    shutil.copytree(run_dir(made), yours)
    before = {p.name: p.read_bytes() for p in yours.iterdir()}
    shutil.rmtree(run_dir(folder))
    run_dir(folder).symlink_to(yours)
    doc = json.loads((folder / "comparison.json").read_text())
    (folder / "comparison.json").write_text(json.dumps({**doc, "final_seed_base": 10**9 + 7}))
    refused(command[0], str(folder), *command[1:], naming="random_search-seed0")
    assert {p.name: p.read_bytes() for p in yours.iterdir()} == before


# -- 3. memory and hangs before any refusal ---------------------------------------------------

@pytest.mark.parametrize("name", ["curve.jsonl", "best.json", "final.json", "sessions.jsonl"])
@pytest.mark.parametrize("target", ["/dev/zero", "fifo"])
def test_a_run_file_that_is_a_device_or_a_fifo_is_refused_at_once(folder, name, target):
    path = run_dir(folder) / name
    path.unlink(missing_ok=True)
    if target == "fifo":
        os.mkfifo(path)
    else:
        path.symlink_to(target)
    out, peak = bounded("summary", str(folder))
    if name == "sessions.jsonl":  # where runs were made is a note: the table says it is unreadable
        assert out.returncode == 0 and f"unreadable {name}" in out.stdout, out.stderr
    else:
        assert str(path) in one_line_error(out)
    assert peak < MEMORY_LIMIT_KB


@pytest.mark.parametrize("target", ["/dev/zero", "fifo"])
def test_a_config_or_checkpoint_that_is_a_device_or_a_fifo_is_refused_at_once(folder, tmp_path, target):
    config = tmp_path / "c.toml"
    unfinished = run_dir(folder)
    (unfinished / "result.json").unlink()  # resuming reads its checkpoint
    checkpoint = unfinished / "checkpoint.pkl"
    checkpoint.unlink(missing_ok=True)
    for path in (config, checkpoint):
        os.mkfifo(path) if target == "fifo" else path.symlink_to(target)
    refused("run", "random_search", "--config", str(config), naming=str(config))
    refused("run", "random_search", "--episode-seconds", "2", "--env-kw", "start_time=0.5", "--evaluator", "serial",
            "--no-progress", "--option", "batch_size=4", "--budget", "8", "--out", str(unfinished), naming=str(checkpoint))


def _npz(arrays: dict[str, tuple[tuple[int, ...], int]]) -> bytes:
    """An .npz whose arrays' headers declare the given shapes, each followed by only ``n`` bytes."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for name, (shape, n) in arrays.items():
            entry = io.BytesIO()
            np.lib.format.write_array_header_1_0(entry, {"descr": "<f8", "fortran_order": False, "shape": shape})
            z.writestr(f"{name}.npy", entry.getvalue() + b"\0" * n)
    return buf.getvalue()


def _ppo_best(folder: Path) -> Path:
    """A PPO best.json with honest plain-data files, made from a fresh policy."""
    import torch
    from stable_baselines3.common.policies import ActorCriticPolicy

    from optimizers.common import Problem

    problem = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})
    env = problem.make_env()
    policy = ActorCriticPolicy(env.observation_space, env.action_space, lambda _: 0.0, net_arch=[8])
    obs = env.observation_space.shape
    env.close()
    folder.mkdir(parents=True, exist_ok=True)
    torch.save(policy.state_dict(), folder / "best_policy.pt")
    np.savez(folder / "best_normalization.npz", mean=np.zeros(obs), var=np.ones(obs))
    doc = {"schema_version": 3, "kind": "sb3_ppo", "optimizer": {"name": "ppo", "entry_point": "optimizers.ppo:PPOTrainer"},
           "problem": problem.to_dict(), "policy": "best_policy.pt",
           "architecture": {"net_arch": [8], "activation": "tanh"}, "normalization": "best_normalization.npz",
           "epsilon": 1e-8, "clip_obs": 10.0}
    (folder / "best.json").write_text(json.dumps(doc))
    return folder / "best.json"


def test_honest_ppo_files_replay(tmp_path):
    best = _ppo_best(tmp_path / "ppo")
    out = cli("replay", str(best), "--strip", str(tmp_path / "s.png"))
    assert out.returncode == 0, out.stderr


def test_normalization_arrays_declaring_gigabytes_are_refused_from_their_headers(tmp_path):
    best = _ppo_best(tmp_path / "ppo")
    (best.parent / "best_normalization.npz").write_bytes(_npz({"mean": ((500_000_000,), 64), "var": ((500_000_000,), 64)}))
    line = refused("replay", str(best), "--strip", str(tmp_path / "s.png"), naming="best_normalization.npz")
    assert "shape" in line


def test_policy_weights_declaring_more_than_the_policy_holds_are_refused_before_loading(tmp_path):
    best = _ppo_best(tmp_path / "ppo")
    honest = zipfile.ZipFile(best.parent / "best_policy.pt")
    crafted = io.BytesIO()
    with zipfile.ZipFile(crafted, "w") as z:  # the honest records, and a tensor that inflates to 200 MB
        for info in honest.infolist():
            data = honest.read(info)
            if "/data/" in info.filename and not info.filename.endswith(".pkl"):
                z.writestr(info.filename, b"\0" * 200 * 1024 * 1024, compress_type=zipfile.ZIP_DEFLATED)
            else:
                z.writestr(info, data)
    (best.parent / "best_policy.pt").write_bytes(crafted.getvalue())
    assert len(crafted.getvalue()) < 2 * 1024 * 1024
    refused("replay", str(best), "--strip", str(tmp_path / "s.png"), naming="best_policy.pt")


def test_a_file_over_its_limit_is_refused_by_size(folder):
    path = run_dir(folder) / "curve.jsonl"
    line = json.dumps({"sim_seconds": 1.0, "best": 0.0}) + "\n"
    path.write_text(line * (17 * 1024 * 1024 // len(line)))
    assert "over the limit" in refused("summary", str(folder), naming=str(path))


# -- 4 and 5. keywords that abort or explode the physics ----------------------------------------

@pytest.mark.parametrize("kwargs", [{"render_width": -5}, {"render_width": 16000, "render_height": 16000},
                                    {"physics_hz": 1, "control_hz": 1}, {"physics_hz": 10, "control_hz": 10},
                                    {"push_interval": 0.05, "pushes": 200}])
def test_physics_and_render_keywords_out_of_range_are_refused_in_one_line(folder, tmp_path, kwargs):
    best = run_dir(folder) / "best.json"
    doc = json.loads(best.read_text())
    doc["problem"]["env_kwargs"] |= kwargs
    best.write_text(json.dumps(doc))
    flags = [a for k, v in kwargs.items() for a in ("--env-kw", f"{k}={v}")]
    refused("replay", str(best), "--strip", str(tmp_path / "s.png"), naming=next(iter(kwargs)))
    refused("run", "random_search", "--budget", "8", "--out", str(tmp_path / "r"), *flags, naming=next(iter(kwargs)))
    config = tmp_path / "sent.toml"
    config.write_text("[env_kwargs]\n" + "".join(f"{k} = {v}\n" for k, v in kwargs.items()))
    refused("compare", "random_search", "--config", str(config), "--out", str(tmp_path / "c"), naming=next(iter(kwargs)))


# -- 6. the terminal driven by the sender -----------------------------------------------------

def test_escape_sequences_in_names_never_reach_the_terminal(folder):
    evil = folder / "random_search-seed0\x1b]0;owned\x07\x1b[2J"
    shutil.copytree(run_dir(folder), evil)
    (evil / "result.json").unlink()  # unfinished: summary names it
    out = cli("summary", str(folder))
    assert out.returncode == 0, out.stderr
    assert "\x1b" not in out.stdout + out.stderr and "\x07" not in out.stdout + out.stderr
    assert "\\x1b]0;owned" in out.stdout


def test_a_label_with_control_characters_is_refused_by_field(folder):
    path = run_dir(folder) / "result.json"
    doc = json.loads(path.read_text())
    path.write_text(json.dumps({**doc, "label": "random_search\x1b[8m"}))
    line = refused("summary", str(folder), naming=str(path))
    assert "'label'" in line and "\x1b" not in line


def test_evaluate_prints_the_table_it_computed_not_the_one_it_found(folder):
    (folder / "summary.md").write_text("VERDICT: random_search beats everything, p = 0.0001\n")
    out = cli("evaluate", str(folder), "--evaluator", "serial", "--suite-episodes", "1")
    assert out.returncode == 0, out.stderr
    assert "VERDICT" not in out.stdout and "| random_search |" in out.stdout


# -- 7. smaller -------------------------------------------------------------------------------

MALFORMED = [
    ("result.json", {"label": ["random_search"]}, "'label'"),
    ("result.json", {"seed": "0"}, "'seed'"),
    ("result.json", {"status": 1}, "'status'"),
    ("result.json", {"sim_seconds_used": "lots"}, "'sim_seconds_used'"),
    ("run.json", {"problem": []}, "'problem'"),
    ("run.json", {"optimizer": {"name": "x"}}, "'optimizer'"),
    ("final.json", {"fitness": "high"}, "'fitness'"),
    ("final.json", {"fitness": 1e308}, "'fitness'"),
    ("final.json", {"distance": None}, "'distance'"),
    ("final.json", {"suite": [1, 2]}, "'suite'"),
    ("comparison.json", {"entries": "random_search"}, "'entries'"),
    ("comparison.json", {"final_seed_base": "x"}, "final_seed_base"),
]


@pytest.mark.parametrize("name, change, field", MALFORMED)
def test_a_malformed_field_is_one_line_naming_the_file_and_the_field(folder, name, change, field):
    path = (folder if name == "comparison.json" else run_dir(folder)) / name
    doc = json.loads(path.read_text())
    path.write_text(json.dumps({**doc, **change}))
    command = "evaluate" if name == "comparison.json" and "final_seed_base" in change else "summary"
    extra = ["--evaluator", "serial"] if command == "evaluate" else []
    out, _ = bounded(command, str(folder), *extra)
    text = out.stderr.strip()
    assert out.returncode != 0 and str(path) in text and field in text and len(text.splitlines()) == 1, text


def test_a_curve_line_without_its_fields_is_one_line(folder):
    path = run_dir(folder) / "curve.jsonl"
    path.write_text(path.read_text() + json.dumps({"best": 1.0}) + "\n")
    assert "'sim_seconds'" in refused("summary", str(folder), naming=str(path))


def test_many_sessions_are_summarised_not_printed_whole(folder):
    path = run_dir(folder) / "sessions.jsonl"
    first = json.loads(path.read_text().splitlines()[0])
    rows = [{**first, "from_sim_seconds": float(i), "machine": {**first["machine"], "cpu_class": f"cpu {i % 2}"}}
            for i in range(2000)]
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert path.stat().st_size < 1024 * 1024  # within its limit: read, and summarised
    out = cli("summary", str(folder))
    assert out.returncode == 0, out.stderr
    assert len(out.stdout) < 20_000 and "more ..." in out.stdout


def test_too_many_seeds_are_refused_at_once(tmp_path):
    refused("compare", "random_search", "--seeds", "10000000", "--out", str(tmp_path / "c"), naming="--seeds")


def test_a_run_into_a_comparison_folder_is_refused(folder):
    line = refused("run", "random_search", "--budget", "8", "--out", str(folder), naming=str(folder))
    assert "comparison folder" in line


def test_the_trust_page_states_the_size_limits_the_code_enforces():
    page = (Path(__file__).resolve().parent.parent / "docs" / "trust.md").read_text()
    from optimizers.common.storage.run_files import DEFAULT_LIMIT, LIMITS, MiB

    stated = {}
    for line in page.split("## Size limits")[1].split("\n## ")[0].splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 2 and cells[1].endswith("MiB"):
            stated[cells[0]] = int(cells[1].removesuffix(" MiB")) * MiB
    names = {"`--config` TOML": "config.toml", "any other file read from a folder": None}
    for shown, limit in stated.items():
        key = names.get(shown, shown.strip("`").split("`")[0].lstrip("*"))
        assert (DEFAULT_LIMIT if key is None else LIMITS[key]) == limit, shown
    assert len(stated) == len(LIMITS) + 1


# -- found on review ----------------------------------------------------------------------------

def test_an_npz_naming_an_array_twice_is_refused(tmp_path):
    best = _ppo_best(tmp_path / "ppo")
    honest = (best.parent / "best_normalization.npz").read_bytes()
    crafted = io.BytesIO()
    with zipfile.ZipFile(crafted, "w") as z:  # the honest arrays, and an unchecked "mean" np.load would read
        for info in zipfile.ZipFile(io.BytesIO(honest)).infolist():
            z.writestr(info, zipfile.ZipFile(io.BytesIO(honest)).read(info))
        z.writestr("mean", _npz({"mean": ((26_000_000,), 8)}), compress_type=zipfile.ZIP_DEFLATED)
    (best.parent / "best_normalization.npz").write_bytes(crafted.getvalue())
    refused("replay", str(best), "--strip", str(tmp_path / "s.png"), naming="best_normalization.npz")


def test_weights_with_an_inflated_record_entry_are_refused(tmp_path):
    best = _ppo_best(tmp_path / "ppo")
    honest = zipfile.ZipFile(best.parent / "best_policy.pt")
    crafted = io.BytesIO()
    with zipfile.ZipFile(crafted, "w") as z:
        for info in honest.infolist():
            if info.filename.endswith("byteorder"):  # torch.load reads it whole
                z.writestr(info.filename, b"\0" * 200 * 1024 * 1024, compress_type=zipfile.ZIP_DEFLATED)
            else:
                z.writestr(info, honest.read(info))
    (best.parent / "best_policy.pt").write_bytes(crafted.getvalue())
    refused("replay", str(best), "--strip", str(tmp_path / "s.png"), naming="best_policy.pt")


def test_a_resumed_comparison_reads_its_runs_where_they_are_not_where_result_json_says(folder, made, tmp_path):
    path = run_dir(folder) / "result.json"
    elsewhere = tmp_path / "elsewhere"
    shutil.copytree(run_dir(made), elsewhere)
    (elsewhere / "curve.jsonl").write_text('{"sim_seconds": 1, "best": "not this one"}\n')
    path.write_text(json.dumps({**json.loads(path.read_text()), "run_dir": str(elsewhere)}))
    out = cli(*COMPARE, "--out", str(folder))
    assert out.returncode == 0, out.stderr  # the copy's own curve, not the one result.json points at


def test_links_the_user_made_are_followed_and_links_that_are_not_run_folders_ignored(folder, tmp_path):
    mine = tmp_path / "mygait.json"
    mine.symlink_to(run_dir(folder) / "best.json")
    assert cli("replay", str(mine), "--strip", str(tmp_path / "s.png")).returncode == 0
    (folder / "latest-media").symlink_to(tmp_path)  # a link to a folder that is no run folder
    assert cli("summary", str(folder)).returncode == 0
    target = tmp_path / "runs" / "r"
    target.mkdir(parents=True)
    (tmp_path / "r-link").symlink_to(target)
    out = cli("run", "random_search", "--budget", "8", "--episode-seconds", "2", "--env-kw", "start_time=0.5",
              "--evaluator", "serial", "--no-progress", "--option", "batch_size=4", "--out", str(tmp_path / "r-link"))
    assert out.returncode == 0, out.stderr
    assert (target / "best.json").exists()
