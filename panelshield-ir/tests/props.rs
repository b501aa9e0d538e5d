//! Property tests of the IR: plan JSON round trips, Trans is deterministic
//! and sound on ambiguous states, runs have T + 1 states.

use panelshield_ir::{Model, Panel, Plan, Step, Value, VarType};
use proptest::prelude::*;

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");

fn vfd() -> Panel {
    Panel::from_toml("vfd.toml", VFD).expect("vfd loads")
}

/// Every step the VFD model accepts, with a few set-point and wait values.
fn valid_steps(m: &Model) -> Vec<Step> {
    let steps = m.step_catalog(&[0.0, 2.0, 5.0, 12.5, 15.0, 50.0]);
    assert!(steps.len() > 40, "catalog too small: {}", steps.len());
    steps
}

/// A random state: each variable some legal value or Unknown.
fn random_state(m: &Model, picks: &[u8]) -> Vec<Value> {
    m.vars()
        .iter()
        .zip(picks.iter().cycle())
        .map(|(v, &p)| match &v.ty {
            _ if p % 5 == 0 => Value::Unknown,
            VarType::Bool => Value::Bool(p % 2 == 0),
            VarType::Enum { values } => Value::Enum((p as usize % values.len()) as u16),
            VarType::Number { min, max, .. } => {
                Value::num(min + (max - min) * f64::from(p) / 255.0)
            }
        })
        .collect()
}

/// All completions of the Unknown booleans and enums of a state (numbers
/// left as they are; the generator never makes a number unknown when
/// completing, so it picks the range's midpoint).
fn completions(m: &Model, s: &[Value]) -> Vec<Vec<Value>> {
    let mut out = vec![s.to_vec()];
    for (i, v) in m.vars().iter().enumerate() {
        if !s[i].is_unknown() {
            continue;
        }
        let options: Vec<Value> = match &v.ty {
            VarType::Bool => vec![Value::Bool(false), Value::Bool(true)],
            VarType::Enum { values } => (0..values.len() as u16).map(Value::Enum).collect(),
            VarType::Number { min, max, .. } => vec![
                Value::num(*min),
                Value::num((min + max) / 2.0),
                Value::num(*max),
            ],
        };
        out = out
            .into_iter()
            .flat_map(|c| {
                options.iter().map(move |o| {
                    let mut c = c.clone();
                    c[i] = *o;
                    c
                })
            })
            .collect();
    }
    out
}

/// `sym` covers `concrete`: unknown, equal, or an interval containing it.
fn covers(sym: Value, concrete: Value) -> bool {
    match (sym, concrete) {
        (Value::Unknown, _) => true,
        (Value::Num { lo, hi }, Value::Num { lo: a, hi: b }) => lo <= a && b <= hi,
        (a, b) => a == b,
    }
}

fn config() -> ProptestConfig {
    // Case count from PROPTEST_CASES (proptest reads it); regressions are
    // committed under the crate's proptest-regressions/.
    ProptestConfig {
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct("proptest-regressions/props.txt"),
        )),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn plan_json_round_trips(picks in proptest::collection::vec(any::<u16>(), 0..30), value in -1e6f64..1e6) {
        let p = vfd();
        let steps = valid_steps(&p.model);
        let mut plan = Plan::new(picks.iter().map(|&i| steps[i as usize % steps.len()].clone()).collect());
        plan.steps.push(Step::set_point("speed_knob", value, "Hz"));
        let back = Plan::from_json(&plan.to_json()).unwrap();
        prop_assert_eq!(back, plan);
    }

    #[test]
    fn runs_have_t_plus_one_states_and_trans_is_deterministic(
        picks in proptest::collection::vec(any::<u16>(), 0..40),
        state in proptest::collection::vec(any::<u8>(), 1..16),
    ) {
        let p = vfd();
        let m = &p.model;
        let steps = valid_steps(m);
        let plan = Plan::new(picks.iter().map(|&i| steps[i as usize % steps.len()].clone()).collect());
        let s0 = random_state(m, &state);
        let a = m.simulate(&s0, &plan).unwrap();
        let b = m.simulate(&s0, &plan).unwrap();
        prop_assert_eq!(a.num_states(), plan.len() + 1);
        prop_assert_eq!(a.state(0), &s0[..]);
        prop_assert_eq!(&a, &b);
        for i in 1..a.num_states() {
            let step = a.step(i).unwrap();
            prop_assert_eq!(&m.trans(a.state(i - 1), step)[..], a.state(i));
        }
    }

    #[test]
    fn trans_covers_every_completion_of_an_ambiguous_state(
        pick in any::<u16>(),
        state in proptest::collection::vec(any::<u8>(), 1..16),
    ) {
        let p = vfd();
        let m = &p.model;
        let steps = valid_steps(m);
        let step = m.resolve_step(&steps[pick as usize % steps.len()]).unwrap();
        let s = random_state(m, &state);
        let sym = m.trans(&s, &step);
        let cs = completions(m, &s);
        prop_assume!(cs.len() <= 4096);
        for c in cs {
            let concrete = m.trans(&c, &step);
            for (k, (&x, &y)) in sym.iter().zip(&concrete).enumerate() {
                prop_assert!(covers(x, y), "{}: symbolic {:?} does not cover {:?} after {}", m.vars()[k].name, x, y, step);
            }
        }
    }
}
