//! Stream states into an LTL monitor, one at a time, as a runtime monitor
//! on a live panel would: here the states come from simulating a VFD plan,
//! labelled with the atoms of one rule of the panel.
//!
//! `cargo run --example stream_monitor`

use std::error::Error;
use std::io::Write;

use panelshield::ir::{Plan, Step};
use panelshield::ltl::{self, Automaton, PrefixVerdict};

fn main() -> Result<(), Box<dyn Error>> {
    run(&mut std::io::stdout().lock())
}

/// The example's work, writing to `out` (the examples test calls it).
pub fn run(out: &mut dyn Write) -> Result<(), Box<dyn Error>> {
    let panel = panelshield::ir::Panel::load("vfd")?;
    let model = &panel.model;
    // Any LTLf formula over the panel's atoms: "the direction never goes
    // between FWD and REV in one step".
    let f = ltl::parse(
        "G ((direction == FWD -> WX (direction != REV)) & (direction == REV -> WX (direction != FWD)))",
    )?;
    let atoms = f
        .atoms()
        .iter()
        .map(|a| model.resolve_atom(&a.name, a.comparison()))
        .collect::<Result<Vec<_>, _>>()?;
    let aut = Automaton::new(&f)?;
    let mut cache = aut.create_cache();
    let mut monitor = aut.monitor(&mut cache);

    let z = panel
        .snapshot("ready_local")
        .ok_or("snapshot ready_local")?;
    let (s0, _) = model.abstract_snapshot(z)?;
    let plan = Plan::new(vec![
        Step::selector("direction_selector", "FWD"),
        Step::selector("direction_selector", "OFF"),
        Step::selector("direction_selector", "REV"),
        Step::selector("direction_selector", "FWD"),
        Step::selector("direction_selector", "OFF"),
    ]);
    let run = model.simulate(&s0, &plan)?;
    let mut row = vec![ltl::Tri::Unknown; atoms.len()];
    for i in 0..run.num_states() {
        // Λ: the value of each of the formula's atoms in state i.
        for (k, a) in atoms.iter().enumerate() {
            row[k] = a.eval(run.state(i), run.facts(i), model.derived());
        }
        let verdict = monitor.step(&row);
        let step = run
            .step(i)
            .map_or("initial state".to_string(), |s| s.to_string());
        writeln!(out, "{i}: {step:<40} {verdict:?}")?;
        if verdict == PrefixVerdict::ViolatedForGood {
            writeln!(
                out,
                "violated for good at state {i}; no continuation can repair it"
            )?;
            break;
        }
    }
    let report = monitor.finish()?;
    writeln!(
        out,
        "verdict {:?}, earliest violation {:?}",
        report.verdict, report.earliest_violation
    )?;
    Ok(())
}
