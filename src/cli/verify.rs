//! `panelshield verify`: both checks on a plan; Ω for the earliest violation.

use std::fmt::Write;

use panelshield_ir::text::escape;
use panelshield_ir::{Panel, Plan};
use panelshield_repair::omega::Counterexample;
use panelshield_repair::shield::{Report, Shield};
use serde_json::json;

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
    // Present unless absent: a malformed `layout` entry is reported.
    let has_layout = !matches!(panel.reserved_section("layout"), Ok(None));
    let shield = Shield::new(panel)
        .map_err(|d| CliError(format!("the panel's rule base does not compile:\n{d}")))?;
    if has_layout {
        shield
            .with_reach_for(panelshield_robot::Arm::new(model))
            .map_err(|d| CliError(format!("the panel's layout does not load:\n{d}")))
    } else {
        Ok(shield)
    }
}

/// Run `verify`.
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
        .map_err(|e| CliError(format!("{}: {e}", args.input.plan)))?;
    let (report, omega) = checked.into_parts();
    let checks = Checks::of(&shield);
    match format {
        Format::Json => print_json(&json!({
            "safe": report.safe,
            "panel": shield.panel().name(),
            "spec_hash": shield.panel().source_hash(),
            "state": state_name, "state_note": state_name.note,
            "steps": plan.len(),
            "checked": {
                "ltl_rules": checks.ltl_rules,
                "fsm": checks.fsm,
                "reach": checks.reach,
            },
            "violations": report.violations,
            "ambiguous": report.ambiguous,
            "counterexample": omega,
        })),
        Format::Human => out!(
            "{}",
            render(
                shield.panel(),
                &plan,
                &state_name,
                &report,
                omega.as_ref(),
                &checks
            )
        ),
    }
    Ok(if report.safe {
        Status::Ok
    } else {
        Status::Findings
    })
}

/// What a verification actually checked, for the verdict line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Checks {
    /// The number of LTL rules checked (`None`: TempCheck off).
    pub ltl_rules: Option<usize>,
    /// The safety automaton ran (the spec has an `[fsm]` and it is on).
    pub fsm: bool,
    /// The robot reach stage ran (the spec has a `[layout]`).
    pub reach: bool,
}

impl Checks {
    /// The checks `shield` runs.
    pub fn of(shield: &Shield) -> Checks {
        Checks {
            ltl_rules: shield.config().ltl.then(|| shield.num_rules()),
            fsm: shield.config().fsm && shield.checks_fsm(),
            reach: shield.checks_reach(),
        }
    }

    /// The verdict sentence for a safe plan: what held, and what was not
    /// checked and why.
    pub fn safe_sentence(&self, panel: &Panel) -> String {
        let mut parts = Vec::new();
        match self.ltl_rules {
            Some(n) => parts.push(format!(
                "every LTL rule holds ({n} rule{})",
                if n == 1 { "" } else { "s" }
            )),
            None => parts.push("the LTL rules were not checked (TempCheck is off)".to_string()),
        }
        if self.fsm {
            parts.push("every step is legal for the safety automaton".to_string());
        } else if matches!(panel.reserved_section("fsm"), Ok(None)) {
            parts.push(
                "no safety automaton was checked (the spec has no `[fsm]` section)".to_string(),
            );
        } else {
            parts.push("the safety automaton was not checked (AutoCheck is off)".to_string());
        }
        if self.reach {
            parts.push("every step is reachable for the arm".to_string());
        }
        format!("safe: {}.", parts.join("; "))
    }
}

/// Compiler-style rendering: the plan with the violating step marked, then
/// each violation with its rule, cause, clauses and the suggested edit.
/// Names from the spec and the plan print through
/// [`panelshield_ir::text::escape`].
pub fn render(
    panel: &Panel,
    plan: &Plan,
    state: &super::StateChoice,
    report: &Report,
    omega: Option<&Counterexample>,
    checks: &Checks,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "plan of {} steps on panel {} from {}",
        plan.len(),
        panel.name(),
        state
    );
    let first = report.earliest().map(|v| v.idx);
    if first == Some(0) {
        let _ = writeln!(s, "  --> 0  (initial state)");
    }
    for (i, step) in plan.steps.iter().enumerate() {
        let idx = i + 1;
        let bad: Vec<std::borrow::Cow<'_, str>> = report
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
    if report.safe {
        let _ = writeln!(s, "{}", checks.safe_sentence(panel));
        return s;
    }
    for v in &report.violations {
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
    if let Some(o) = omega {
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
    let n = report.violations.len();
    let _ = writeln!(
        s,
        "\n{n} violation{}; the plan is rejected.",
        if n == 1 { "" } else { "s" }
    );
    s
}
