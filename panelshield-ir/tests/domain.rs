//! A value that enters a state lies in its variable's domain, or the step
//! that would put it there does not resolve (a located error, never a
//! state): set-points against the declared range of the variable they set,
//! names against its enumeration values, on the built-in panels and on a
//! custom spec whose control offers more than its variable takes.

use panelshield_ir::{Panel, Plan, Step, Value, VarType};
use proptest::prelude::*;

/// Every set-point control of a panel with its unit and the range its
/// step's argument must lie in.
fn setpoints(p: &Panel) -> Vec<(String, String, (f64, f64))> {
    p.model
        .controls()
        .iter()
        .filter_map(|c| {
            let unit = c.unit.clone()?;
            let step = Step::set_point(c.id.clone(), 0.0, unit.clone());
            Some((c.id.clone(), unit, p.model.arg_range(&step)?))
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn a_setpoint_resolves_exactly_inside_its_declared_range(
        panel in prop::sample::select(vec!["vfd", "pms", "hcu"]),
        pick in any::<prop::sample::Index>(),
        x in prop_oneof![-1e6..1e6f64, -100.0..200.0f64, Just(-0.0), Just(f64::MAX)],
    ) {
        let p = Panel::builtin(panel).unwrap();
        let sp = setpoints(&p);
        prop_assume!(!sp.is_empty());
        let (control, unit, (lo, hi)) = &sp[pick.index(sp.len())];
        let step = Step::set_point(control.clone(), x, unit.clone());
        let inside = (*lo..=*hi).contains(&x);
        match p.model.resolve_step(&step) {
            Ok(_) => prop_assert!(inside, "{step} resolves outside [{lo}, {hi}]"),
            Err(e) => {
                prop_assert!(!inside, "{step}: {e}");
                prop_assert!(
                    matches!(e, panelshield_ir::StepError::OutOfRange { .. }),
                    "{e}"
                );
            }
        }
        // Whatever resolves, every numeric value of every state of its run
        // from every snapshot lies in its variable's range.
        for (_, z) in &p.snapshots {
            let Ok((s0, _)) = p.model.abstract_snapshot(z) else { continue };
            let Ok(run) = p.model.simulate(&s0, &Plan::new(vec![step.clone()])) else { continue };
            for k in 0..run.num_states() {
                for (v, x) in p.model.vars().iter().zip(run.state(k)) {
                    if let (VarType::Number { min, max, .. }, Value::Num { lo, hi }) = (&v.ty, x) {
                        prop_assert!(*min <= *lo && *hi <= *max, "{}: [{lo}, {hi}]", v.name);
                    }
                }
            }
        }
    }
}

const SPEC: &str = r#"
[panel]
name = "domain"
title = "Domain test panel"
confidence_threshold = 0.9

[[clause]]
id = "D-1"
document = "test manual"
section = "1"
text = "Operate within the declared ranges."

[[variable]]
name = "level"
type = "number"
unit = "V"
range = [0.0, 10.0]
tolerance = 0.01
role = "setpoint"

[[control]]
id = "knob"
kind = "knob"
unit = "V"

[[action]]
id = "set_level"
primitive = "set_point"
control = "knob"
set = { level = "$arg" }

[[rule]]
id = "R-ANY"
formula = "G(true)"
clauses = ["D-1"]
explain = "nothing"

[snapshot.idle]
readings = { level = 1.0 }
"#;

#[test]
fn a_custom_spec_refuses_a_setpoint_outside_its_range_with_a_clear_cause() {
    let p = Panel::from_toml("domain.toml", SPEC).unwrap_or_else(|d| panic!("{d}"));
    for ok in [0.0, 10.0, 5.5] {
        assert!(
            p.model
                .resolve_step(&Step::set_point("knob", ok, "V"))
                .is_ok(),
            "{ok}"
        );
    }
    for bad in [-1.0, 10.000001, 1e9] {
        let e = p
            .model
            .resolve_step(&Step::set_point("knob", bad, "V"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("outside the declared range [0, 10] V of `level`"),
            "{bad}: {e}"
        );
    }
    // The whole plan is refused at the step, with its number.
    let (s0, _) = p
        .model
        .abstract_snapshot(p.snapshot("idle").unwrap())
        .unwrap();
    let plan = Plan::new(vec![
        Step::set_point("knob", 5.0, "V"),
        Step::set_point("knob", -1.0, "V"),
    ]);
    let errs = p.model.simulate(&s0, &plan).unwrap_err();
    assert_eq!(errs.0.len(), 1);
    assert_eq!(errs.0[0].index, 2, "{errs}");
}
