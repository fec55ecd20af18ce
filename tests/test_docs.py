"""The documentation site: its results pages are generated from the campaigns' committed files
and every number on them is found there, and the built site's local links resolve in a real
headless Chromium (Debian's chromium and chromium-driver, through Selenium)."""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from test_report import _chromium

ROOT = Path(__file__).resolve().parent.parent


def _load_generator():
    spec = importlib.util.spec_from_file_location("gen_results", ROOT / "docs" / "gen_results.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


gen_results = _load_generator()

# A number as the pages and the campaigns' files write it: 0.001563, 1.35e+04, 1,086, -30, 95;
# not a part of a name or a path (flat-5-generations, fig4, seed0, runs-small/fig7) nor of a date
NUMBER = re.compile(r"(?<![\w.\-/])-?(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?(?:e[+-]?\d+)?(?![\w\-/])")


def numbers_in(text: str) -> list[str]:
    """Every number written in a text, as written."""
    return NUMBER.findall(text)


def _json_numbers(value) -> list[float]:
    if isinstance(value, bool):
        return []
    if isinstance(value, (int, float)):
        return [float(value)]
    if isinstance(value, dict):
        return [x for v in value.values() for x in _json_numbers(v)]
    if isinstance(value, list):
        return [x for v in value for x in _json_numbers(v)]
    return []


def _significant_digits(token: str) -> int:
    mantissa = token.replace(",", "").lstrip("-").split("e")[0].replace(".", "").lstrip("0")
    return max(1, len(mantissa))


def numbers_not_in_sources(page: str, sources: list[Path]) -> list[str]:
    """The numbers of a page found in none of its sources: neither written in a source's text,
    nor a source's JSON value (of a ``.json`` file, or of a ``.jsonl`` file's lines) rounded to as
    many significant digits as the page shows."""
    written = set()
    rounded: dict[int, set[float]] = {}
    json_values = []
    for path in sources:
        text = path.read_text()
        written.update(numbers_in(text))
        if path.suffix == ".json":
            json_values += _json_numbers(json.loads(text))
        elif path.suffix == ".jsonl":  # a run's curve: one JSON object a line
            json_values += [x for line in text.splitlines() if line.strip() for x in _json_numbers(json.loads(line))]
    missing = []
    for token in numbers_in(page):
        if token in written:
            continue
        digits = _significant_digits(token)
        if digits not in rounded:
            rounded[digits] = {float(f"{v:.{digits}g}") for v in json_values}
        if float(token.replace(",", "")) not in rounded[digits]:
            missing.append(token)
    return missing


@pytest.mark.parametrize("campaign", gen_results.CAMPAIGNS, ids=lambda c: c.slug)
def test_results_page_is_what_its_generator_writes(campaign):
    page = ROOT / "docs" / "results" / f"{campaign.slug}.md"
    assert page.read_text() == gen_results.render(campaign), (
        f"{page.relative_to(ROOT)} differs from its campaign's files: run `python docs/gen_results.py`")


def test_results_index_is_what_its_generator_writes():
    assert (ROOT / "docs" / "results" / "index.md").read_text() == gen_results.render_index()
    assert gen_results.main(["--check"]) == 0


@pytest.mark.parametrize("campaign", gen_results.CAMPAIGNS, ids=lambda c: c.slug)
def test_every_number_on_a_results_page_is_in_its_campaign_files(campaign):
    page = (ROOT / "docs" / "results" / f"{campaign.slug}.md").read_text()
    sources = campaign.sources()
    assert all(path.is_file() for path in sources), [str(p) for p in sources if not p.is_file()]
    assert numbers_in(page), "a results page with no number"
    assert numbers_not_in_sources(page, sources) == []


def test_the_number_check_finds_a_number_its_sources_do_not_hold():
    """The check can fail: a headline median changed by one in its last digit, a number typed
    into a table, and a campaign's page checked against another campaign's files."""
    campaign = next(c for c in gen_results.CAMPAIGNS if c.slug == "quick-paper")
    page = gen_results.render(campaign)
    row = json.loads((gen_results.EXPERIMENTS / "quick-paper" / "summary.json").read_text())[0]
    shown = gen_results.number(row["fitness_median"])
    assert shown in page
    digits = _significant_digits(shown)
    nudged = f"{float(shown) * (1 + 10 ** -(digits - 1) / 3):.{digits}g}"  # off by about one in the last digit
    assert nudged != shown
    assert numbers_not_in_sources(page.replace(shown, nudged, 1), campaign.sources()) == [nudged]
    assert numbers_not_in_sources(page + "\n| typed | 0.0031416 |\n", campaign.sources()) == ["0.0031416"]
    other = next(c for c in gen_results.CAMPAIGNS if c.slug == "sensor-scales")
    assert numbers_not_in_sources(page, other.sources()) != []


def test_generated_tables_round_summary_json_to_four_digits(tmp_path):
    summary = tmp_path / "summary.json"
    summary.write_text(json.dumps([{"optimizer": "ga", "runs": 3, "failed": 0, "fitness_median": 0.00156312,
                                    "fitness_q1": 0.0013321, "fitness_q3": 0.0017346}]))
    assert gen_results.headline_table(summary).splitlines() == [
        "| optimizer | runs (failed) | final fitness |", "|---|---|---|",
        "| `ga` | 3 (0) | 0.001563 [0.001332, 0.001735] |"]


def test_a_campaign_under_way_shows_each_runs_state_from_its_own_files(tmp_path, monkeypatch):
    experiments = tmp_path / "experiments"
    monkeypatch.setattr(gen_results, "EXPERIMENTS", experiments)
    files = {"ga-seed0": {"result.json": {"status": "done", "sim_seconds_used": 160400.0, "best_fitness": 0.0026461},
                          "final.json": {"fitness": 0.0026461, "robust_fitness": 0.0017786}},
             "ga-seed1": {"curve.jsonl": [{"generation": 1, "sim_seconds": 2000.0, "best": 0.0005},
                                          {"generation": 42, "sim_seconds": 67600.0, "best": 0.00163908}]},
             "ga-seed2": {"result.json": {"status": "failed", "sim_seconds_used": 400.0, "best_fitness": None}}}
    for run, docs in files.items():
        (experiments / "c" / run).mkdir(parents=True)
        (experiments / "c" / run / "run.json").write_text(json.dumps({"budget_sim_seconds": 200000.0}))
        for name, doc in docs.items():
            text = "\n".join(map(json.dumps, doc)) + "\n" if name.endswith(".jsonl") else json.dumps(doc)
            (experiments / "c" / run / name).write_text(text)
    (experiments / "c" / "ga-seed9").mkdir()  # no run.json: not a run folder
    campaign = gen_results.Campaign("c", "c: a test", progress=("c/*-seed*",))
    assert gen_results.progress_table(campaign).splitlines()[2:] == [
        "| `c/ga-seed0` | finished | 160,400 of 200,000 | 0.002646 | 0.002646 | 0.001779 |",
        "| `c/ga-seed1` | under way, generation 42 | 67,600 of 200,000 | 0.001639 | - | - |",
        "| `c/ga-seed2` | failed | 400 of 200,000 | - | - | - |"]
    page = gen_results.render(campaign)
    assert numbers_not_in_sources(page, campaign.sources()) == []  # the curve's numbers, rounded, are its own
    assert numbers_not_in_sources(page.replace("0.001639", "0.001640"), campaign.sources()) == ["0.001640"]


def test_a_campaigns_figures_are_shown_from_copies_the_generator_keeps_equal(tmp_path, monkeypatch):
    """A committed figure reaches the site as a copy the generator writes; `--check` fails while
    the copy differs from the committed image or a copy is left of a figure no campaign names."""
    experiments, results = tmp_path / "experiments", tmp_path / "docs" / "results"
    strip = experiments / "bodies" / "paper" / "ga-integral-seed0" / "strip.png"
    strip.parent.mkdir(parents=True)
    strip.write_bytes(b"\x89PNG first")
    (experiments / "README.md").write_text("# Experiments\n\nHow runs are kept.\n")
    (experiments / "bodies" / "README.md").write_text("# bodies\n\nThe questions.\n")
    campaign = gen_results.Campaign("bodies", "bodies: a test", readme="bodies/README.md",
                                    figures=("bodies/paper/ga-integral-seed0/strip.png",))
    for name, value in (("ROOT", tmp_path), ("EXPERIMENTS", experiments), ("RESULTS", results),
                        ("CAMPAIGNS", (campaign,))):
        monkeypatch.setattr(gen_results, name, value)
    copy = results / "media" / "bodies" / "paper--ga-integral-seed0--strip.png"
    assert "](media/bodies/paper--ga-integral-seed0--strip.png)" in gen_results.render(campaign)
    monkeypatch.setattr(gen_results, "render_transfer", lambda: "# Transfer\n")  # no summary.json here
    monkeypatch.setattr(gen_results, "render_home", lambda: "# Home\n")  # nor a README
    assert gen_results.main(["--check"]) == 1  # nothing written yet
    assert gen_results.main([]) == 0 and copy.read_bytes() == b"\x89PNG first"
    assert gen_results.main(["--check"]) == 0
    strip.write_bytes(b"\x89PNG second")  # the run's strip made again
    assert gen_results.main(["--check"]) == 1
    assert gen_results.main([]) == 0 and copy.read_bytes() == b"\x89PNG second"
    stray = copy.with_name("old--strip.png")
    stray.write_bytes(b"\x89PNG old")
    assert gen_results.main(["--check"]) == 1
    assert gen_results.main([]) == 0 and not stray.exists() and gen_results.main(["--check"]) == 0


@pytest.fixture(scope="module")
def built_site(tmp_path_factory):
    """The site as `make docs` builds it (`mkdocs build --strict`), into a folder of its own."""
    mkdocs = shutil.which("mkdocs", path=str(Path(sys.executable).parent)) or shutil.which("mkdocs")
    if mkdocs is None:
        pytest.skip("mkdocs is not installed (pip install '.[docs]')")
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run([mkdocs, "build", "--strict", "--site-dir", str(out)], cwd=ROOT, capture_output=True,
                          text=True, timeout=300, env={"PYTHONPATH": str(ROOT), "NO_MKDOCS_2_WARNING": "1",
                                                       "PATH": str(Path(sys.executable).parent) + ":/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    warnings = [line for line in done.stderr.splitlines() if line.startswith(("WARNING", "ERROR"))]
    assert warnings == []
    return out


LOCAL_LINKS = """
return Array.from(document.querySelectorAll('a[href], img[src], link[rel=stylesheet][href], script[src]'))
  .map(e => e.href || e.src)
  .filter(u => u.startsWith('file:'));
"""


@pytest.mark.parametrize("page", ["index.html", "api/optimizers.html"])
def test_site_pages_in_a_real_browser_have_every_local_link_resolved(built_site, page):
    driver, profile = _chromium()
    try:
        driver.get((built_site / page).as_uri())
        assert "humanoid-crawl" in driver.title
        links = driver.execute_script(LOCAL_LINKS)
        assert len(links) > 10
        unresolved = []
        for url in sorted(set(links)):
            path, _, anchor = url.partition("#")
            target = Path(path.removeprefix("file://"))
            target = target / "index.html" if target.is_dir() else target
            if not target.is_file():
                unresolved.append(url)
            elif anchor and f'id="{anchor}"' not in target.read_text(errors="replace"):
                unresolved.append(url)
        assert unresolved == []
        images = driver.execute_script("return Array.from(document.images).map(i => [i.src, i.naturalWidth])")
        assert all(width > 0 for _, width in images), images
        if page == "index.html":  # the plugin tutorial is one click from the home page
            assert any(u.endswith("writing-an-optimiser.html") for u in links)
        else:  # the API reference rendered the docstrings
            assert driver.execute_script("return document.querySelectorAll('.doc-heading').length") > 20
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
        assert errors == []
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def test_the_tutorials_first_screen_runs_with_its_hill_climber_in_the_loop():
    """The code of Writing an optimiser runs as printed: its ask / evaluate / tell loop, with the
    built-in CMA-ES and with the page's own hill climber (on 2 s trials, one generation each)."""
    page = (ROOT / "docs" / "writing-an-optimiser.md").read_text()
    loop, hill_climb = re.findall(r"```python\n(.*?)```", page, re.S)[:2]
    tiny = loop.replace("Problem()", 'Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})')
    tiny = tiny.replace("range(3)", "range(1)")
    assert tiny.count("range(1)") == 1 and "episode_seconds=2.0" in tiny
    namespace: dict = {}
    exec(compile(tiny, "loop", "exec"), namespace)
    exec(compile(hill_climb + "\n" + tiny.replace('registry.get("cma")', "HillClimb"), "hill_climb", "exec"), namespace)
    assert namespace["search"].generation == 1 and len(namespace["fitness"]) == 20


def test_the_sites_home_gives_the_readmes_results_in_brief_word_for_word():
    """The results are stated once: the home page's *Results in brief* is the README's, links
    made the site's, so the two cannot tell different stories."""
    readme, home = (ROOT / "README.md").read_text(), (ROOT / "docs" / "index.md").read_text()
    section = lambda text: text[text.index("## Results in brief\n"):].split("\n## ")[0]  # noqa: E731
    brief = section(readme).replace("](docs/", "](")
    assert section(home).replace("\n<!-- Generated by docs/gen_results.py from README.md's section: edit it "
                                 "there. -->\n", "") == brief
