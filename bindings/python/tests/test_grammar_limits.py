"""The grammars' limits hold from Python as in Rust: long chains are linear
(no recursion, no stack overflow), nesting is accepted to its limit and
refused beyond it with a typed exception that says where, never a crash.
Failures print no formula (a failing `pytest.raises` would echo megabytes)."""

import subprocess
import sys
from pathlib import Path

import pytest

import panelshield as ps

# panelshield_ir::MAX_PROP_DEPTH and panelshield_ltl::MAX_DEPTH.
MAX_PROP_DEPTH = 128
MAX_LTL_DEPTH = 256

VFD_TOML = Path(__file__).resolve().parents[3] / "panelshield-ir" / "panels" / "vfd.toml"


def test_a_long_goal_chain_is_linear(vfd):
    # 200 000 operands, true at cold_start (the main power is off): the
    # goal already holds, so the loop accepts the empty plan.
    goal = " & ".join(["!main_power"] * 200_000)
    out = ps.repair(vfd, snapshot="cold_start", goal=goal)
    assert out.safe


def test_goal_nesting_to_the_limit_and_beyond(vfd):
    # Each `(` and the `!` is one level.
    at = lambda d: "(" * (d - 1) + "!main_power" + ")" * (d - 1)  # noqa: E731
    assert ps.repair(vfd, snapshot="cold_start", goal=at(MAX_PROP_DEPTH)).safe
    with pytest.raises(ps.PanelShieldError, match="nested deeper than"):
        ps.repair(vfd, snapshot="cold_start", goal=at(MAX_PROP_DEPTH + 1))
    with pytest.raises(ps.PanelShieldError, match="nested deeper than"):
        ps.repair(vfd, snapshot="cold_start", goal="!" * 1_000_000 + "main_power")


def with_atom(name, definition):
    """The VFD spec with one more derived atom, before `moving`."""
    text = VFD_TOML.read_text()
    anchor = '[[atom]]\nname = "moving"'
    assert anchor in text
    return text.replace(anchor, f'[[atom]]\nname = "{name}"\ndef = "{definition}"\n\n{anchor}', 1)


def test_a_derived_atom_with_a_long_chain_loads():
    spec = with_atom("any_of_many", " | ".join(["main_power"] * 40_000))
    panel = ps.Panel.from_toml(spec, "vfd-long.toml")
    assert panel.name == "vfd"


def test_spec_nesting_beyond_the_limit_is_a_located_spec_error():
    deep = "(" * (MAX_PROP_DEPTH + 1) + "main_power" + ")" * (MAX_PROP_DEPTH + 1)
    spec = with_atom("too_deep", deep)
    with pytest.raises(ps.SpecError) as ei:
        ps.Panel.from_toml(spec, "vfd-deep.toml")
    assert ei.value.file == "vfd-deep.toml" and ei.value.line is not None
    assert "nested deeper than" in str(ei.value)


def test_ltl_nesting_to_the_limit_and_beyond():
    trace = [{"p": True}]
    f = "!" * (MAX_LTL_DEPTH - 1) + "p"
    ps.ltl.check(f, trace)
    with pytest.raises(ps.LtlError, match="nested deeper than") as ei:
        ps.ltl.check("(" * (MAX_LTL_DEPTH + 1) + "p" + ")" * (MAX_LTL_DEPTH + 1), trace)
    assert ei.value.span is not None
    with pytest.raises(ps.LtlError):
        ps.ltl.check("!" * 1_000_000 + "p", trace)


def test_ltl_chains_to_the_limit_and_beyond():
    # An LTL chain is capped by the syntax tree's depth (1024, each operand
    # one level), with the column; the proposition grammar's chains are not.
    trace = [{"p": True}, {"p": True}]
    assert ps.ltl.check(" & ".join(["p"] * 1000), trace).satisfied
    with pytest.raises(ps.LtlError, match="formula too deep") as ei:
        ps.ltl.check(" & ".join(["p"] * 2000), trace)
    assert ei.value.span is not None


def test_beyond_the_limits_in_a_fresh_interpreter_never_crashes():
    code = (
        "import panelshield as ps\n"
        "vfd = ps.Panel.builtin('vfd')\n"
        "for g in ['(' * 10**6 + 'ready', '!' * 10**6 + 'ready', ' & '.join(['!main_power'] * 300000)]:\n"
        "    try:\n"
        "        ps.repair(vfd, snapshot='cold_start', goal=g, max_iters=1)\n"
        "    except ps.PanelShieldError:\n"
        "        pass\n"
        "for f in ['(' * 10**6 + 'p', 'G F ' * 10**5 + 'p']:\n"
        "    try:\n"
        "        ps.ltl.check(f, [{'p': True}])\n"
        "    except ps.PanelShieldError:\n"
        "        pass\n"
        "print('done')\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "done"


# panelshield_ir::MAX_PLAN_STEPS
MAX_PLAN_STEPS = 10_000


def test_plans_hold_at_most_max_plan_steps(shield):
    wait = {"primitive": "wait", "seconds": 0.1}
    assert shield.verify({"steps": [wait] * MAX_PLAN_STEPS}, "cold_start").safe
    for steps in ([wait] * (MAX_PLAN_STEPS + 1), [wait] * (10 * MAX_PLAN_STEPS)):
        with pytest.raises(ps.PlanError) as e:
            shield.verify({"steps": steps}, "cold_start")
        assert f"more than MAX_PLAN_STEPS = {MAX_PLAN_STEPS}" in str(e.value)
        with pytest.raises(ps.PlanError):
            ps.Plan({"steps": steps})
