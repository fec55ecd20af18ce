"""The fairness rule, second edition (docs/fairness.md): which knobs each method tunes, their
grids and bounds, the sweep that tunes them, and which methods each campaign tunes at which budget.

Every method tunes the two knobs its own practice tunes first; for a reinforcement-learning
agent one of them is its reward's energy weight (:attr:`optimizers.ppo.PPOConfig.reward_energy_weight`),
its own surrogate of the fitness, as the GA's mutation rates are the GA's own. The problem and
its fitness (efficiency = distance / (energy + k), §3) are the same for every method and never
change. Each knob's grid starts with its default and is extended by doubling or halving past a
chosen edge value until the choice is interior or the knob's bound is reached
(:mod:`optimizers.common.running.sweep`); the knobs are tuned one at a time (``--coordinate``), the one
the first edition swept first, so its runs are reused. Sweeps run at their campaign's
:attr:`Campaign.sweep_budget` (:data:`SWEEP_BUDGET`, ``quick``, unless the campaign says
otherwise, and why) on :data:`SWEEP_SEEDS` seeds from
:data:`~optimizers.common.running.sweep.SWEEP_SEED_BASE`; the choice is the sweep's rule (highest
median final fitness; ties keep the default). :data:`RULE` holds every method's knobs;
:data:`CAMPAIGNS` names the methods each campaign tunes.
"""

from __future__ import annotations

from dataclasses import dataclass

SWEEP_BUDGET = "quick"
"""The default budget of a tuning run (30,000 simulated s; the second edition's, issue 46); a
campaign may name its own (:attr:`Campaign.sweep_budget`)."""
SWEEP_SEEDS = 2
"""Seeds a setting (100 and 101: never a comparison's)."""
VERDICT_SEEDS = 5
"""Seeds a method in the verdict's comparison (0 to 4): 5 against 5 can reach an exact two-sided
p of 2 / C(10, 5) = 0.0079, where 3 against 3 cannot go below 0.1."""


@dataclass(frozen=True)
class Knob:
    """One tuned option: its grid (the default first), its bounds and why each."""

    name: str
    grid: tuple[float, ...]
    bounds: tuple[float, float]
    why: str
    """Why the method's practice tunes it."""
    bounds_why: str
    """Why the extension stops where it does."""


@dataclass(frozen=True)
class Tuning:
    """A method's two knobs, in the order they are tuned, and whose practice they follow."""

    entry: str
    knobs: tuple[Knob, Knob]
    practice: str

    def sweep_args(self, out: str, budget: str = SWEEP_BUDGET) -> list[str]:
        """The ``humanoid-crawl sweep`` arguments of this method's tuning into ``out``, at
        ``budget`` (a preset name or simulated seconds, as ``--budget`` takes it)."""
        args = ["sweep", self.entry]
        for k in self.knobs:
            args += ["--grid", f"{k.name}=[{','.join(f'{v:g}' for v in k.grid)}]"]
        for k in self.knobs:
            args += ["--extend", f"{k.name}=[{k.bounds[0]:g},{k.bounds[1]:g}]"]
        return args + ["--coordinate", "--budget", budget, "--seeds", str(SWEEP_SEEDS), "--out", out]


