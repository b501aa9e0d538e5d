//! Every grammar of the IR at and beyond its limits: propositions (goals,
//! guards, derived atoms) nest at most `MAX_PROP_DEPTH` deep, and a chain
//! `a | b | …` of any length is one node (linear to parse, compile,
//! evaluate and drop; no input can overflow the stack). Beyond the nesting
//! limit the error is located.

use panelshield_ir::{MAX_PROP_DEPTH, Panel, Tri, parse_prop};

const VFD: &str = include_str!("../panels/vfd.toml");

fn chain(op: &str, n: usize) -> String {
    let atoms = ["main_power", "e_stop", "run_enable", "fault_cause"];
    (0..n)
        .map(|i| atoms[i % atoms.len()])
        .collect::<Vec<_>>()
        .join(op)
}

#[test]
fn long_chains_parse_compile_and_evaluate_in_linear_cost() {
    let panel = Panel::builtin("vfd").unwrap();
    let z = panel.snapshot("ready_local").unwrap();
    let (s0, _) = panel.model.abstract_snapshot(z).unwrap();
    for n in [2, 1_000, 40_000, 200_000] {
        for op in [" | ", " & ", " || ", " && "] {
            let text = chain(op, n);
            let goal = panel
                .parse_prop(&text)
                .unwrap_or_else(|e| panic!("{n} operands of `{op}`: {e}"));
            let want = if op.contains('|') {
                Tri::True // `main_power` holds in ready_local
            } else {
                Tri::False // `e_stop` does not
            };
            assert_eq!(goal.eval(&s0, None, panel.model.derived()), want, "{n}{op}");
        }
    }
}

#[test]
fn a_derived_atom_with_a_long_chain_loads() {
    let def = chain(" | ", 40_000);
    let spec = VFD.replacen(
        "[[atom]]\nname = \"moving\"",
        &format!(
            "[[atom]]\nname = \"any_of_many\"\ndef = \"{def}\"\n\n[[atom]]\nname = \"moving\""
        ),
        1,
    );
    assert_ne!(spec, VFD, "the anchor is in the spec");
    let panel = Panel::from_toml("vfd-long.toml", &spec).unwrap_or_else(|d| panic!("{d}"));
    assert!(panel.parse_prop("any_of_many").is_ok());
}

#[test]
fn nesting_is_accepted_to_the_limit_and_refused_beyond_with_a_location() {
    // Each `(` and each `!` is one level of nesting.
    let at = |d: usize| format!("{}ready{}", "(".repeat(d), ")".repeat(d));
    parse_prop(&at(MAX_PROP_DEPTH)).expect("at the limit");
    let e = parse_prop(&at(MAX_PROP_DEPTH + 1)).unwrap_err();
    assert!(e.message.contains("nested deeper than"), "{e}");
    // Located at what the innermost parenthesis too many opens.
    assert_eq!(e.span.start, MAX_PROP_DEPTH + 1, "{e}");
    parse_prop(&format!("{}ready", "!".repeat(MAX_PROP_DEPTH))).expect("at the limit");
    assert!(parse_prop(&format!("{}ready", "!".repeat(MAX_PROP_DEPTH + 1))).is_err());
    // Far beyond: an error, not a stack overflow.
    let e = parse_prop(&at(1_000_000)).unwrap_err();
    assert!(e.message.contains("nested deeper than"), "{e}");
    let e = parse_prop(&"!".repeat(1_000_000)).unwrap_err();
    assert!(e.message.contains("nested deeper than"), "{e}");
}

/// A plan holds at most `MAX_PLAN_STEPS` steps, whichever way it comes in:
/// parsed from JSON, built from a value, or built in code and resolved
/// (the path of the shield and the executor). At the limit it resolves;
/// one step beyond, every path refuses it with the same message.
#[test]
fn plans_hold_at_most_max_plan_steps() {
    use panelshield_ir::{MAX_PLAN_STEPS, Plan, Step, StepError};
    let panel = Panel::builtin("vfd").unwrap();
    let wait = Step::Wait { seconds: 0.1 };
    for n in [
        MAX_PLAN_STEPS - 1,
        MAX_PLAN_STEPS,
        MAX_PLAN_STEPS + 1,
        3 * MAX_PLAN_STEPS,
    ] {
        let plan = Plan::new(vec![wait.clone(); n]);
        let json = plan.to_json();
        let parsed = Plan::from_json(&json);
        let valued = Plan::from_value(serde_json::from_str(&json).unwrap());
        let resolved = panel.model.resolve_plan(&plan);
        if n <= MAX_PLAN_STEPS {
            assert_eq!(parsed.unwrap().steps.len(), n);
            assert!(valued.is_ok() && resolved.is_ok(), "{n}");
        } else {
            let want =
                format!("the plan has {n} steps, more than MAX_PLAN_STEPS = {MAX_PLAN_STEPS}");
            for msg in [parsed.unwrap_err().message, valued.unwrap_err().message] {
                assert!(msg.contains(&want), "{n}: {msg}");
            }
            let errs = resolved.unwrap_err().0;
            assert_eq!(errs.len(), 1, "{n}");
            assert_eq!(errs[0].index, MAX_PLAN_STEPS + 1);
            assert_eq!(errs[0].error, StepError::PlanTooLong { steps: n });
            assert!(errs[0].to_string().contains(&want), "{}", errs[0]);
        }
    }
}
