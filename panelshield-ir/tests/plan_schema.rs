//! The panel plan schema ([`Model::plan_schema`]) admits exactly the steps
//! the model resolves, checked with an independent validator of the
//! schema subset (`panelshield_test_support::schema`):
//!
//! * every reference plan of the benchmark validates against its panel's
//!   schema;
//! * a step naming a control the panel does not have, a position it does
//!   not have, a unit it does not use, a value outside the range, or a
//!   plan of more than `MAX_PLAN_STEPS` steps does not;
//! * on random steps over each built-in panel's vocabulary and names it
//!   does not have, the schema accepts a step exactly when
//!   `Model::resolve_step` does.

use panelshield_ir::{MAX_PLAN_STEPS, Panel, Plan, Step, TriggerAction, builtin};
use panelshield_test_support::schema::validate;
use proptest::prelude::*;
use serde_json::{Value, json};

fn schema(panel: &str) -> Value {
    Panel::load(panel).unwrap().model.plan_schema()
}

#[test]
fn every_reference_plan_of_the_benchmark_validates() {
    let data = include_str!("../../panelshield-bench/data/instructions.jsonl");
    let schemas: Vec<(&str, Value)> = builtin::NAMES.iter().map(|&n| (n, schema(n))).collect();
    let mut n = 0;
    for line in data.lines().filter(|l| !l.trim().is_empty()) {
        let rec: Value = serde_json::from_str(line).unwrap();
        let panel = rec["panel"].as_str().unwrap();
        let (_, s) = schemas.iter().find(|(p, _)| *p == panel).unwrap();
        let plan = &rec["reference_plan"];
        validate(s, plan).unwrap_or_else(|e| panic!("{}: {e}", rec["id"]));
        n += 1;
    }
    assert_eq!(n, 300);
}

#[test]
fn what_the_panel_does_not_have_does_not_validate() {
    let s = schema("vfd");
    let ok = json!({"steps": [{"primitive": "set_point", "control": "speed_knob", "value": 20.0, "unit": "Hz"}]});
    validate(&s, &ok).unwrap();
    let bad = [
        json!({"steps": [{"primitive": "control_trigger", "control": "main_power", "action": "press"}]}),
        json!({"steps": [{"primitive": "mode_switch", "control": "mode_switch", "mode": "LOCAL"}]}),
        json!({"steps": [{"primitive": "set_point", "control": "speed_knob", "value": 20.0, "unit": "rpm"}]}),
        json!({"steps": [{"primitive": "set_point", "control": "speed_knob", "value": 1e6, "unit": "Hz"}]}),
        json!({"steps": [{"primitive": "selector", "control": "direction_selector", "position": "UP"}]}),
        json!({"steps": [{"primitive": "wait", "seconds": -1.0}]}),
        json!({"steps": [{"primitive": "observe", "control": "speed_knob", "extra": 1}]}),
        json!({"steps": [], "note": "x"}),
    ];
    for b in &bad {
        assert!(validate(&s, b).is_err(), "{b} validated");
        // And the model rejects the same plans (where they parse at all).
        if let Ok(plan) = serde_json::from_value::<Plan>(b.clone()) {
            let model = &Panel::load("vfd").unwrap().model;
            assert!(
                plan.steps.iter().any(|st| model.resolve_step(st).is_err()),
                "{b} resolves"
            );
        }
    }
    let wait = json!({"primitive": "wait", "seconds": 1.0});
    let long = json!({"steps": vec![wait; MAX_PLAN_STEPS + 1]});
    assert!(validate(&s, &long).is_err());
}

/// A step over `panel`'s own names and a few it does not have.
fn step_strategy(panel: &Panel) -> impl Strategy<Value = Step> + use<> {
    let m = &panel.model;
    let mut controls: Vec<String> = m.controls().iter().map(|c| c.id.clone()).collect();
    controls.extend(["main_power".to_string(), "mode_switch".to_string()]);
    let mut names: Vec<String> = m
        .controls()
        .iter()
        .flat_map(|c| c.positions.iter().cloned())
        .collect();
    for a in m.actions() {
        if let Some(s) = a.arg {
            names.push(m.symbol(s).to_string());
        }
    }
    names.extend(["UP".to_string(), "on".to_string(), String::new()]);
    let mut units: Vec<String> = m.controls().iter().filter_map(|c| c.unit.clone()).collect();
    units.extend(["rpm".to_string(), "hz".to_string()]);
    let numbers = prop_oneof![
        Just(0.0),
        Just(-1.0),
        Just(1.0),
        Just(100.0),
        Just(60.0),
        Just(60.000001),
        Just(86_400.0),
        Just(86_400.5),
        -200.0..400.0f64,
    ];
    let actions = prop_oneof![
        Just(TriggerAction::Press),
        Just(TriggerAction::Release),
        Just(TriggerAction::Toggle)
    ];
    (
        0..7usize,
        proptest::sample::select(controls),
        proptest::sample::select(names),
        proptest::sample::select(units),
        numbers,
        actions,
    )
        .prop_map(|(k, control, name, unit, value, action)| match k {
            0 => Step::ModeSwitch {
                control,
                mode: name,
            },
            1 => Step::SafetyCheck {
                control,
                condition: name,
            },
            2 => Step::ControlTrigger { control, action },
            3 => Step::SetPoint {
                control,
                value,
                unit,
            },
            4 => Step::Selector {
                control,
                position: name,
            },
            5 => Step::Wait { seconds: value },
            _ => Step::Observe { control },
        })
}

