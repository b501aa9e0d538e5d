//! After warm-up, monitor steps allocate nothing: an instrumented global
//! allocator sees zero allocations (and zero bytes) during the steps.
//! (The workspace forbids `unsafe`, so the counting allocator comes from
//! the `stats_alloc` crate.)

use std::alloc::System;

use panelshield_ltl::{AtomId, Automaton, Tri, parse};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// (allocations + reallocations, bytes allocated) while running `f`.
fn measure(f: impl FnOnce()) -> (usize, usize) {
    let region = Region::new(GLOBAL);
    f();
    let c = region.change();
    (
        c.allocations + c.reallocations,
        c.bytes_allocated + c.bytes_reallocated.max(0) as usize,
    )
}

#[test]
fn steps_after_warm_up_do_not_allocate() {
    let rules = [
        "G (start -> O ready_checked)",
        "G (a -> X b)",
        "G (req -> F[0,5] ack)",
        "G (open -> (!move S closed))",
        "G (x -> H[0,3] y) & F done",
        "G (speed <= 50 Hz | mode != AUTO) U[2,6] stop",
        "G (alarm -> Y Y quiet) & (p W q) & (p M q) & O F p",
        // More than 6 atoms: the sparse transition table.
        "G ((a1 & a2 & a3 & a4) -> O (a5 | a6 | a7 | a8))",
    ];
    // A trace over up to 8 atoms, cycling through values including unknown.
    let trace: Vec<Vec<Tri>> = (0..64)
        .map(|i| {
            (0..8)
                .map(|k| Tri::ALL[(i * (k + 2) + k * i / 3) % 3])
                .collect()
        })
        .collect();
    let global: Vec<Tri> = (0..16).map(|k| Tri::ALL[k % 3]).collect();
    let mut checked = 0;
    for src in rules {
        let f = parse(src).unwrap();
        let aut = Automaton::new(&f).unwrap();
        let mut cache = aut.create_cache();
        let map: Vec<u32> = (0..f.atoms().len() as u32).map(|k| (k * 3) % 16).collect();
        let first = trace[0].clone();
        let mut m = aut.monitor(&mut cache);
        // Warm-up: two passes build every state and transition the loop needs.
        for _ in 0..2 {
            m.reset();
            for s in &trace {
                m.step(s);
                m.step_mapped(&global, &map);
                m.step_with(|a: AtomId| first.get(a.index()).copied().unwrap_or(Tri::Unknown));
            }
        }
        let mut sink = 0usize;
        let (allocs, bytes) = measure(|| {
            for _ in 0..3 {
                m.reset();
                for s in &trace {
                    sink += m.step(s) as usize;
                    sink += m.step_mapped(&global, &map) as usize;
                    sink += m.step_with(|a: AtomId| {
                        first.get(a.index()).copied().unwrap_or(Tri::Unknown)
                    }) as usize;
                }
                sink += m.finish().map_or(0, |r| r.steps);
            }
        });
        assert_eq!((allocs, bytes), (0, 0), "allocations while stepping {src}");
        assert!(sink > 0);
        checked += 1;
    }
    assert_eq!(checked, rules.len());
    // The counter works: building an automaton does allocate.
    let (allocs, _) = measure(|| {
        let f = parse("G a").unwrap();
        let _ = Automaton::new(&f).unwrap();
    });
    assert!(allocs > 0, "the instrumented allocator counts nothing");
}
