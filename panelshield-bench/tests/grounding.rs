//! The grounding stage from words alone, judged against goals it never
//! sees: the 300 benchmark instructions (the test set) and the
//! paraphrases (the development set, written without the benchmark's
//! wording).

use panelshield_bench::dataset;
use panelshield_bench::grounding::{self, Verdict};
use panelshield_ir::Panel;
use panelshield_repair::search::SearchBounds;

fn panels() -> Vec<Panel> {
    panelshield_ir::builtin::NAMES
        .into_iter()
        .map(|n| Panel::load(n).unwrap())
        .collect()
}

fn show(outcomes: &[grounding::Outcome]) {
    for o in outcomes {
        if matches!(o.verdict, Verdict::Wrong | Verdict::Abstained)
            || std::env::var_os("GROUNDING_ALL").is_some()
        {
            println!(
                "{:?} {} \"{}\"\n    truth    {:?}\n    grounded {:?} ({:?})\n    reason   {:?}",
                o.verdict, o.id, o.instruction, o.truth, o.grounded, o.source, o.reason
            );
        }
    }
}

/// All 300 with `PANELSHIELD_GROUNDING_FULL=1` (CI's release run), else
/// every sixth record (the debug run).
#[test]
fn benchmark_instructions_ground_from_their_words() {
    let panels = panels();
    let records = dataset::load("instructions.jsonl", dataset::BUILTIN, |n| {
        panels.iter().find(|p| p.name() == n)
    })
    .unwrap();
    let full = std::env::var_os("PANELSHIELD_GROUNDING_FULL").is_some();
    let cases: Vec<grounding::Case> = grounding::benchmark_cases(&records)
        .into_iter()
        .enumerate()
        .filter(|(i, _)| full || i % 6 == 0)
        .map(|(_, c)| c)
        .collect();
    let out = grounding::evaluate(&panels, &cases, SearchBounds::default());
    show(&out);
    println!("{}", grounding::markdown("benchmark", &out));
    let all = grounding::table(&out)[&("all".to_string(), 0)];
    assert_eq!(all.n, cases.len());
    // The bar: exact or equivalent ≥ 95 %, wrong ≤ 1 %.
    assert!(
        100 * all.wrong <= all.n,
        "{} wrong goals of {} (the bar is ≤ 1 %)",
        all.wrong,
        all.n
    );
    assert!(
        100 * (all.exact + all.equivalent) >= 95 * all.n,
        "{} exact or equivalent of {} (the bar is ≥ 95 %)",
        all.exact + all.equivalent,
        all.n
    );
}

/// The development set: every instruction that should not ground
/// abstains, and at most 2 of the others get a wrong goal.
#[test]
fn paraphrases_ground_or_abstain() {
    let panels = panels();
    let cases = grounding::parse_cases(grounding::PARAPHRASES).unwrap();
    assert!(cases.len() >= 40);
    let out = grounding::evaluate(&panels, &cases, SearchBounds::default());
    show(&out);
    println!("{}", grounding::markdown("paraphrases", &out));
    let grounded_out_of_scope: Vec<&str> = out
        .iter()
        .filter(|o| o.verdict == Verdict::Wrong && o.truth.is_none())
        .map(|o| o.id.as_str())
        .collect();
    assert!(
        grounded_out_of_scope.is_empty(),
        "out-of-scope instructions grounded: {grounded_out_of_scope:?}"
    );
    assert!(out.iter().any(|o| o.verdict == Verdict::RightlyAbstained));
    let all = grounding::table(&out)[&("all".to_string(), 0)];
    assert!(all.wrong <= 2, "{} wrong goals", all.wrong);
    let expect = all.n - all.rightly_abstained;
    assert!(
        100 * (all.exact + all.equivalent) >= 85 * expect,
        "{} exact or equivalent of {expect}",
        all.exact + all.equivalent
    );
}
