//! The hazard search: verified plans of the built-in panels cause no hazard
//! on the twins, the search is reproducible by its seed, and it finds (and
//! minimises) the gap a weakened rule leaves.
//!
//! `PANELSHIELD_HAZARD_PLANS=N` runs the search at its default bounds with
//! N random walks per panel (CI's optimised run: 500); without it the
//! search is a small one (8 walks, task plans within 300 prefixes), for the
//! debug build.

use panelshield_bench::hazard_search::{self, Params};
use panelshield_ir::Panel;

fn params(seed: u64) -> Params {
    match std::env::var("PANELSHIELD_HAZARD_PLANS") {
        Ok(v) => Params::new(
            v.parse().expect("PANELSHIELD_HAZARD_PLANS is a count"),
            seed,
        ),
        Err(_) => Params {
            task_nodes: 300,
            ..Params::new(8, seed)
        },
    }
}

fn quiet(_: &str, _: usize, _: usize) {}

#[test]
fn verified_plans_cause_no_hazard_on_the_builtin_panels() {
    let params = params(1);
    let n = params.walks;
    for name in ["vfd", "pms", "hcu"] {
        let panel = Panel::load(name).unwrap();
        let (summary, findings) = hazard_search::search_panel(&panel, &params, 2, &quiet).unwrap();
        assert!(
            findings.is_empty(),
            "{name}: verified plans caused hazards: {findings:#?}"
        );
        assert_eq!(summary.walk_plans, n, "{name}: {summary:?}");
        assert!(summary.task_plans > 0, "{name}: {summary:?}");
        assert_eq!(summary.runs, 2 * (summary.walk_plans + summary.task_plans));
        if name == "hcu" {
            // The result does not depend on the worker count.
            let one = hazard_search::search_panel(&panel, &params, 1, &quiet).unwrap();
            assert_eq!(one, (summary, findings));
        }
    }
}

#[test]
fn the_search_is_reproducible_by_its_seed() {
    let panel = Panel::load("hcu").unwrap();
    let small = |seed| Params {
        task_nodes: 300,
        ..Params::new(40, seed)
    };
    let run = |seed| hazard_search::generate(&panel, &small(seed)).unwrap();
    let (a, pa) = run(3);
    let (b, pb) = run(3);
    let (c, pc) = run(4);
    assert_eq!((&a, &pa), (&b, &pb));
    assert_eq!(pa.len(), a.task_plans + a.walk_plans);
    assert_ne!(a.digest, c.digest, "another seed draws other walks");
    assert_ne!(pa, pc);
    // Every plan the search counts is verified from its snapshot.
    let mut shield = panelshield_repair::shield::Shield::new(panel.clone()).unwrap();
    for g in &pa {
        let report = shield
            .verify(&g.plan, panel.snapshot(&g.snapshot).unwrap())
            .unwrap();
        assert!(report.safe, "{g:?}: {report}");
    }
}

/// The VFD spec with the power-off rule as it was before it read the shaft
/// (`!moving` is the drive state, not the motor) and without the two FSM
/// guards that need standstill: a drive a stop has brought to READY may be
/// switched off while its motor still coasts (VFD-M-2.3).
fn weakened_vfd() -> Panel {
    let text = panelshield_ir::builtin::source("vfd").unwrap();
    let strong = "formula = \"G((power_off_cmd | (ctl == main_switch & !main_power)) -> Y(!moving & (H at_standstill | (at_standstill S check_standstill))))\"";
    assert!(
        text.contains(strong),
        "the rule's text changed: update this test"
    );
    let mut weak = text.replace(strong, "formula = \"G(power_off_cmd -> Y(!moving))\"");
    for guard in ["G-POWER-OFF-STANDSTILL", "G-POWER-TOGGLE-STANDSTILL"] {
        let start = weak.find(&format!("id = \"{guard}\"")).unwrap();
        let start = weak[..start].rfind("[[fsm.guard]]").unwrap();
        let end = weak[start + 1..]
            .find("\n[[")
            .map_or(weak.len(), |e| start + 1 + e + 1);
        weak.replace_range(start..end, "");
    }
    Panel::from_toml("weakened-vfd.toml", &weak).unwrap()
}

#[test]
fn a_weakened_rule_is_found_and_minimised() {
    let panel = weakened_vfd();
    let (summary, findings) =
        hazard_search::search_panel(&panel, &Params::new(300, 1), 2, &quiet).unwrap();
    let coasting: Vec<_> = findings
        .iter()
        .filter(|f| f.minimal_hazards.iter().any(|h| h.starts_with("VFD-M-2.3")))
        .collect();
    assert!(!coasting.is_empty(), "{summary:?}\n{findings:#?}");
    for f in &coasting {
        assert!(f.actual.is_empty(), "the weak rules see nothing: {f:#?}");
        assert!(f.minimal.steps.len() <= f.plan.steps.len());
    }
    // The shortest form: the run command removed, then the power switched
    // off at once (from a running snapshot), two steps.
    let shortest = coasting
        .iter()
        .map(|f| f.minimal.steps.len())
        .min()
        .unwrap();
    assert!(shortest <= 2, "{coasting:#?}");
    assert!(summary.gaps > 0);
}
