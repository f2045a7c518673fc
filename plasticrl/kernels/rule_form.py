"""A rule form of one's own: one module, named in a rule YAML's ``form`` by its dotted path.

The module declares, in plain data and one jitted generic function (:mod:`plasticrl.kernels.simd.generic`'s
vocabulary, compiled for a float64 and for a lane vector, as a task family's ``step`` is):

* ``WEIGHT_NAMES``: the names of the genome's weights, in its order (its length is the genome's);
* ``synapse(pre, post, theta, r, w, y, z=0.0)``: the rule queried for one synapse, an ``@njit`` function
  (``plasticrl.kernels.simd.generic.per_step`` inlines it): ``pre`` and ``post`` are the synapse's pre- and
  post-synaptic activations, ``theta`` its weight, ``r`` the reward ``r_{t+1}``, ``w`` the genome (read its
  weights with ``ld(w, i, z)``) and ``y`` the rule's recurrent state, its output at the previous synapse (0
  after a ``rule.state_reset``). It returns the change, which is added to the synapse and becomes the
  state ``y`` of the next synapse: Section 2.2's one self-recurrent output, whatever the rule computes
  inside (:mod:`plasticrl.kernels.rule`'s ``squash`` is the paper's activation).

Every other reading is the paper's machinery around it, as for Eq. 3: the ordered asynchronous sweep over the
synapses (``policy.order``, ``policy.bias_position``), ``rule.state_reset``, ``rule.recurrent_pre``,
``rule.normalise``, the output layer, the tie-breaks; the scalar, lane and agent-step (``task=gym``) kernels and
the plain-Python oracle (:func:`plasticrl.oracle.reference.reference_trial`, which calls ``synapse``'s Python
function) all run it. It takes no look-ahead (Eq. 1/2's ``t+1`` inputs), no synchronous update and no deep
policy: those refuse it with a one-line error naming the key.

How the kernels reach it: as a task family's module does (:mod:`plasticrl.kernels.envs.family`). The kernels
receive a :class:`RuleFormHandle` where a built-in form is an int; numba types it as :class:`RuleFormType`,
whose name carries the module's name and its source digest, and ``rule_update`` resolves it to the module's
``synapse`` at compile time, so each kernel is specialised for the form, cached on disk under that digest.
A run's identity (its ``run_id``, its checkpoint's settings) holds the module's name, as a family's does, not its
source: edit the module and start a new run directory rather than resume one made before the edit.
"""

from plasticrl.errors import ConfigError
from plasticrl.kernels.envs.family import FamilyHandle, HandleType, _digest, _is_jitted, outside_module, register_handle

KEY = "rule.form"


class RuleFormHandle(FamilyHandle):
    """An outside rule form as the kernels receive it: its module's name, source file and source digest."""

    __slots__ = ()

    @property
    def weight_names(self) -> list:
        return list(self.module.WEIGHT_NAMES)


class RuleFormType(HandleType):
    """numba's type of a :class:`RuleFormHandle`: one per module and source digest (the cache's key)."""

    kind = "RuleForm"


register_handle(RuleFormHandle, RuleFormType)


def load_rule_form(name: str) -> RuleFormHandle:
    """The handle of the rule form module ``name`` (a dotted path), its pieces checked; one :class:`ConfigError`
    naming ``rule.form`` for anything missing."""
    module = outside_module(name, KEY, "rule form", ("0", "1", "2", "3", "4", "5"))
    names = getattr(module, "WEIGHT_NAMES", None)
    if not isinstance(names, (tuple, list)) or not names or not all(isinstance(s, str) and s for s in names) \
            or len(set(names)) != len(names):
        raise ConfigError(KEY, f"rule form module {name!r}: WEIGHT_NAMES must be a non-empty tuple of distinct names, "
                               f"got {names!r}")
    if not _is_jitted(getattr(module, "synapse", None)):
        raise ConfigError(KEY, f"rule form module {name!r}: synapse must be a numba @njit function "
                               f"(plasticrl.kernels.simd.generic.per_step), got {type(getattr(module, 'synapse', None)).__name__}")
    path = getattr(module, "__file__", None) or ""
    return RuleFormHandle(name, path, _digest(path))


def form_key(form):
    """A form as a rule file records it: a built-in form's int, an outside form's module name."""
    return form.name if isinstance(form, RuleFormHandle) else int(form)


def spec_switches(spec) -> tuple:
    """A :class:`~plasticrl.engine.simulate.KernelSpec`'s ``(FORM, ARGMAX, PRE, RESET, OUTPUT, UPDATE)`` as a kernel's
    closure captures them: ints, and an outside form's handle as it is (numba specialises on its type)."""
    form = spec[1] if isinstance(spec[1], RuleFormHandle) else int(spec[1])
    return (form, *(int(v) for v in spec[2:7]))
