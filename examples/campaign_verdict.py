"""A comparison's verdict on claims stated before its runs, each with its direction: ``verdict.md``.

    python examples/campaign_verdict.py experiments/paper-budget                    # the claims below
    python examples/campaign_verdict.py experiments/sample-efficiency --claims sample-efficiency
    python examples/campaign_verdict.py experiments/quick-paper --claim "ga > ppo" --claim "ga > cma"

A claim ``"X > Y"`` says that X's runs end above Y's. It reads the finished runs and their
``final.json`` and runs nothing; a run not yet evaluated is listed as left out. Each is judged on two measures of the
harness's final evaluation of every run's best: the final fitness (the problem's own trial: on
the paper's deterministic problem, the best's training world replayed, equal to its training
fitness bit for bit, so in-sample) and the robust fitness (the median over the robustness
suite's worlds, each one change from the nominal world: out of sample). The rule is
``paper_claims.py``'s and docs/fairness.md's: p is the exact two-sided permutation test of
P(X > Y) (Mann-Whitney, every split enumerated), adjusted by Holm's correction over the
verdict's rows (claims x measures, one family); a row **holds** when X's median is above Y's
and its adjusted p <= 0.05, and is otherwise **not separated**, its effect (the ratio of
medians, P(X > Y) with its interval) reported as it is. With 5 runs against 5 the smallest p is
2 / C(10, 5) = 0.0079, under the 0.05 / 4 = 0.0125 the smallest of four rows needs; with 3
against 3 it is 0.1, and no row can hold.

``PAPER_BUDGET_CLAIMS`` are the paper-budget campaign's, stated on 2026-12-20 while its first
run was under way (from the ``quick`` comparison, where the GA's runs beat every CMA-ES and PPO
run): the paper's GA, at its best variant, ends above both baselines. ``SAMPLE_EFFICIENCY_CLAIMS``
are the sample-efficiency campaign's (issue 47; ``experiments/sample-efficiency/README.md``),
stated before any of its runs: ``--claims sample-efficiency``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from optimizers import Comparison, registry
from optimizers.common.running.comparison import load_finished
from optimizers.common.running.runner import parse_entry
from optimizers.common.storage.results import write_text
from paper_claims import ALPHA, RULE_TEXT, TABLE_HEAD, Finding, between, finding_row, judge, left_out

PAPER_BUDGET_CLAIMS = ("ga:integral > ppo", "ga:integral > cma")
"""The claims the paper-budget campaign (``experiments/paper-budget``) is judged on."""
SAMPLE_EFFICIENCY_CLAIMS = ("ga:integral > sac", "ga:integral > ppo", "sac > ppo")
"""The claims the sample-efficiency campaign (``experiments/sample-efficiency``, issue 47) is
judged on, stated before its runs: the GA ends above both RL agents at 12,000 simulated s, and
SAC, off-policy, above PPO (Haarnoja et al. 2018, *Soft Actor-Critic*, Fig. 1: SAC above PPO
on both humanoid tasks). Three claims, six rows: 6 x 0.0079 = 0.048 <= 0.05, so six clean separations
of 5 runs against 5 all hold after Holm; a fourth claim (eight rows) could not hold even clean,
0.0079 > 0.05 / 8, which is why ``cma`` is in the comparison and its curves but not in the family."""
CLAIM_SETS = {"paper-budget": PAPER_BUDGET_CLAIMS, "sample-efficiency": SAMPLE_EFFICIENCY_CLAIMS}
"""The claim sets stated before their campaigns' runs, by name (``--claims``)."""
STATED = {PAPER_BUDGET_CLAIMS: "The claims stated before the baselines' paper-budget runs (`PAPER_BUDGET_CLAIMS` in "
                               "`examples/campaign_verdict.py`; then the README's *Tuning*, now docs/fairness.md)",
          SAMPLE_EFFICIENCY_CLAIMS: "The claims stated before the sample-efficiency campaign's runs "
                                    "(`SAMPLE_EFFICIENCY_CLAIMS`; its README, *The verdict, stated before any run*)"}
"""How ``verdict.md`` names each claim set's origin."""
MEASURES = {"fitness": "final fitness (training world, replayed)",
            "robust_fitness": "robust fitness (out-of-sample worlds)"}
"""``final.json`` keys judged, and their names in ``verdict.md``."""


def parse_claim(text: str) -> tuple[str, str]:
    """``"X > Y"`` -> ``(X, Y)``; ValueError naming the accepted form otherwise."""
    parts = [p.strip() for p in text.split(">")]
    if len(parts) != 2 or not all(parts) or parts[0] == parts[1]:
        raise ValueError(f"a claim is 'X > Y' with two different optimiser entries; got {text!r}")
    return parts[0], parts[1]


