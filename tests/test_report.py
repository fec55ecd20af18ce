"""The comparison report: interval statistics in summary.md/.csv, and report.html, checked in a
real headless Chromium (Debian's chromium and chromium-driver, through Selenium)."""

from __future__ import annotations

import csv
import json
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from custom_optimizer import RandomSearch, RandomSearchConfig
from scipy import stats

from optimizers import Budget, Problem, compare, registry
from optimizers.common.running.comparison import summarize
from optimizers.common.reporting.intervals import holm, improvement_probability, iqm, iqm_intervals, permutation_p, separations

HOSTILE = """</pre><script>window.pwned = 1</script><img src=x onerror="window.pwned = 2">'&amp;"""
"""An option value that would run script if the page built HTML from strings."""

CHROMIUM, CHROMEDRIVER = shutil.which("chromium"), shutil.which("chromedriver")


@dataclass
class NotedConfig(RandomSearchConfig):
    note: str = ""
    """Free text, for the escaping test."""


class NotedSearch(RandomSearch):
    description = "Random search with a free-text option (the report's escaping test)."
    Config = NotedConfig


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    """A small real comparison: two optimisers x 3 seeds, 2 s trials, one with a hostile option."""
    out = tmp_path_factory.mktemp("report")
    problem = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})
    with registry.registered("noted_search", NotedSearch):
        result = compare(["random_search", "noted_search"], problem, Budget(8.0), seeds=[0, 1, 2], out_dir=out,
                         options={"random_search": {"batch_size": 4}, "noted_search": {"batch_size": 4, "note": HOSTILE}},
                         evaluator="serial", suite_episodes=1)
    assert not result.failed
    return result


def _finals(comparison, label: str) -> np.ndarray:
    return np.array([comparison.final[r.run_dir.name]["fitness"] for r in comparison.runs if r.label == label])


def test_summary_holds_the_interquartile_mean_and_probability_of_improvement(comparison):
    out = comparison.out_dir
    rows = {r["optimizer"]: r for r in csv.DictReader((out / "summary.csv").open())}
    x, y = _finals(comparison, "random_search"), _finals(comparison, "noted_search")
    for label, scores in (("random_search", x), ("noted_search", y)):
        row = rows[label]
        assert float(row["fitness_iqm"]) == pytest.approx(stats.trim_mean(scores, 0.25))  # with 3 runs: their mean
        assert float(row["fitness_iqm_low"]) <= float(row["fitness_iqm"]) <= float(row["fitness_iqm_high"])
        assert scores.min() <= float(row["fitness_iqm_low"]) and float(row["fitness_iqm_high"]) <= scores.max()
    # P(X > Y) is the Mann-Whitney U statistic over n x m, and P(Y > X) its complement
    u = stats.mannwhitneyu(x, y).statistic / (len(x) * len(y))
    assert float(rows["random_search"]["p_improvement_over_noted_search"]) == pytest.approx(u)
    assert float(rows["noted_search"]["p_improvement_over_random_search"]) == pytest.approx(1 - u)
    assert rows["random_search"]["p_improvement_over_random_search"] == ""  # not over itself
    table = (out / "summary.md").read_text()
    assert "final fitness, IQM [95% CI]" in table and "Probability of improvement" in table
    # and whether 3 runs against 3 tell the two apart: never at 0.05, and the table says why
    (found,) = separations({"random_search": list(x), "noted_search": list(y)})
    assert f"| {found.higher} | {found.lower} |" in table
    assert "| no: 3 and 3 runs cannot (smallest p 0.1) |" in table
    assert (out / "profile.png").read_bytes()[:4] == b"\x89PNG"


def test_intervals_are_the_same_every_time(comparison, tmp_path):
    """The bootstrap has its own seed: a summary written again is byte-identical."""
    out = comparison.out_dir
    before = {name: (out / name).read_bytes() for name in ("summary.csv", "summary.md", "summary.json")}
    summarize(out)
    assert {name: (out / name).read_bytes() for name in before} == before


