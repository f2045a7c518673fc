"""Task families: the three built-in ones, and a family loaded from a module outside the package.

A family is one module that declares, in plain data and jitted generic functions
(:mod:`plasticrl.kernels.simd.generic`'s vocabulary, compiled for a float64 and for a lane vector):

* ``STATE_NAMES``: the state variables (a row of at most :data:`MAX_STATE` floats);
* ``PARAM_NAMES``: the physics constants (a params row; one of them is ``n_actions``);
* ``reset(state, params)``: the start state into a float row;
* ``step(state, action, params, z=0.0, mc=0)``: one decision, ``(reward, terminal)``;
* optionally ``OBS_NAMES`` and ``observable(state, i, z=0.0, mc=0)``: the observable variables, when they
  are not the state variables themselves (the value of observable ``i``; the task's ``observation``
  keys then name these); ``CHOICES`` (a constant's allowed values); ``bounds(col)`` (Python: the
  ``(low, high)`` of every observable over the params columns ``col[name]``, for the gymnasium wrapper's
  observation space; unbounded without it).

A task config names its family in ``task.family``: a built-in name (``mountain_car``, ``acrobot``,
``cart_pole``) or a dotted module path (``pendulum_family``, ``mypkg.families.pendulum``), importable from
``PYTHONPATH`` or found in a config folder given to the CLI / :func:`plasticrl.config.compose` (the
``--config-dir`` itself, or the folder holding it). Anything else, or a module missing a piece, is a
one-line :class:`~plasticrl.errors.ConfigError` of ``task.family``.

How the kernels reach an outside family. The kernels take the family as a value: an int for a built-in
family (dispatched on in :mod:`plasticrl.kernels.envs.core`, as before), a :class:`FamilyHandle` for an outside
one. numba types a handle as :class:`FamilyType`, whose name carries the module's name and a digest of its
source file, and :mod:`plasticrl.kernels.envs.core` resolves ``env_step`` etc. on that type to the module's own
functions at compile time: every kernel (scalar, lanes, SARSA) gets a specialisation of its own for the
family, with no per-step indirection. numba's on-disk cache keys a kernel on its argument types, so an
edit of the family's file changes the digest and recompiles instead of serving stale dynamics (the cache
does not see edits of other modules the family's file imports).
"""

import hashlib
import importlib
import importlib.machinery
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

from numba import types
from numba.core.imputils import lower_constant
from numba.extending import NativeValue, models, register_model, typeof_impl, unbox

from plasticrl.errors import ConfigError
from plasticrl.kernels.envs import acrobot, cart_pole, mountain_car

MOUNTAIN_CAR, ACROBOT, CART_POLE = 0, 1, 2
MAX_STATE = 4  # the longest state row a family may declare
#: the built-in families: name -> (family id, module)
BUILTIN = {
    "mountain_car": (MOUNTAIN_CAR, mountain_car),
    "acrobot": (ACROBOT, acrobot),
    "cart_pole": (CART_POLE, cart_pole),
}

_SEARCH: list[str] = []  # config folders whose families can be found (add_search_dir)


class FamilyHandle:
    """An outside family as the kernels receive it: its module's name, source file and source digest.

    Hashable and picklable (a Ray worker or a second process re-imports the module by name, else from
    ``path``). numba types it as :class:`FamilyType`; at run time it carries no data."""

    __slots__ = ("name", "path", "digest")

    def __init__(self, name: str, path: str, digest: str):
        self.name, self.path, self.digest = str(name), str(path), str(digest)

    def __reduce__(self):
        return (type(self), (self.name, self.path, self.digest))

    def __eq__(self, other):
        return type(other) is type(self) and (self.name, self.digest) == (other.name, other.digest)

    def __hash__(self):
        return hash((type(self).__name__, self.name, self.digest))

    def __repr__(self):
        return f"{type(self).__name__}({self.name!r}, digest {self.digest})"

    @property
    def module(self) -> ModuleType:
        return _module_at(self.name, self.path)


class HandleType(types.Type):
    """numba's type of a module handle: one per module and source digest (the cache's key), named ``kind(name@digest)``."""

    kind = "Module"

    def __init__(self, name: str, path: str, digest: str):
        self.module_name, self.path, self.digest = name, path, digest
        super().__init__(name=f"{self.kind}({name}@{digest})")

    @property
    def module(self) -> ModuleType:
        return _module_at(self.module_name, self.path)


class FamilyType(HandleType):
    """numba's type of a :class:`FamilyHandle`."""

    kind = "Family"


def register_handle(handle_cls, type_cls) -> None:
    """numba's view of a module handle (a family's, a rule form's): ``type_cls(name, path, digest)`` its type, no data
    at run time, whether captured by a kernel's closure (a constant) or passed in (unboxed)."""
    typeof_impl.register(handle_cls)(lambda val, c: type_cls(val.name, val.path, val.digest))
    register_model(type_cls)(models.OpaqueModel)
    lower_constant(type_cls)(lambda context, builder, ty, pyval: context.get_dummy_value())
    unbox(type_cls)(lambda typ, obj, c: NativeValue(c.context.get_dummy_value()))


register_handle(FamilyHandle, FamilyType)