RULE: dict[str, Tuning] = {
    "ga:integral": Tuning("ga:integral", (
        Knob("weight_sigma", (0.2, 0.1, 0.4), (0.025, 1.6),
             "the mutation's step size on the edge weights, which carry most of a graph's genes",
             "0.025: an eighth of the default, half annealing's coolest step; 1.6: 1.6 times a weight's "
             "whole range [-1, 1], where a change is a new random weight rather than a change"),
        Knob("parameter_change_probability", (0.2, 0.1, 0.4), (0.025, 0.8),
             "the mutation rate (§2.2: 20 % of the weights and node parameters each mutation): with the step "
             "size, the two knobs a GA's practice tunes first (Eiben and Smith, Introduction to Evolutionary "
             "Computing, ch. 7); the structural rates (new node, new edge, edge move) add to a graph rather "
             "than change it, and integral frequencies make frequency_sigma_hz a coarse knob",
             "0.025: about one gene in forty; 0.8: the largest doubling that stays a probability"),
    ), "a GA's: mutation step size and rate"),
    "cma": Tuning("cma", (
        Knob("sigma0", (0.3, 0.15, 0.6), (0.01875, 1.2),
             "pycma's one required setting besides x0: the initial step size, a quarter to a third of the "
             "search range by its documentation",
             "0.01875: a sixteenth of the default; 1.2: past the bounds' half-width of 1, every sample at a wall"),
        Knob("population_size", (18, 9, 36), (4, 144),
             "pycma's other tuned option (popsize; 18 = 4 + 3 ln n for the bank's n = 140 weights, its default): "
             "its practice (IPOP restarts) doubles it on rugged problems",
             "4: pycma's smallest useful (2 parents); 144: eight times the default, about 10 generations "
             "at the quick budget"),
    ), "pycma's: sigma0 and popsize"),
    "ppo": Tuning("ppo", (
        Knob("learning_rate", (2.5e-4, 1.25e-4, 5e-4), (1.5625e-5, 2e-3),
             "Adam's step size, the first knob of every PPO tuning guide (rl-zoo3's searches)",
             "1.5625e-5: a sixteenth of rl-zoo3's; 2e-3: eight times it"),
        Knob("reward_energy_weight", (1e-4, 5e-5, 2e-4), (1.25e-5, 6.4e-3),
             "the reward's price of energy, PPO's surrogate of the efficiency it is judged on; the env's "
             "default 1e-4 was never tuned for that fitness",
             "1.25e-5: an eighth of the default, energy nearly free; 6.4e-3: a reward progress - w x energy "
             "trades energy for distance as distance / (energy + k) does at a gait of efficiency w, and 6.4e-3 "
             "is the first doubling past the best efficiency any run here has reached (0.0042)"),
    ), "PPO's: the learning rate and the reward"),
    "sac": Tuning("sac", (
        Knob("learning_rate", (3e-4, 1.5e-4, 6e-4), (1.875e-5, 1.2e-3),
             "Adam's step size for the actor, the critics and the entropy coefficient (rl-zoo3's lin_3e-4, "
             "decaying to 0 over the budget), searched by rl-zoo3's SAC sampler (sample_sac_params) as by its "
             "PPO one: the optimiser's step size, which the other searched settings (batch, train_freq, tau) "
             "leave in place",
             "the farthest halving and doubling of rl-zoo3's 3e-4 inside rl-zoo3's own search range for SAC's "
             "learning rate, 1e-5 to 2e-3 log-uniform (rl_zoo3/hyperparams_opt.py, 2.9.2): 1.875e-5, a "
             "sixteenth; 1.2e-3, four times"),
        Knob("reward_energy_weight", (1e-4, 5e-5, 2e-4), (1.25e-5, 6.4e-3),
             "the reward's price of energy, SAC's surrogate of the efficiency it is judged on, as PPO's; the "
             "reward is the setting SAC's own authors found it most sensitive to (Haarnoja et al. 2018, Soft "
             "Actor-Critic, §5.2: the reward's scale), and the env's 1e-4 was never tuned for that fitness",
             "as PPO's: 1.25e-5, an eighth of the default; 6.4e-3, the first doubling past the best efficiency "
             "any run here has reached (0.0042)"),
    ), "SAC's: the learning rate and the reward"),
}
"""Every method's tuned knobs, each method's in tuning order; a campaign tunes those it names
(:data:`CAMPAIGNS`)."""


@dataclass(frozen=True)
class Campaign:
    """A comparison tuned by the rule: the methods it tunes (keys of :data:`RULE`), where its
    sweeps and its comparison go, and at which budgets (preset names or simulated seconds, as
    ``--budget`` takes them)."""

    folder: str
    """The campaign's folder, relative to the repository's root; each method's sweep goes to
    ``FOLDER/sweep-<optimiser>``."""
    methods: tuple[str, ...]
    budget: str
    """The comparison's budget."""
    sweep_budget: str
    sweep_budget_why: str
    """Why the sweeps run at :attr:`sweep_budget`."""

    def __post_init__(self) -> None:
        unknown = [m for m in self.methods if m not in RULE]
        if unknown:
            raise ValueError(f"campaign {self.folder}: no rule for {', '.join(unknown)}; methods with one: "
                             f"{', '.join(RULE)}")

    def sweep_folder(self, entry: str) -> str:
        """Where ``entry``'s sweep goes: ``FOLDER/sweep-<optimiser>`` (the preset left out)."""
        return f"{self.folder}/sweep-{entry.split(':')[0]}"

    def sweep_args(self, entry: str) -> list[str]:
        """The ``humanoid-crawl sweep`` arguments of ``entry``'s tuning for this campaign."""
        if entry not in self.methods:
            raise ValueError(f"campaign {self.folder} tunes {', '.join(self.methods)}; got {entry!r}")
        return RULE[entry].sweep_args(self.sweep_folder(entry), self.sweep_budget)

    def compare_args(self) -> list[str]:
        """The ``humanoid-crawl compare`` arguments of the campaign's comparison, at the tuned settings."""
        return ["compare", *self.methods, "--budget", self.budget, "--seeds", str(VERDICT_SEEDS),
                "--config", f"{self.folder}/tuned.toml", "--out", self.folder]


CAMPAIGNS: dict[str, Campaign] = {
    "paper-budget-v2": Campaign(
        "experiments/paper-budget-v2", ("ga:integral", "cma", "ppo"), "paper", SWEEP_BUDGET,
        "the second edition's rule (issue 46): quick, a seventh of the comparison's budget, what a sweep of 18 "
        "to 46 runs can afford"),
    "sample-efficiency": Campaign(
        "experiments/sample-efficiency", ("ga:integral", "cma", "ppo", "sac"), "12000", "12000",
        "the comparison's own budget: a setting's worth depends on the budget it is given (SAC's learning rate "
        "decays to 0 over it; CMA-ES's step size and the GA's mutation trade exploration for generations), and the "
        "comparison asks what each method reaches at 12,000 s, so it is tuned for 12,000 s; quick (30,000 s) "
        "would also cost SAC 5.2 hours a sweep run instead of 2.1 at the slowest SAC rate measured here"),
}
"""The campaigns tuned by the rule, by name: paper-budget-v2 tunes exactly its three methods at
``quick``; sample-efficiency (issue 47) its four at its own 12,000 simulated s."""
