"""The ``plasticrl`` command: Hydra composes ``conf/``, :mod:`plasticrl.experiment` runs the job.

Examples::

    plasticrl agent=rule agent.weights=paper task=acrobot      # test Table 4's acrobot rule
    plasticrl task=acrobot optimizer=cosyne rule=eq2 seed=3    # evolve, then test (the paper's protocol)
    plasticrl agent=sarsa task=mountain_car observability=full # the SARSA(lambda) baseline
    plasticrl -m task=mountain_car,acrobot seed=0,1            # a sweep (hydra/launcher=joblib for parallel)

Bad settings are reported on one line (``plasticrl: error: <key>: <what is allowed>``) with exit
status 2, before anything is written.
"""

import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from .errors import ConfigError

CONF_DIR = str((Path(__file__).resolve().parent.parent / "conf"))
GROUPS = ("task", "agent", "optimizer", "rule", "experiment")

if not OmegaConf.has_resolver("dirname"):
    OmegaConf.register_new_resolver("dirname", lambda s: s.replace("/", "_") if s else "default")


def fail(message: str) -> "NoReturn":  # noqa: F821
    print(f"plasticrl: error: {message}", file=sys.stderr)
    sys.exit(2)


def _options(group: str) -> list[str]:
    return sorted(p.stem for p in (Path(CONF_DIR) / group).glob("*.yaml"))


def precheck(argv: list[str]) -> None:
    """Check the command line before Hydra creates any directory.

    Group choices must name a file in ``conf/<group>/``; without ``-m`` the whole config is composed and
    validated (the job is prepared but not run), so every bad setting fails here, on one line.
    """
    multirun = any(a in ("-m", "--multirun") for a in argv)
    overrides = [a for a in argv if not a.startswith("-")]
    for o in overrides:
        key, _, value = o.partition("=")
        key = key.lstrip("+~")
        if key in GROUPS:
            allowed = _options(key)
            for v in value.split(","):
                if v and v not in allowed:
                    fail(f"{key}: unknown choice {v!r}; allowed: {', '.join(allowed)}")
    if multirun or any(a in ("--help", "-h", "--hydra-help", "--cfg", "-c", "--info", "-i") for a in argv):
        return
    from hydra import compose, initialize_config_dir

    from .experiment import prepare

    try:
        with initialize_config_dir(config_dir=CONF_DIR, version_base=None):
            cfg = compose("config", overrides=[o for o in overrides if not o.startswith(("hydra.", "hydra/"))])
    except Exception as err:  # Hydra's override and composition errors are multi-line
        fail(str(err).strip().splitlines()[0])
    try:
        prepare(cfg)
    except ConfigError as err:
        fail(str(err))


@hydra.main(config_path=CONF_DIR, config_name="config", version_base=None)
def _app(cfg: DictConfig) -> None:
    from .experiment import prepare, set_threads

    try:
        job = prepare(cfg)
    except ConfigError as err:
        fail(str(err))
    set_threads(cfg)
    out = Path(HydraConfig.get().runtime.output_dir)
    try:
        lines = job.run(out)
    except ConfigError as err:  # found only while running, e.g. a checkpoint of other settings
        fail(str(err))
    for line in lines:
        print(line)


def main() -> None:
    precheck(sys.argv[1:])
    _app()


if __name__ == "__main__":
    main()
