"""The plugin contract: the problem every optimiser is judged on (:mod:`.problem`: Problem,
Budget, EpisodeResult, the fitnesses), what a controller is (:mod:`.controllers`), the optimiser
shapes and their configs (:mod:`.plugin`: AskTellOptimizer, Trainer, TrainingContext,
PluginError), what a trainer offers the bench (:mod:`.bench_plan`; its phases timed:
:mod:`.timed_methods`), optimisers by name
(:mod:`.registry`) and a trainer's charged environments (:mod:`.charging`); what reinforcement-learning
trainers share: a policy's observation statistics (:mod:`.observation_normalizer`), the policy as a
controller (:mod:`.policy_controller`) and its plain
files beside ``best.json`` (:mod:`.policy_files`), an SB3 model trained within the budget
(:mod:`.sb3_budget`) and its update's gradient step compiled (:mod:`.compiled_step`).

Imports only :mod:`optimizers.common.storage`."""