def add_search_dir(config_dir) -> None:
    """Let families be found in ``config_dir`` and in the folder holding it (the CLI's ``--config-dir``)."""
    d = Path(config_dir).resolve()
    for p in (str(d), str(d.parent)):
        if p not in _SEARCH:
            _SEARCH.append(p)


def _digest(path: str) -> str:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return "nosource"


def _module_at(name: str, path: str | None = None) -> ModuleType:
    """The module ``name``: already imported, importable from ``sys.path``, or in a search folder (or at ``path``)."""
    if name in sys.modules:
        return sys.modules[name]
    top = name.split(".")[0]
    try:
        if importlib.util.find_spec(top) is not None:
            return importlib.import_module(name)
    except (ImportError, ValueError):
        pass
    dirs = list(_SEARCH) + ([str(Path(path).parent)] if path and "." not in name else [])
    spec = importlib.machinery.PathFinder.find_spec(top, dirs)
    if spec is None or spec.loader is None:
        raise ModuleNotFoundError(f"No module named {top!r}", name=top)
    module = importlib.util.module_from_spec(spec)
    sys.modules[top] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(top, None)
        raise
    return importlib.import_module(name) if name != top else module


def _is_jitted(f) -> bool:
    from numba.core.dispatcher import Dispatcher

    return isinstance(f, Dispatcher)


def outside_module(name, key: str, kind: str, builtin=()) -> ModuleType:
    """The user's module ``name`` (a dotted path) that ``key`` names, found as a task family is: already imported,
    on ``PYTHONPATH``, or beside a config folder (:func:`add_search_dir`). ``kind`` words the error ("family",
    "optimizer"); ``builtin`` lists the built-in choices it names beside. Any failure is one :class:`ConfigError`."""
    known = f"not a built-in one ({', '.join(builtin)})" if builtin else "not a module"
    if not isinstance(name, str) or not name:
        raise ConfigError(key, f"must be a {kind} name or a dotted module path, got {name!r}")
    if not all(part.isidentifier() for part in name.split(".")):
        raise ConfigError(key, f"unknown {kind} {name!r}: {known} nor a dotted module path")
    try:
        return _module_at(name)
    except ModuleNotFoundError as err:
        where = ", ".join(_SEARCH) or "no config folder given"
        raise ConfigError(key, f"unknown {kind} {name!r}: {known}, and no module "
                               f"{err.name!r} on PYTHONPATH or in the config folders ({where})") from None
    except Exception as err:  # the module itself fails to import
        first = (str(err).strip().splitlines() or [""])[0]
        raise ConfigError(key, f"the {kind} module {name!r} fails to import: {type(err).__name__}: {first}") from None


def load_family(name) -> tuple:
    """``(family id, module)`` of the family ``name`` (``task.family``): an int id for a built-in family, a
    :class:`FamilyHandle` for an outside one, whose module is checked here; raises :class:`ConfigError`."""
    if isinstance(name, str) and name in BUILTIN:
        return BUILTIN[name]
    module = outside_module(name, "task.family", "family", tuple(BUILTIN))
    check_module(name, module)
    path = getattr(module, "__file__", None) or ""
    return FamilyHandle(name, path, _digest(path)), module


def _names(module, attr: str, name: str) -> tuple:
    v = getattr(module, attr, None)
    if not isinstance(v, (tuple, list)) or not v or not all(isinstance(s, str) and s for s in v) or len(set(v)) != len(v):
        raise ConfigError("task.family", f"family module {name!r}: {attr} must be a non-empty tuple of distinct names, got {v!r}")
    return tuple(v)


def check_module(name: str, module: ModuleType) -> None:
    """The pieces an outside family must declare (the module doc); the first one missing is the error."""
    states = _names(module, "STATE_NAMES", name)
    if len(states) > MAX_STATE:
        raise ConfigError("task.family", f"family module {name!r}: at most {MAX_STATE} state variables, got {len(states)}")
    params = _names(module, "PARAM_NAMES", name)
    if "n_actions" not in params:
        raise ConfigError("task.family", f"family module {name!r}: PARAM_NAMES must include 'n_actions'")
    fns = ["reset", "step"]
    if hasattr(module, "OBS_NAMES") or hasattr(module, "observable"):
        _names(module, "OBS_NAMES", name)
        fns.append("observable")
    for fn in fns:
        if not _is_jitted(getattr(module, fn, None)):
            raise ConfigError("task.family", f"family module {name!r}: {fn} must be a numba @njit function, "
                                             f"got {type(getattr(module, fn, None)).__name__}")
    choices = getattr(module, "CHOICES", {})
    if not isinstance(choices, dict) or not set(choices) <= set(params):
        raise ConfigError("task.family", f"family module {name!r}: CHOICES must map names of PARAM_NAMES to allowed values")
    if hasattr(module, "bounds") and not callable(module.bounds):
        raise ConfigError("task.family", f"family module {name!r}: bounds must be a function of the params columns")


def obs_names(module) -> tuple:
    """The observable variables of a family: ``OBS_NAMES``, or its state variables."""
    return tuple(getattr(module, "OBS_NAMES", module.STATE_NAMES))