def test_interval_statistics_definitions():
    assert iqm([1.0, 2.0, 3.0, 100.0]) == 2.5  # the middle two of four
    assert improvement_probability(np.array([1.0, 2.0]), np.array([2.0, 0.0])) == pytest.approx((0 + 1 + 0.5 + 1) / 4)  # 1>2 no, 1>0, 2=2 half, 2>0
    # the permutation test of P(X > Y): scipy's Mann-Whitney where there are no ties, exact
    x, y = [3.0, 4.0, 5.0, 6.0], [1.0, 2.0, 3.5, 7.0]
    for alternative in ("greater", "less", "two-sided"):
        assert permutation_p(x, y, alternative) == pytest.approx(
            stats.mannwhitneyu(x, y, alternative=alternative, method="exact").pvalue)
    x3, y5 = [3.0, 4.0, 6.5], [1.0, 2.0, 3.5, 5.0, 6.0]  # unequal sizes
    assert permutation_p(x3, y5, "greater") == pytest.approx(
        stats.mannwhitneyu(x3, y5, alternative="greater", method="exact").pvalue)
    # beyond EXACT_SPLITS (10 against 10: 184,756 splits) 50,000 random ones, near the exact p
    rng = np.random.default_rng(3)
    x10, y10 = rng.normal(0.8, 1, 10), rng.normal(0, 1, 10)
    exact = stats.mannwhitneyu(x10, y10, method="exact").pvalue
    assert permutation_p(x10, y10) == pytest.approx(exact, abs=0.01) and permutation_p(x10, y10) == permutation_p(x10, y10)
    assert permutation_p([1.0, 1.0], [1.0, 1.0], "greater") == 1.0  # all tied: no evidence either way
    assert np.isnan(permutation_p([1.0], [2.0, 3.0]))
    assert permutation_p([np.nan, 5.0, 6.0], [1.0, 2.0], "greater") == permutation_p([5.0, 6.0], [1.0, 2.0], "greater")
    # ordered by P(X > Y), not by the median: a has the higher median, b the runs more often above
    (pair,) = separations({"a": [0.0, 5.0, 5.1], "b": [4.9, 4.95, 100.0]})
    assert (pair.higher, pair.lower) == ("b", "a") and pair.p_improvement.value == pytest.approx(5 / 9)
    far = separations({"a": [1.0, 2.0, 3.0, 4.0], "b": [5.0, 6.0, 7.0, 8.0]})[0]
    assert (far.higher, far.lower, far.p_value, far.separated) == ("b", "a", pytest.approx(2 / 70), True)
    close = separations({"a": [1.0, 2.0, 3.0], "b": [5.0, 6.0, 7.0]})[0]
    assert (close.p_improvement.value, close.p_value, close.separated, close.reachable()) == (1.0, 0.1, False, False)
    # Holm's correction over a family: the i-th smallest of m times (m - i + 1), non-decreasing, NaN left out
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.5, 0.9]) == pytest.approx([1.0, 1.0]) and holm([np.nan, 0.02]) == [pytest.approx(np.nan, nan_ok=True), 0.02]
    # three optimisers are three pairs: 5 runs against 5, each clean, all hold (3 x 2/252 = 0.024);
    # 4 against 4 cannot (3 x 2/70 = 0.086), and the table says so
    five = separations({"a": [1.0, 2, 3, 4, 5], "b": [6.0, 7, 8, 9, 10], "c": [11.0, 12, 13, 14, 15]})
    assert [(f.p_value, f.p_adjusted, f.separated) for f in five] == [(pytest.approx(2 / 252), pytest.approx(6 / 252),
                                                                       True)] * 3
    four = separations({"a": [1.0, 2, 3, 4], "b": [6.0, 7, 8, 9], "c": [11.0, 12, 13, 14]})
    assert all(f.p_adjusted == pytest.approx(6 / 70) and not f.separated and not f.reachable() for f in four)
    one = iqm_intervals({"a": [1.0], "b": [2.0, 2.0, 2.0], "c": []})
    assert one["a"].value == 1.0 and np.isnan(one["a"].low)  # one run: no interval
    assert (one["b"].low, one["b"].high) == (2.0, 2.0) and np.isnan(one["c"].value)


def test_report_is_one_file_with_every_image_embedded_and_every_string_escaped(comparison):
    page = (comparison.out_dir / "report.html").read_text()
    assert HOSTILE not in page and "<script" not in page
    assert "&lt;/pre&gt;&lt;script&gt;window.pwned = 1&lt;/script&gt;" in page
    assert 'src="http' not in page and "src='http" not in page  # nothing fetched: it opens offline
    images = page.count('<img src="data:image/')
    assert images == 2 + 2 * 2  # curves, profile, and an animation and a strip per optimiser
    assert page.count('class="optimizer-row"') == 2
    assert 'href="random_search-seed0/"' in page and "comparison.json" in page
    assert '<table id="separations">' in page and "<td>no: 3 and 3 runs cannot (smallest p 0.1)</td>" in page


def test_report_links_each_best_gait_exported_for_animation_tools(comparison, tmp_path):
    """Each best's .glb and .bvh (both from one trial) are, byte for byte, the files
    `humanoid-crawl export` writes of that best.json one at a time."""
    import re

    from optimizers.common.gaits.export import export_gait

    page = (comparison.out_dir / "report.html").read_text()
    for suffix, magic in (("glb", b"glTF"), ("bvh", b"HIERARCHY")):
        links = re.findall(rf'href="(report_media/([^"/]+)-[0-9a-f]{{16}}\.{suffix})"', page)
        assert len(links) == 2, page  # one per optimiser, beside its animation
        for link, run_name in links:
            data = (comparison.out_dir / link).read_bytes()
            assert data.startswith(magic)
            alone = export_gait(comparison.out_dir / run_name / "best.json", suffix, tmp_path / f"{run_name}.{suffix}")
            assert alone.path.read_bytes() == data
    assert page.count("for animation tools:") == 2 and "gait not exported" not in page


