"""A panel's own plan schema, checked with an independent validator (the
`jsonschema` package, Draft 2020-12): it is a valid schema, every reference
plan of the benchmark matches its panel's schema, and what the panel does
not have (a control, a position, a unit, a value out of range) does not.
The same schema as `panelshield spec plan-schema --panel P`."""

import json

import jsonschema
import pytest

import panelshield as ps
from conftest import REPO, run_cli

RECORDS = [
    json.loads(line)
    for line in (REPO / "panelshield-bench" / "data" / "instructions.jsonl").read_text().splitlines()
    if line.strip()
]


@pytest.mark.parametrize("name", ["vfd", "pms", "hcu"])
def test_every_reference_plan_matches_its_panels_schema(name):
    schema = ps.Panel.builtin(name).plan_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    v = jsonschema.Draft202012Validator(schema)
    plans = [r["reference_plan"] for r in RECORDS if r["panel"] == name]
    assert len(plans) == 100
    for plan in plans:
        v.validate(plan)


def test_what_the_panel_does_not_have_does_not_match():
    shield = ps.Shield(ps.Panel.builtin("vfd"))
    v = jsonschema.Draft202012Validator(ps.Panel.builtin("vfd").plan_schema())
    assert v.is_valid({"steps": [{"primitive": "set_point", "control": "speed_knob", "value": 20.0, "unit": "Hz"}]})
    for step in [
        {"primitive": "control_trigger", "control": "main_power", "action": "press"},
        {"primitive": "set_point", "control": "speed_knob", "value": 20.0, "unit": "rpm"},
        {"primitive": "set_point", "control": "speed_knob", "value": 1e6, "unit": "Hz"},
        {"primitive": "selector", "control": "direction_selector", "position": "UP"},
        {"primitive": "wait", "seconds": -1},
    ]:
        assert not v.is_valid({"steps": [step]}), step
        # The shield refuses the same step: it has no semantics.
        with pytest.raises(ps.PlanError):
            shield.verify(ps.Plan([step]), "ready_local")


def test_the_cli_prints_the_same_schema(cli):
    code, out, err = run_cli(cli, "spec", "plan-schema", "--panel", "hcu")
    assert code == 0, err
    assert out == ps.Panel.builtin("hcu").plan_schema()
