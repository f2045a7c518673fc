"""plasticrl: evolved nonlinear local reinforcement-learning rules, reproduced in numba.

The Python API (the CLI uses the same functions)::

    import plasticrl
    task = plasticrl.make_task("acrobot")                      # a Task (arrays for the kernels)
    run = plasticrl.evolve("acrobot", trials=1, generations=5)  # evolution table, rules, test table
    df = plasticrl.test_rule(run.rules["rule_final"], "acrobot", trials=5, episodes=100)
    agent = plasticrl.PlasticAgent(run.rules["rule_final"], env.observation_space, env.action_space)  # one's own loop

Importing the package also registers the gymnasium environments (``plasticrl/Acrobot-v0`` ...) when
gymnasium is installed (:mod:`plasticrl.gym.envs`).
"""

from plasticrl.runtime import kernel_cache as _kernel_cache
from plasticrl.runtime.kernel_cache import kernel_cache_dir

__version__ = "0.1.0"
__all__ = ["PlasticAgent", "evolve", "kernel_cache_dir", "load_rule", "make_task", "test_rule", "__version__"]


def _help_only() -> bool:
    """The console script asked only for ``--help`` (plasticrl.cli answers it from the config files): no kernel
    cache, no gymnasium registration, so the answer comes before numba would have loaded."""
    import sys

    return sys.argv[0].rsplit("/", 1)[-1] == "plasticrl" and sys.argv[1:] in (["--help"], ["-h"])


if not _help_only():
    _kernel_cache.install()

_API = ("evolve", "make_task", "test_rule", "compose_job")


def __getattr__(name):  # the API on first use: `import plasticrl` stays light
    if name in _API:
        from plasticrl import api

        return getattr(api, name)
    if name == "load_rule":  # a published rule (zoo:<task>/<reading>/s<seed>) or a rule file's weights
        from plasticrl.zoo import load_rule

        return load_rule
    if name == "PlasticAgent":  # an evolved rule in one's own loop (plasticrl.gym.plastic_agent)
        from plasticrl.gym.plastic_agent import PlasticAgent

        return PlasticAgent
    raise AttributeError(f"module 'plasticrl' has no attribute {name!r}")


def _register_gym() -> None:
    try:
        from plasticrl.gym.envs import register_envs
    except ImportError:  # the module is optional
        return
    register_envs()


if not _help_only():
    _register_gym()