def _chromium():
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (pip install '.[browser]')")
    from selenium.webdriver.chrome.service import Service

    if not (CHROMIUM and CHROMEDRIVER):
        pytest.skip("headless Chromium is not installed: apt-get install chromium chromium-driver (.ci/run does)")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    profile = tempfile.mkdtemp(prefix="humanoid-crawl-chromium-")
    # as root, without a sandbox; no background connections (this machine's network is closed)
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--disable-quic",
                 "--no-first-run", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", f"--user-data-dir={profile}", "--window-size=1280,1000"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options), profile


def test_report_in_a_real_browser(comparison):
    driver, profile = _chromium()
    try:
        driver.get((comparison.out_dir / "report.html").resolve().as_uri())
        images = driver.execute_script(
            "return Array.from(document.images).map(i => [i.alt, i.complete, i.naturalWidth])")
        assert len(images) == 6 and all(complete and width > 0 for _, complete, width in images), images
        rows = driver.execute_script("return document.querySelectorAll('#summary tbody tr').length")
        assert rows == 2  # one row per optimiser
        assert driver.execute_script("return window.pwned === undefined && document.scripts.length === 0")
        assert HOSTILE in driver.execute_script("return document.body.innerText")  # shown as the text it is
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
        assert errors == []
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def test_report_command_writes_the_report_of_a_folder(comparison, tmp_path):
    import subprocess
    import sys

    out = tmp_path / "copy"
    shutil.copytree(comparison.out_dir, out)
    (out / "report.html").unlink()
    done = subprocess.run([sys.executable, "-m", "optimizers.common.cli", "report", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"wrote {out / 'report.html'}" in done.stdout
    page = (out / "report.html").read_text()
    assert page.count('class="optimizer-row"') == 2 and json.loads((out / "comparison.json").read_text())["seeds"] == [0, 1, 2]


class BrokenSearch(RandomSearch):
    description = "Random search that fails in tell (the report's failed-run test)."

    def _tell(self, controllers, fitness):
        raise RuntimeError("broken on purpose <b>bold</b>")


def test_report_of_one_seed_with_a_failed_run(tmp_path):
    """One seed (no intervals), one optimiser whose every run failed: every file is still
    written, summary.json is strict JSON (no NaN), the page says what failed."""
    problem = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})
    with registry.registered("broken_search", BrokenSearch):
        result = compare(["random_search", "broken_search"], problem, Budget(8.0), seeds=[0], out_dir=tmp_path,
                         options={"random_search": {"batch_size": 4}, "broken_search": {"batch_size": 4}},
                         evaluator="serial", suite_episodes=1)
    assert [r.run_dir.name for r in result.failed] == ["broken_search-seed0"]

    def no_nan(token):
        raise AssertionError(f"summary.json holds {token}")

    rows = {r["optimizer"]: r for r in json.loads((tmp_path / "summary.json").read_text(), parse_constant=no_nan)}
    assert rows["random_search"]["fitness_iqm_low"] is None and rows["broken_search"]["fitness_iqm"] is None
    page = (tmp_path / "report.html").read_text()
    assert page.count('class="optimizer-row"') == 2
    assert page.count('alt="gait of ') == 1  # only the optimiser with a finished run
    assert "broken on purpose &lt;b&gt;bold&lt;/b&gt;" in page and "<b>bold</b>" not in page
    assert (tmp_path / "profile.png").read_bytes()[:4] == b"\x89PNG"


def _committed_comparison_on(tmp_path: Path, env_kwargs: dict) -> Path:
    """A copy of a committed comparison (paper-budget's ga:integral runs: text files only),
    its recorded problem laid over with ``env_kwargs`` in every run.json and final.json."""
    out = tmp_path / "comparison"
    for run in sorted((Path(__file__).resolve().parents[1] / "experiments/paper-budget").glob("ga-integral-seed*")):
        shutil.copytree(run, out / run.name, ignore=shutil.ignore_patterns("*.pkl", "*.zip"))
        for name, keys in (("run.json", ("problem",)), ("final.json", ("protocol", "problem"))):
            doc = json.loads((out / run.name / name).read_text())
            problem = doc
            for key in keys:
                problem = problem[key]
            problem["env_kwargs"] = {**problem["env_kwargs"], **env_kwargs}
            (out / run.name / name).write_text(json.dumps(doc))
    return out


@pytest.mark.parametrize("env_kwargs, unit", [({}, "N·m·s"), ({"engine": "mujoco", "actuation": "muscle"}, "J")])
def test_the_energy_column_is_headed_in_the_unit_of_the_bodys_energy(tmp_path, env_kwargs, unit):
    """summary.md and the report head the energy column in the unit the final evaluations'
    energy is in: N·m·s on the torque motors, J (the metabolic cost) on the muscle body."""
    from optimizers.common.reporting.report import write_summary
    from optimizers.common.reporting.report_page import report_context
    from optimizers.common.running.comparison import load_finished

    loaded, unfinished = load_finished(_committed_comparison_on(tmp_path, env_kwargs), evaluate_missing=False)
    assert unfinished == [] and len(loaded.final) == 3
    write_summary(loaded)
    heading = (loaded.out_dir / "summary.md").read_text().splitlines()[0]
    assert f"| distance m | energy {unit} | budget used" in heading
    assert report_context(loaded, [], "t", gaits=False)["energy_heading"] == f"energy {unit}"