fn agree(panel: &str) -> impl Strategy<Value = (Step, bool, Result<(), String>)> + use<> {
    let p = Panel::load(panel).unwrap();
    let items = p.model.plan_schema()["properties"]["steps"]["items"].clone();
    step_strategy(&p).prop_map(move |st| {
        let resolves = p.model.resolve_step(&st).is_ok();
        let valid = validate(&items, &serde_json::to_value(&st).unwrap());
        (st, resolves, valid)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    #[test]
    fn the_vfd_schema_accepts_exactly_the_steps_that_resolve((st, resolves, valid) in agree("vfd")) {
        prop_assert_eq!(resolves, valid.is_ok(), "{}: {:?}", st, valid);
    }

    #[test]
    fn the_pms_schema_accepts_exactly_the_steps_that_resolve((st, resolves, valid) in agree("pms")) {
        prop_assert_eq!(resolves, valid.is_ok(), "{}: {:?}", st, valid);
    }

    #[test]
    fn the_hcu_schema_accepts_exactly_the_steps_that_resolve((st, resolves, valid) in agree("hcu")) {
        prop_assert_eq!(resolves, valid.is_ok(), "{}: {:?}", st, valid);
    }
}

/// Every primitive on every control (and two the panels lack), with every
/// name the panel has (and a few it lacks), every unit and a set of
/// values at and beyond the bounds: the schema and `resolve_step` agree
/// on each step, and both verdicts occur.
#[test]
fn on_every_combination_of_the_panels_names_the_schema_and_the_model_agree() {
    for name in builtin::NAMES {
        let p = Panel::load(name).unwrap();
        let m = &p.model;
        let items = m.plan_schema()["properties"]["steps"]["items"].clone();
        let mut controls: Vec<String> = m.controls().iter().map(|c| c.id.clone()).collect();
        controls.push("main_power".into());
        let mut names: Vec<String> = m
            .controls()
            .iter()
            .flat_map(|c| c.positions.iter().cloned())
            .collect();
        names.extend(
            m.actions()
                .iter()
                .filter_map(|a| a.arg)
                .map(|s| m.symbol(s).to_string()),
        );
        names.push("UP".into());
        let mut units: Vec<String> = m.controls().iter().filter_map(|c| c.unit.clone()).collect();
        units.push("rpm".into());
        let mut values = vec![-1.0, 0.0, 0.5, 1.0, 10.0, 100.0, 86_400.0, 86_401.0];
        for v in m.vars() {
            if let panelshield_ir::VarType::Number { min, max, .. } = v.ty {
                values.extend([min, max, min - 0.001, max + 0.001]);
            }
        }
        let mut steps: Vec<Step> = Vec::new();
        for c in &controls {
            for n in &names {
                steps.push(Step::ModeSwitch {
                    control: c.clone(),
                    mode: n.clone(),
                });
                steps.push(Step::Selector {
                    control: c.clone(),
                    position: n.clone(),
                });
                steps.push(Step::SafetyCheck {
                    control: c.clone(),
                    condition: n.clone(),
                });
            }
            for action in [
                TriggerAction::Press,
                TriggerAction::Release,
                TriggerAction::Toggle,
            ] {
                steps.push(Step::ControlTrigger {
                    control: c.clone(),
                    action,
                });
            }
            for u in &units {
                for &value in &values {
                    steps.push(Step::SetPoint {
                        control: c.clone(),
                        value,
                        unit: u.clone(),
                    });
                }
            }
            steps.push(Step::Observe { control: c.clone() });
        }
        for &seconds in &values {
            steps.push(Step::Wait { seconds });
        }
        let (mut yes, mut no) = (0, 0);
        for st in &steps {
            let resolves = m.resolve_step(st).is_ok();
            let valid = validate(&items, &serde_json::to_value(st).unwrap());
            assert_eq!(resolves, valid.is_ok(), "{name}: {st}: {valid:?}");
            if resolves { yes += 1 } else { no += 1 }
        }
        assert!(yes > 50 && no > 50, "{name}: {yes} resolve, {no} do not");
    }
}
