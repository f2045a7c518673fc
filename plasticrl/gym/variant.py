"""A body the rule never trained on: ``task.variant`` changes a MuJoCo env's model when the env is made (issue 35).

``task.variant`` maps a field to ``{name: factor}``, names as the model's XML gives them:

* ``body_mass``: the body's mass and its inertia scaled by ``factor`` (the same density, a heavier body:
  ``+task.variant.body_mass.torso=2``);
* ``actuator_gear``: the actuator's gear scaled by ``factor``; 0 disables it (HebbianMetaLearning's damaged leg:
  ``+task.variant.actuator_gear.bthigh=0``).

The change is made on ``env.unwrapped.model`` right after ``gymnasium.make``, before the first reset, in every env
of the run (training's, validation's and the test's, whoever makes it). A name the model lacks, a field not in
:data:`FIELDS`, a factor below 0 or an env that is not MuJoCo's is a one-line error naming ``task.variant``.
"""

from __future__ import annotations

import math

from plasticrl.errors import ConfigError, require

FIELDS = ("body_mass", "actuator_gear")
_KIND = {"body_mass": "body", "actuator_gear": "actuator"}


def parse_variant(value, key: str = "task.variant") -> tuple:
    """``((field, ((name, factor), ...)), ...)``, sorted, from the config's mapping (None or {}: no variant)."""
    if value is None:
        return ()
    require(isinstance(value, dict), key, f"must be a mapping of {list(FIELDS)} to {{name: factor}}, got {value!r}")
    out = []
    for field in sorted(value):
        require(field in FIELDS, f"{key}.{field}", f"is not a field a variant changes; one of {list(FIELDS)}")
        names = value[field]
        require(isinstance(names, dict) and names, f"{key}.{field}", f"must map a name of the model to a factor, got {names!r}")
        pairs = []
        for name in sorted(names):
            f = names[name]
            ok = isinstance(f, (int, float)) and not isinstance(f, bool) and math.isfinite(f) and f >= 0
            require(ok, f"{key}.{field}.{name}", f"must be a finite factor >= 0, got {f!r}")
            pairs.append((str(name), float(f)))
        out.append((field, tuple(pairs)))
    return tuple(out)


def apply_variant(env, variant: tuple, key: str = "task.variant") -> None:
    """Change ``env``'s MuJoCo model in place as ``variant`` says."""
    model = getattr(env.unwrapped, "model", None)
    require(model is not None and hasattr(model, "body_mass"), key,
            f"changes a MuJoCo model; {env.unwrapped.__class__.__name__} has none")
    for field, pairs in variant:
        kind = _KIND[field]
        for name, f in pairs:
            try:
                i = getattr(model, kind)(name).id
            except KeyError:
                count = model.nbody if kind == "body" else model.nu
                names = [getattr(model, kind)(k).name for k in range(count)]
                raise ConfigError(f"{key}.{field}.{name}", f"the model has no {kind} {name!r}; its {kind}s: {names}") from None
            if field == "body_mass":
                model.body_mass[i] *= f
                model.body_inertia[i] *= f
            else:
                model.actuator_gear[i] *= f
