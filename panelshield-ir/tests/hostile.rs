//! Hostile input, generated: every shape the input rule forbids is an
//! error, never an approval or a panic — misspelled keys, duplicate keys
//! at any depth, serde's positional forms, control and bidirectional
//! characters in ids, non-finite numbers in steps built in code.

use panelshield_ir::{JsonError, Panel, Plan, Snapshot, Step, Value};
use proptest::prelude::*;

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");

fn vfd() -> &'static Panel {
    static P: std::sync::OnceLock<Panel> = std::sync::OnceLock::new();
    P.get_or_init(|| Panel::from_toml("vfd.toml", VFD).expect("vfd loads"))
}

/// A JSON tree that can hold what serde_json's `Value` cannot: the same
/// key twice in one object.
#[derive(Clone, Debug)]
enum J {
    Scalar(serde_json::Value),
    Arr(Vec<J>),
    Obj(Vec<(String, J)>),
}

impl J {
    fn from(v: &serde_json::Value) -> J {
        match v {
            serde_json::Value::Array(a) => J::Arr(a.iter().map(J::from).collect()),
            serde_json::Value::Object(o) => {
                J::Obj(o.iter().map(|(k, v)| (k.clone(), J::from(v))).collect())
            }
            s => J::Scalar(s.clone()),
        }
    }

