//! `panelshield verify`: both checks on a plan; Ω for the earliest violation.

use std::fmt::Write;

use panelshield_ir::text::escape;
use panelshield_ir::{Panel, Plan};
use panelshield_repair::shield::Shield;
use panelshield_repair::{Checks, VerifyDocument};

use super::{CliError, Format, Loaded, PlanInput, Status, print_json};

/// Verify a plan against the panel's whole rule base.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: PlanInput,
    /// The arm the reach stage checks (when the panel has a `[layout]`):
    /// ur3 or ur3e.
    #[arg(long, default_value = "ur3")]
    model: String,
}

/// Compile the shield of a panel, with spec errors as bad input.
///
/// When the spec has a `[layout]` section the robot stage runs too, for
/// the arm `model`: a plan the arm cannot execute is not safe either.
pub fn shield_of(panel: Panel, model: panelshield_robot::ArmModel) -> Result<Shield, CliError> {
    Shield::for_arm(panel, model).map_err(|e| CliError::new(e.to_string()))
}

/// Run `verify`.
///
/// The JSON output and the human rendering are both made from one
/// [`VerifyDocument`], the type the Python package's `Report.to_dict()`
/// is made from too.
pub fn run(args: &Args, format: Format) -> Result<Status, CliError> {
    let Loaded {
        panel,
        plan,
        state_name,
        s0,
        ambiguous: amb,
    } = args.input.load()?;
    let mut shield = shield_of(panel, super::robot::parse_model(&args.model)?)?;
    let checked = shield
        .check_from(&s0, &amb, &plan)
        .map_err(|e| CliError::new(format!("{}: {e}", args.input.plan)))?;
    let doc = VerifyDocument::new(&shield, checked)
        .with_state(Some(state_name.name.clone()), state_name.note.clone());
    match format {
        Format::Json => print_json(
            &serde_json::to_value(&doc)
                .map_err(|e| CliError::new(format!("cannot write the report as JSON: {e}")))?,
        ),
        Format::Human => out!("{}", render(shield.panel(), &plan, &state_name, &doc)),
    }
    Ok(if doc.safe {
        Status::Ok
    } else {
        Status::Findings
    })
}

/// The verdict sentence for a safe plan: what held, and what was not
/// checked and why.
pub fn safe_sentence(checks: &Checks, panel: &Panel) -> String {
    let mut parts = Vec::new();
    match checks.ltl_rules {
        Some(n) => parts.push(format!(
            "every LTL rule holds ({n} rule{})",
            if n == 1 { "" } else { "s" }
        )),
        None => parts.push("the LTL rules were not checked (TempCheck is off)".to_string()),
    }
    if checks.fsm {
        parts.push("every step is legal for the safety automaton".to_string());
    } else if matches!(panel.reserved_section("fsm"), Ok(None)) {
        parts.push("no safety automaton was checked (the spec has no `[fsm]` section)".to_string());
    } else {
        parts.push("the safety automaton was not checked (AutoCheck is off)".to_string());
    }
    if checks.reach {
        parts.push("every step is reachable for the arm".to_string());
    }
    format!("safe: {}.", parts.join("; "))
}

/// Compiler-style rendering: the plan with the violating step marked, then
/// each violation with its rule, cause, clauses and the suggested edit.
/// Names from the spec and the plan print through
/// [`panelshield_ir::text::escape`].
pub fn render(
    panel: &Panel,
    plan: &Plan,
    state: &super::StateChoice,
    doc: &VerifyDocument,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "plan of {} steps on panel {} from {}",
        plan.len(),
        panel.name(),
        state
    );
    let first = doc.earliest().map(|v| v.idx);
    if first == Some(0) {
        let _ = writeln!(s, "  --> 0  (initial state)");
    }
    for (i, step) in plan.steps.iter().enumerate() {
        let idx = i + 1;
        let bad: Vec<std::borrow::Cow<'_, str>> = doc
            .violations
            .iter()
            .filter(|v| v.idx == idx)
            .map(|v| escape(&v.rule))
            .collect();
        let marker = if Some(idx) == first {
            "-->"
        } else if bad.is_empty() {
            "   "
        } else {
            " ! "
        };
        let _ = write!(s, "  {marker} {idx:>2}  {step}");
        if !bad.is_empty() {
            let _ = write!(s, "    ← {}", bad.join(", "));
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s);
    if doc.safe {
        let _ = writeln!(s, "{}", safe_sentence(&doc.checked, panel));
        return s;
    }
    for v in &doc.violations {
        let at = if v.idx == 0 {
            "initial state".to_string()
        } else {
            format!("step {}", v.idx)
        };
        let _ = writeln!(s, "error[{}:{}]: {at}", v.tag.as_str(), escape(&v.rule));
        let _ = writeln!(s, "  cause: {}", escape(&v.cause.sentence));
        if let Some(f) = v.cause.fields.get("formula") {
            let _ = writeln!(s, "  rule:  {f}");
            if let Some(sp) = &v.subformula_span
                && let (Some(pre), Some(mid)) = (f.get(..sp.start), f.get(sp.clone()))
            {
                let pad = pre.chars().count();
                let len = mid.chars().count().max(1);
                let _ = writeln!(
                    s,
                    "         {}{} responsible subformula",
                    " ".repeat(pad),
                    "^".repeat(len)
                );
            }
        }
        for c in &v.support {
            let _ = writeln!(
                s,
                "  manual {} ({}): {}",
                escape(&c.id),
                escape(&c.source),
                escape(&c.text)
            );
        }
    }
    if let Some(o) = &doc.counterexample {
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "counterexample Ω: tag={} idx={} rule={}",
            o.tag.as_str(),
            o.idx,
            escape(&o.rule)
        );
        let _ = writeln!(s, "  suggested edit: {}", escape(&o.edit.text));
    }
    let n = doc.violations.len();
    let _ = writeln!(
        s,
        "\n{n} violation{}; the plan is rejected.",
        if n == 1 { "" } else { "s" }
    );
    s
}
