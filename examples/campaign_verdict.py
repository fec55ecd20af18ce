"""A comparison's verdict on claims stated before its runs, each with its direction: ``verdict.md``.

    python examples/campaign_verdict.py experiments/paper-budget                    # the claims below
    python examples/campaign_verdict.py experiments/quick-paper --claim "ga > ppo" --claim "ga > cma"

A claim ``"X > Y"`` says that X's runs end above Y's. Each is judged on two measures of the
harness's final evaluation of every run's best: the final fitness (the problem's own trial)
and the robust fitness (the median over the robustness suite's held-out worlds), by the rule
of ``paper_claims.py``: it **holds** when X's median is above Y's and the exact one-sided
permutation test of P(X > Y) gives p <= 0.05 (with 3 runs against 3, only when every run of X
beats every run of Y), **leans** when the medians lie that way with a larger p, and otherwise
**does not hold**. One-sided, because the direction was stated before the runs; the
comparison's ``summary.md`` tests every pair two-sided instead, and with 3 seeds a method can
separate none.

``PAPER_BUDGET_CLAIMS`` are the paper-budget campaign's, stated on 2026-12-20 while its first
run was under way (from the ``quick`` comparison, where the GA's runs beat every CMA-ES and PPO
run): the paper's GA, at its best variant, ends above both baselines.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from optimizers import Comparison
from optimizers.common.comparison import load_finished
from optimizers.common.results import write_text
from paper_claims import TABLE_HEAD, Finding, between, finding_row, left_out

PAPER_BUDGET_CLAIMS = ("ga:integral > ppo", "ga:integral > cma")
"""The claims the paper-budget campaign (``experiments/paper-budget``) is judged on."""
MEASURES = {"fitness": "final fitness", "robust_fitness": "robust fitness (held-out worlds)"}
"""``final.json`` keys judged, and their names in ``verdict.md``."""


def parse_claim(text: str) -> tuple[str, str]:
    """``"X > Y"`` -> ``(X, Y)``; ValueError naming the accepted form otherwise."""
    parts = [p.strip() for p in text.split(">")]
    if len(parts) != 2 or not all(parts) or parts[0] == parts[1]:
        raise ValueError(f"a claim is 'X > Y' with two different optimiser entries; got {text!r}")
    return parts[0], parts[1]


def scores(comparison: Comparison, label: str, key: str) -> list[float]:
    """``key`` of the final evaluation of each finished run of ``label``."""
    values = [comparison.final[r.run_dir.name].get(key) for r in comparison.runs
              if r.label == label and r.status == "done" and r.run_dir.name in comparison.final]
    return [float(v) for v in values if v is not None]


def verdicts(comparison: Comparison, claims: Sequence[str]) -> list[Finding]:
    labels = {r.label for r in comparison.runs}
    out = []
    for claim in claims:
        x, y = parse_claim(claim)
        missing = [e for e in (x, y) if e not in labels]
        if missing:
            raise ValueError(f"claim {claim!r}: {', '.join(missing)} not in {comparison.out_dir} "
                             f"(its entries: {', '.join(sorted(labels))})")
        for key, name in MEASURES.items():
            out.append(between(claim, name, (x, scores(comparison, x, key)), (y, scores(comparison, y, key)),
                               higher=True))
    return out


def verdict_markdown(found: Sequence[Finding], omitted: Sequence[str]) -> str:
    lines = ["Claims stated before the runs, judged by `examples/campaign_verdict.py`'s rule (exact one-sided "
             "permutation test, holds at p <= 0.05). Values: median [IQR] (n runs).", "", *TABLE_HEAD]
    lines += [finding_row(f) for f in found]
    lines += ["", "Runs left out: " + (", ".join(omitted) if omitted else "none") + "."]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="a comparison folder (compare's --out)")
    parser.add_argument("--claim", action="append", metavar="'X > Y'",
                        help=f"a claim, repeatable (default: {'; '.join(PAPER_BUDGET_CLAIMS)})")
    args = parser.parse_args(argv)
    try:
        comparison, unfinished = load_finished(args.folder)
        found = verdicts(comparison, args.claim or PAPER_BUDGET_CLAIMS)
    except ValueError as e:
        parser.error(str(e))
    write_text(args.folder / "verdict.md", verdict_markdown(found, left_out(comparison, unfinished=unfinished)))
    print(f"wrote {args.folder / 'verdict.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
