//! The search's memory is bounded in bytes: a panel of many controls,
//! whose every prefix has many successors, stops the search with "search
//! budget exhausted" at the budget instead of taking gigabytes, and a
//! search that fits its budget is unchanged by it.

use panelshield_repair::Shield;
use panelshield_repair::search::{SearchBounds, SearchError, search};
use panelshield_test_support::specs::buttons;

#[test]
fn the_search_stops_at_its_byte_budget() {
    let panel = panelshield_ir::Panel::from_toml("buttons.toml", &buttons(40)).unwrap();
    let (s0, _) = panel
        .model
        .abstract_snapshot(panel.snapshot("off").unwrap())
        .unwrap();
    let far: Vec<String> = (6..30).map(|i| format!("v{i}")).collect();
    let far = panel.parse_prop(&far.join(" & ")).unwrap();
    let mut shield = Shield::new(panel).unwrap();
    // Eight buttons: every subset of lamps fits in the smallest budget.
    let small = panelshield_ir::Panel::from_toml("buttons.toml", &buttons(8)).unwrap();
    let near = small
        .parse_prop("v0 & v1 & v2 & v3 & v4 & v5 & v7")
        .unwrap();
    let (small_s0, _) = small
        .model
        .abstract_snapshot(small.snapshot("off").unwrap())
        .unwrap();
    let mut small = Shield::new(small).unwrap();
    for mib in [1usize, 4, 16] {
        let budget = mib << 20;
        let bounds = SearchBounds {
            max_bytes: budget,
            ..Default::default()
        };
        match search(&mut shield, &s0, &far, bounds) {
            Err(SearchError::BudgetExhausted {
                bytes,
                budget: b,
                nodes,
                ..
            }) => {
                assert_eq!(b, budget);
                // Stopped by the prefix that passed the budget: over it by
                // less than one prefix's bytes.
                assert!(
                    bytes > budget && bytes < budget + 4096,
                    "{bytes} for {budget}"
                );
                assert!(nodes > 0);
                let msg = SearchError::BudgetExhausted {
                    bytes,
                    budget,
                    nodes,
                    depth: 1,
                }
                .to_string();
                assert!(msg.starts_with("search budget exhausted"), "{msg}");
            }
            other => panic!("{mib} MiB: {other:?}"),
        }
        // A plan within the budget is found as without one: the shortest.
        let plan = search(&mut small, &small_s0, &near, bounds).unwrap();
        assert_eq!(plan.steps.len(), 7, "{mib} MiB");
    }
}