    fn render(&self) -> String {
        match self {
            J::Scalar(s) => s.to_string(),
            J::Arr(a) => format!(
                "[{}]",
                a.iter().map(J::render).collect::<Vec<_>>().join(", ")
            ),
            J::Obj(o) => format!(
                "{{{}}}",
                o.iter()
                    .map(|(k, v)| format!(
                        "{}: {}",
                        serde_json::Value::from(k.as_str()),
                        v.render()
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// Index paths of every object in the tree, pre-order.
fn object_paths(j: &J, path: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
    match j {
        J::Scalar(_) => {}
        J::Arr(a) => {
            for (i, c) in a.iter().enumerate() {
                path.push(i);
                object_paths(c, path, out);
                path.pop();
            }
        }
        J::Obj(o) => {
            out.push(path.clone());
            for (i, (_, c)) in o.iter().enumerate() {
                path.push(i);
                object_paths(c, path, out);
                path.pop();
            }
        }
    }
}

fn at<'a>(j: &'a mut J, path: &[usize]) -> &'a mut J {
    match path.split_first() {
        None => j,
        Some((&i, rest)) => match j {
            J::Arr(a) => at(&mut a[i], rest),
            J::Obj(o) => at(&mut o[i].1, rest),
            J::Scalar(_) => unreachable!("paths lead through containers"),
        },
    }
}

/// Objects of `j` that have at least one key.
fn nonempty_objects(j: &J) -> Vec<Vec<usize>> {
    let mut all = Vec::new();
    object_paths(j, &mut Vec::new(), &mut all);
    let mut j = j.clone();
    all.into_iter()
        .filter(|p| matches!(at(&mut j, p), J::Obj(o) if !o.is_empty()))
        .collect()
}

/// A valid plan of `n` catalog steps chosen by `picks`.
fn plan_of(p: &Panel, picks: &[usize]) -> Plan {
    let cat = p.model.step_catalog(&[0.0, 5.0, 10.0, 12.5]);
    Plan::new(picks.iter().map(|&i| cat[i % cat.len()].clone()).collect())
}

/// A valid snapshot of the VFD: some named snapshot, with some entries in
/// the object form.
fn snapshot_of(p: &Panel, pick: usize, conf: &[bool]) -> Snapshot {
    let mut z = p.snapshots[pick % p.snapshots.len()].1.clone();
    let mut c = conf.iter().cycle();
    for o in z.bits.values_mut() {
        if *c.next().unwrap_or(&false)
            && let (Some(v), _) = o.parts()
        {
            *o = panelshield_ir::Observation::WithConfidence {
                value: Some(*v),
                confidence: 0.95,
            };
        }
    }
    z
}

fn tree<T: serde::Serialize>(x: &T) -> J {
    J::from(&serde_json::to_value(x).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(256)
    ))]

    /// Any key other than `value` and `confidence` in an observation
    /// object is an error naming the key — a typo never becomes trust.
    #[test]
    fn misspelled_observation_keys_are_errors(
        key in "[a-zA-Z_]{1,12}",
        section in 0usize..3,
    ) {
        prop_assume!(key != "value" && key != "confidence");
        let (sec, var, val) = [
            ("bits", "e_stop", "true"),
            ("states", "direction", "\"OFF\""),
            ("readings", "speed_ref", "0.0"),
        ][section];
        let text = format!(r#"{{"{sec}": {{"{var}": {{"value": {val}, "{key}": 0.3}}}}}}"#);
        let e = Snapshot::from_json(&text).unwrap_err();
        prop_assert!(matches!(e, JsonError::Shape { .. }), "{e:?}");
        let m = e.to_string();
        prop_assert!(m.contains(&format!("unknown key `{key}`")), "{m}");
        prop_assert!(m.contains(&format!("`{sec}.{var}`")), "{m}");
        // The same in a spec's snapshot table.
        let toml = VFD.replace(
            "[snapshot.cold_start]",
            &format!("[snapshot.hostile]\n{sec} = {{ {var} = {{ value = {val}, {key} = 0.3 }} }}\n\n[snapshot.cold_start]"),
        );
        let d = Panel::from_toml("vfd.toml", &toml).unwrap_err().to_string();
        prop_assert!(d.contains(&format!("unknown key `{key}`")), "{d}");
    }

    /// The same key twice in any object of a snapshot or plan — top level,
    /// a section, an observation, a step — is a duplicate-key error naming
    /// the key, whatever the two values are.
    #[test]
    fn duplicate_keys_at_any_depth_are_errors(
        picks in prop::collection::vec(any::<usize>(), 1..6),
        conf in prop::collection::vec(any::<bool>(), 1..4),
        which in any::<prop::sample::Index>(),
        key in any::<prop::sample::Index>(),
        pos in any::<prop::sample::Index>(),
        same_value in any::<bool>(),
        snapshot in any::<bool>(),
    ) {
        let p = vfd();
        let mut j = if snapshot {
            tree(&snapshot_of(p, picks[0], &conf))
        } else {
            tree(&plan_of(p, &picks))
        };
        let objs = nonempty_objects(&j);
        let path = which.get(&objs).clone();
        let J::Obj(o) = at(&mut j, &path) else { unreachable!() };
        let (k, v) = key.get(o).clone();
        let v = if same_value { v } else { J::Scalar(serde_json::Value::Null) };
        let i = pos.index(o.len() + 1);
        o.insert(i, (k.clone(), v));
        let text = j.render();
        if snapshot {
            match Snapshot::from_json(&text) {
                Err(JsonError::DuplicateKey { key: got, .. }) => prop_assert_eq!(got, k),
                other => prop_assert!(false, "{text}: {other:?}"),
            }
        } else {
            let e = Plan::from_json(&text).unwrap_err();
            prop_assert!(e.message.contains(&format!("duplicate key `{k}`")), "{text}: {e}");
            prop_assert!(e.line >= 1 && e.column >= 1);
        }
    }

    /// serde's sequence form of any object of a plan or snapshot (its
    /// values in order, as an array) is rejected.
    #[test]
    fn positional_forms_are_errors(
        picks in prop::collection::vec(any::<usize>(), 1..6),
        conf in prop::collection::vec(any::<bool>(), 1..4),
        which in any::<prop::sample::Index>(),
        snapshot in any::<bool>(),
    ) {
        let p = vfd();
        let mut j = if snapshot {
            tree(&snapshot_of(p, picks[0], &conf))
        } else {
            tree(&plan_of(p, &picks))
        };
        let objs = nonempty_objects(&j);
        let path = which.get(&objs).clone();
        let node = at(&mut j, &path);
        let J::Obj(o) = node.clone() else { unreachable!() };
        *node = J::Arr(o.into_iter().map(|(_, v)| v).collect());
        let text = j.render();
        let ok = if snapshot {
            Snapshot::from_json(&text).is_ok()
        } else {
            Plan::from_json(&text).is_ok()
        };
        prop_assert!(!ok, "accepted: {text}");
    }

    /// An id with a control or bidirectional character anywhere is a
    /// located diagnostic, and the diagnostic prints without it.
    #[test]
    fn ids_with_control_or_bidi_characters_are_errors(
        pre in "[A-Z0-9-]{0,5}",
        post in "[A-Z0-9-]{0,5}",
        bad in prop::sample::select(vec![0x0u32, 0x7, 0xa, 0xd, 0x1b, 0x7f, 0x85, 0x9b,
            0x61c, 0x200e, 0x200f, 0x202a, 0x202b, 0x202c, 0x202d, 0x202e, 0x2066, 0x2069, 0x2028, 0xfeff]),
        kind in 0usize..3,
    ) {
        let id = format!("{pre}\\u{bad:04X}{post}");
        let toml = match kind {
            0 => VFD.replacen("id = \"R-DIR-OFF\"", &format!("id = \"{id}\""), 1),
            1 => format!("{VFD}\n[[task]]\nid = \"{id}\"\nphrases = [\"x\"]\ngoal = \"main_power\"\n"),
            _ => format!("{VFD}\n[[clause]]\nid = \"{id}\"\ndocument = \"d\"\nsection = \"s\"\ntext = \"t\"\n"),
        };
        let d = Panel::from_toml("vfd.toml", &toml).unwrap_err();
        let shown = d.to_string();
        prop_assert!(shown.contains(&format!("U+{bad:04X}")), "{shown}");
        let c = char::from_u32(bad).unwrap();
        prop_assert!(!shown.contains(c), "{shown:?}");
        prop_assert!(d.0.iter().all(|x| x.line > 0));
    }

    /// Non-finite constants, however written, never compile into an atom.
    #[test]
    fn non_finite_constants_are_errors(
        name in prop::sample::select(vec!["inf", "Inf", "INF", "infinity", "Infinity", "nan", "NaN", "1e999", "1E308", "2e5"]),
        op in prop::sample::select(vec!["<", "<=", ">", ">=", "==", "!="]),
        lhs in prop::sample::select(vec!["arg", "speed_ref"]),
    ) {
        let p = vfd();
        let e = p.parse_prop(&format!("{lhs} {op} {name}")).unwrap_err();
        let m = e.to_string();
        prop_assert!(
            m.contains("not a finite number") || m.contains("no exponent notation"),
            "{m}"
        );
    }

    /// A step built in code with any number — NaN, ±inf, negative waits,
    /// subnormals — at any position of a valid plan: the run is built only
    /// when every number is one the model can take, and never panics.
    #[test]
    fn steps_built_in_code_with_any_number(
        picks in prop::collection::vec(any::<usize>(), 0..6),
        at_pos in any::<prop::sample::Index>(),
        x in prop_oneof![
            Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY),
            Just(-0.0), Just(f64::MIN_POSITIVE / 2.0), Just(-1.0), Just(1e308),
            any::<f64>(), -100.0..100.0f64,
        ],
        wait in any::<bool>(),
    ) {
        let p = vfd();
        let m = &p.model;
        let mut plan = plan_of(p, &picks);
        let step = if wait {
            Step::Wait { seconds: x }
        } else {
            Step::set_point("speed_knob", x, "Hz")
        };
        let i = at_pos.index(plan.steps.len() + 1);
        plan.steps.insert(i, step.clone());
        let (s0, _) = m.abstract_snapshot(p.snapshot("cold_start").unwrap()).unwrap();
        let takes = x.is_finite() && (!wait || (0.0..=panelshield_ir::MAX_WAIT_S).contains(&x));
        prop_assert_eq!(step.check_values().is_ok(), takes);
        match m.simulate(&s0, &plan) {
            Ok(run) => {
                prop_assert!(takes, "a run with {step:?}");
                for k in 0..run.num_states() {
                    for v in run.state(k) {
                        if let Value::Num { lo, hi } = v {
                            prop_assert!(lo.is_finite() && hi.is_finite());
                        }
                    }
                }
            }
            Err(errs) => {
                if !takes {
                    prop_assert!(
                        errs.0.iter().any(|e| e.index == i + 1),
                        "{errs}"
                    );
                }
            }
        }
        // Resolution alone agrees, whatever the step's names are.
        prop_assert_eq!(m.resolve_step(&step).is_err() || takes, true);
    }

    /// Arbitrary strings in a step's names never panic resolution, and the
    /// error message prints them escaped (one line).
    #[test]
    fn any_names_in_steps_resolve_or_err_on_one_line(control in "\\PC{0,8}[\\x00-\\x1f\u{202e}]?\\PC{0,4}", pos in ".{0,6}") {
        let p = vfd();
        let step = Step::selector(control, pos);
        if let Err(e) = p.model.resolve_step(&step) {
            let e = e.to_string();
            prop_assert!(!e.contains('\n') && !e.contains('\u{202e}') && !e.contains('\u{1b}'), "{e:?}");
        }
        prop_assert!(!step.to_string().contains('\n'));
    }
}
