"""Bad input raises typed exceptions (subclasses of PanelShieldError, a
ValueError) and never crashes the interpreter."""

import json
import subprocess
import sys

import pytest

import panelshield as ps

SELECTOR = {"primitive": "selector", "control": "direction_selector", "position": "OFF"}


@pytest.mark.parametrize(
    "plan,match",
    [
        ([{"primitive": "teleport", "control": "x"}], "teleport"),
        ([{**SELECTOR, "positon": "OFF"}], "positon"),
        ([{"primitive": "set_point", "control": "speed_knob", "value": float("nan"), "unit": "Hz"}], "finite"),
        ([{"primitive": "set_point", "control": "speed_knob", "value": float("inf"), "unit": "Hz"}], "finite"),
        ([{"primitive": "wait", "seconds": -1.0}], "step 1"),
        ([{"primitive": "wait", "seconds": "soon"}], "string"),
        ([SELECTOR, 3], "3"),
        ([{"primitive": "wait", "seconds": object()}], "object"),
        ([{1: "x"}], "keys"),
        (3.5, "float"),
        (None, "NoneType"),
        ("{not json", "line 1"),
        ({"stepz": []}, "stepz"),
        ([{"primitive": "wait", "seconds": 10 ** 30}], "range"),
    ],
)
def test_malformed_plans_raise_plan_error(shield, plan, match):
    with pytest.raises(ps.PlanError, match=match) as ei:
        shield.verify(plan, "cold_start")
    assert isinstance(ei.value, ps.PanelShieldError) and isinstance(ei.value, ValueError)


def test_plan_json_errors_have_line_and_column(shield):
    text = '{"steps": [\n  {"primitive": "selector", "control": "x", "positon": "OFF"}]}'
    with pytest.raises(ps.PlanError) as ei:
        shield.verify(text, "cold_start")
    assert ei.value.line == 2 and ei.value.column > 1


def test_steps_the_panel_has_no_semantics_for(shield):
    plan = [SELECTOR, {"primitive": "selector", "control": "direction_selector", "position": "UP"},
            {"primitive": "mode_switch", "control": "no_such_switch", "mode": "ON"}]
    with pytest.raises(ps.PlanError) as ei:
        shield.verify(plan, "cold_start")
    idx = [e["index"] for e in ei.value.errors]
    assert idx == [2, 3] and "UP" in ei.value.errors[0]["message"]


def test_cyclic_and_deep_values_do_not_crash(shield):
    a = []
    a.append(a)
    with pytest.raises(ps.PlanError, match="deeper"):
        shield.verify(a, "cold_start")
    deep = [SELECTOR]
    for _ in range(200):
        deep = [deep]
    with pytest.raises(ps.PlanError):
        shield.verify(deep, "cold_start")
    d = {}
    d["steps"] = [d]
    with pytest.raises(ps.PlanError):
        shield.verify(d, "cold_start")


@pytest.mark.parametrize(
    "snap,match",
    [
        ("nowhere", "cold_start"),
        ({"bitz": {}}, "bitz"),
        ({"readings": {"speed_hz": "fast"}}, "snapshot"),
        ({"bits": {"main_power": float("nan")}}, "finite"),
        (42, "int"),
        ([], "list"),
    ],
)
def test_bad_snapshots_raise_snapshot_error(shield, snap, match):
    with pytest.raises(ps.SnapshotError, match=match):
        shield.verify([SELECTOR], snap)


def test_snapshot_of_another_panel_or_wrong_type(shield, vfd):
    with pytest.raises(ps.SnapshotError):
        shield.verify([SELECTOR], {**vfd.snapshots["cold_start"], "panel": "hcu"})
    with pytest.raises(ps.SnapshotError):
        shield.verify([SELECTOR], {"states": {"direction": 3}})
    with pytest.raises(ps.SnapshotError):
        ps.Snapshot([1, 2])
    with pytest.raises(ps.SnapshotError):
        ps.Snapshot.from_json("{")


def test_plan_objects_validate_on_construction():
    with pytest.raises(ps.PlanError):
        ps.Plan({"primitive": "wait", "seconds": 1.0})
    with pytest.raises(ps.PlanError):
        ps.Plan([{"primitive": "wait"}])
    p = ps.Plan([SELECTOR], rationale="why")
    assert len(p) == 1 and p.rationale == "why" and p.steps == [SELECTOR]
    assert json.loads(p.to_json()) == p.to_dict() == {"steps": [SELECTOR], "rationale": "why"}
    assert p == ps.Plan.from_json(p.to_json())
    with pytest.raises(ps.PanelShieldError):
        p.apply_edit({"op": "delete", "at": 5})
    # Ω's positions are 1-based step numbers: step 0 does not exist, step 1
    # is the first, len + 1 appends.
    with pytest.raises(ps.PanelShieldError, match="outside the plan"):
        p.apply_edit({"op": "delete", "at": 0})
    assert len(p.apply_edit({"op": "delete", "at": 1})) == 0
    fwd = dict(SELECTOR, position="FWD")
    assert p.apply_edit({"op": "insert", "at": 2, "steps": [fwd]}).steps == [SELECTOR, fwd]
    assert p.apply_edit({"op": "insert", "at": 1, "steps": [fwd]}).steps == [fwd, SELECTOR]
    with pytest.raises(ps.PanelShieldError):
        p.apply_edit({"op": "explode"})


def test_shield_arguments(vfd):
    with pytest.raises(ps.RobotError):
        ps.Shield(vfd, reach="ur5")
    with pytest.raises(TypeError):
        ps.Shield("vfd")


def test_garbage_in_a_fresh_interpreter_never_crashes():
    """Many malformed calls in a subprocess: it must exit normally."""
    code = r'''
import random, panelshield as ps
rng = random.Random(1)
vals = [None, 0, -1, 1.5, float("nan"), "", "x", [], {}, [[]], [{}], {"steps": 1},
        {"steps": [{}]}, b"bytes", object(), (1, 2), {"primitive": None}, [None] * 3]
vfd = ps.Panel.builtin("vfd"); sh = ps.Shield(vfd, reach=None)
n = 0
for _ in range(400):
    a, b = rng.choice(vals), rng.choice(vals + ["cold_start"])
    for f in (lambda: sh.verify(a, b), lambda: ps.ltl.check(str(a), b), lambda: ps.robot.ik("ur3", a, seed=b),
              lambda: ps.robot.fk(str(a), b), lambda: ps.Plan(a), lambda: ps.Snapshot(a),
              lambda: ps.ltl.Monitor("G a").step(a), lambda: ps.Panel.from_toml(str(a))):
        try:
            f()
        except (ps.PanelShieldError, TypeError, OverflowError):
            n += 1
print("survived", n)
'''
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("survived")


def test_exception_attributes(shield):
    with pytest.raises(ps.SnapshotError) as ei:
        shield.verify([SELECTOR], "nowhere")
    assert ei.value.errors and "cold_start" in ei.value.errors[0]
    assert ei.value.message == str(ei.value)
    with pytest.raises(ps.PlanError) as ei:
        shield.verify([{"primitive": "teleport"}], "cold_start")
    assert ei.value.line is None and ei.value.errors == [] and "teleport" in ei.value.message