def check_entry(entry: str) -> None:
    """ValueError unless ``entry`` names an optimiser (and one of its presets), with the accepted ones."""
    name, preset = parse_entry(entry)
    cls = registry.get(name)  # an unknown name: ValueError naming the available optimisers
    if preset is not None and preset not in cls.PRESETS:
        raise ValueError(f"unknown preset {preset!r} for optimizer {name!r}; presets: "
                         f"{', '.join(cls.PRESETS) or 'none'}")


def scores(comparison: Comparison, label: str, key: str) -> tuple[list[float], list[str]]:
    """``key`` of the final evaluation of each finished run of ``label``, and the names of the
    finished, evaluated runs whose evaluation lacks it (no robustness suite, say) or has NaN."""
    values, lacking = [], []
    for r in comparison.runs:
        if r.label == label and r.status == "done" and r.run_dir.name in comparison.final:
            value = comparison.final[r.run_dir.name].get(key)
            if value is None or value != value:
                lacking.append(r.run_dir.name)
            else:
                values.append(float(value))
    return values, lacking


def verdicts(comparison: Comparison, claims: Sequence[str]) -> tuple[list[Finding], list[str]]:
    """Each claim judged on each measure, the rows one family (Holm), and the runs left out of a
    measure (``run (no robust fitness)``). An entry with no finished run yet gives rows "not judged"."""
    out, lacking = [], []
    for claim in claims:
        x, y = parse_claim(claim)
        for entry in (x, y):
            check_entry(entry)
        for key, name in MEASURES.items():
            (xs, x_lacking), (ys, y_lacking) = scores(comparison, x, key), scores(comparison, y, key)
            lacking += [f"{run} (no {key.replace('_', ' ')})" for run in x_lacking + y_lacking]
            out.append(between(claim, name, (x, xs), (y, ys), higher=True))
    return judge(out), list(dict.fromkeys(lacking))


def verdict_markdown(found: Sequence[Finding], omitted: Sequence[str], stated_before: bool | str) -> str:
    """``verdict.md``'s text; ``stated_before``: True for ``PAPER_BUDGET_CLAIMS``, a claim set's
    origin sentence (:data:`STATED`), or False for claims of the command line."""
    if stated_before is True:
        stated_before = STATED[PAPER_BUDGET_CLAIMS]
    origin = stated_before or "Claims given on the command line (not known to have been stated before the runs)"
    lines = [f"{origin}, judged by the rule of `examples/campaign_verdict.py` and docs/fairness.md. "
             "Values: median [IQR] (n runs).", "", *TABLE_HEAD]
    lines += [finding_row(f) for f in found]
    holding = sum(f.verdict.startswith("holds") for f in found)
    judged = sum(not f.verdict.startswith("not judged") for f in found)
    if holding == len(found):
        overall = f"yes, all {len(found)} rows hold"
    elif judged < len(found):
        overall = f"not yet: {len(found) - judged} of {len(found)} rows not judged ({holding} hold)"
    else:
        overall = f"no: {holding} of {len(found)} rows hold"
    lines += ["", RULE_TEXT.format(alpha=ALPHA, rows=sum(f.p_adjusted == f.p_adjusted for f in found), within="",
                                   every=""),
              "", f"Every claim holds on every measure (the verdict as stated): {overall}."]
    lines += ["", "Runs left out: " + (", ".join(omitted) if omitted else "none") + "."]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="a comparison folder (compare's --out)")
    parser.add_argument("--claim", action="append", metavar="'X > Y'",
                        help=f"a claim, repeatable (default: {'; '.join(PAPER_BUDGET_CLAIMS)})")
    parser.add_argument("--claims", choices=sorted(CLAIM_SETS),
                        help="a claim set stated before its campaign's runs, instead of --claim "
                             "(default: paper-budget)")
    args = parser.parse_args(argv)
    if args.claim and args.claims:
        parser.error("give either --claim or --claims, not both")
    claims = tuple(args.claim or CLAIM_SETS[args.claims or "paper-budget"])
    try:
        # evaluate_missing=False: a campaign under way may be evaluating a run that just finished
        comparison, unfinished = load_finished(args.folder, evaluate_missing=False)
        found, lacking = verdicts(comparison, claims)
    except ValueError as e:
        parser.error(str(e))
    omitted = left_out(comparison, unfinished=unfinished) + lacking
    write_text(args.folder / "verdict.md", verdict_markdown(found, omitted, stated_before=STATED.get(claims, False)))
    print(f"wrote {args.folder / 'verdict.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
