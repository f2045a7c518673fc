"""Hostile command lines (hypothesis): override lists drawn from the real config keys and hostile values.

Every one must pass the CLI's check (then the run would start) or end with the one-line
``plasticrl: error: <key>: <what is allowed>`` and status 2: never a traceback, never status 1. The
property runs in process against the CLI's own check (:func:`plasticrl.cli.precheck`: it composes and
prepares every job, and runs none), so no budget that passes is ever simulated; a handful of command
lines also go through the real command in a subprocess. ``-m slow`` runs a bigger fuzz.
"""

import contextlib
import io
import re

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from omegaconf import DictConfig

from plasticrl.cli import precheck
from plasticrl.config import compose, options

from .conftest import plasticrl


def _keys(node, prefix=""):
    """Every key of a composed config: the leaves and the nodes above them."""
    out = []
    for k, v in node.items_ex(resolve=False) if isinstance(node, DictConfig) else []:
        key = f"{prefix}{k}"
        out.append(key)
        if isinstance(v, DictConfig):
            out += _keys(v, key + ".")
    return out


GROUP_CHOICES = [f"{g}={o}" for g in ("agent", "task", "optimizer", "rule") for o in options(g)] + \
                [f"+reading={o}" for o in options("reading")]
_BASES = [[], ["agent=rule", "agent.weights=paper"], ["agent=sarsa"], ["agent=reproduce"], ["task=ns_mountain_car"],
          ["task=cart_pole"], ["rule=eq1"], ["optimizer=cma_cosyne"]]
KEYS = sorted({k for base in _BASES for k in _keys(compose(base))})

HOSTILE = ["-1", "0", "-0", "1", "2", "0.5", "-0.5", "nan", "-nan", "inf", "-inf", "1e308", "-1e308", "1e400",
           "99999999999999999999999", "''", "", "' '", "[]", "[1,2]", "[[1]]", "[a,b]", "{}", "{a: 1}", "null", "true",
           "false", "abc", "'1'", "/etc/passwd", "/", "../../outside", "/nonexistent/x.json", "~", "$HOME", "${oops}",
           "${task}", "[", "'", "\"", "a=b", "a,b", "\\", "x" * 300, "é", "0x10", "1_000", "+1"]
VALUES = st.one_of(st.sampled_from(HOSTILE), st.integers(-10**25, 10**25).map(str),
                   st.floats(allow_nan=True, allow_infinity=True).map(repr))
OVERRIDE = st.one_of(
    st.tuples(st.sampled_from(KEYS), VALUES).map(lambda kv: f"{kv[0]}={kv[1]}"),
    st.sampled_from(KEYS).map(lambda k: f"~{k}"),
    st.tuples(st.sampled_from(KEYS), VALUES).map(lambda kv: f"+{kv[0]}={kv[1]}"),
    st.tuples(st.sampled_from(KEYS), VALUES).map(lambda kv: f"++{kv[0]}={kv[1]}"),
    st.sampled_from(GROUP_CHOICES),
)
COMMAND_LINES = st.lists(st.one_of(OVERRIDE, OVERRIDE, OVERRIDE, st.sampled_from(GROUP_CHOICES)), min_size=1, max_size=4)

#: ``plasticrl: error: <key>: <what is allowed>``; the key a config key (dotted), a group, or a file's path
ONE_LINE = re.compile(r"plasticrl: error: (?P<key>[A-Za-z_/+~.][\w./+~-]*): (?P<what>\S.*)")
SEEN = {"ok": 0, "refused": 0}


def check(argv: list[str]) -> None:
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            precheck(argv)
    except SystemExit as stop:
        assert stop.code == 2, (argv, stop.code, err.getvalue())
        lines = err.getvalue().strip().splitlines()
        assert len(lines) == 1, (argv, lines)
        m = ONE_LINE.fullmatch(lines[0])
        assert m, (argv, lines[0])
        assert m["key"] not in ("config", "command line"), (argv, lines[0])  # a key the user can find
        SEEN["refused"] += 1
        return
    assert err.getvalue() == "", (argv, err.getvalue())
    SEEN["ok"] += 1


FUZZ = settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck), database=None)


@FUZZ
@given(COMMAND_LINES)
def test_hostile_command_lines_pass_or_end_in_one_line_status_2(argv):
    check(argv)


@pytest.mark.slow
@settings(FUZZ, max_examples=1500, derandomize=False)
@given(COMMAND_LINES)
def test_hostile_command_lines_more(argv):
    check(argv)


KNOWN = [
    (["task.physics.n_actions=scalar"], "task.physics.n_actions: must be an integer >= 2, got 'scalar'"),
    (["task.max_steps=nan"], "task.max_steps: must be an integer >= 1, got nan"),
    (["task.physics=5"], "task.physics: a node of keys (force, gravity, "),
    (["policy=-1"], "policy: a node of keys (init_weight, argmax, "),  # found by the fuzz (was a traceback)
    (["++task.physics.mass_cart=-1", "~task.physics.mass_cart", "task=cart_pole"], "task.physics.mass_cart: is required"),
    (["++policy=-1"], "policy: a node of keys (init_weight, argmax, "),  # found by the fuzz (was a traceback)
    (["sarsa=-1"], "sarsa: unknown choice '-1'; allowed: acrobot, "),  # found by the fuzz (was keyed 'command line')
    (["policy.init_weight=abc"], "policy.init_weight: must be a finite number, got 'abc'"),
    (["seed=["], "seed: no viable alternative at input '['"),
    (["evaluation.trails=3"], "evaluation.trails: no such key; the keys of evaluation: trials, episodes, last"),
    (["task.fitness.last=${oops}"], "task.fitness.last: Interpolation key 'oops' not found"),
    (["agent=rule", "agent.weights=/etc/passwd"], "agent.weights: '/etc/passwd' is not a rule file"),
    (["reproduction=${oops}"], "reproduction: unknown choice '${oops}'; allowed: acrobot, "),  # found by the fuzz
]


@pytest.mark.parametrize("argv, message", KNOWN)
def test_known_hostile_command_lines_in_process(argv, message):
    err = io.StringIO()
    with pytest.raises(SystemExit) as stop, contextlib.redirect_stderr(err):
        precheck(argv)
    assert stop.value.code == 2 and err.getvalue().startswith(f"plasticrl: error: {message}"), err.getvalue()


@pytest.mark.parametrize("argv", [["task.physics.n_actions=scalar"], ["task.max_steps=inf", "agent=sarsa"],
                                  ["hydra.run.dir=/proc/plasticrl"], ["--config-dir", "/nonexistent", "task=mine"]])
def test_hostile_command_lines_on_the_real_command(argv, tmp_path, cli_env):
    res = plasticrl(*argv, *([] if any(a.startswith("hydra.run.dir") for a in argv) else [f"hydra.run.dir={tmp_path / 'r'}"]),
                    env=cli_env)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and ONE_LINE.fullmatch(lines[0]) and "Traceback" not in res.stderr, res.stderr
    assert not (tmp_path / "r").exists()
