"""The former name of :mod:`optimizers.ppo.compiled_update`, kept for the scripts and notebooks that
import it: ``import optimizers.ppo_update`` gives that very module (one module object under two
names, so a name set on one is set on the other)."""

import sys

from optimizers.ppo import compiled_update

sys.modules[__name__] = compiled_update
