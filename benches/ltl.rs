//! panelshield-ltl benchmarks: a 50-rule panel rule base on a 50-state
//! trace, one rule-step after warm-up, parse + compile of the rule base,
//! and throughput on a 10^6-step trace. Numbers go in
//! `panelshield-ltl/README.md`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use panelshield_ltl::{Automaton, Cache, Formula, Tri, parse};

/// Fifty rules of the shapes a panel rule base has: invariants,
/// precedence (`O`, `Y`, `S`), bounded response, interlocks over
/// comparisons, weak/strong until, past windows.
const RULES: [&str; 50] = [
    "G (start -> O ready_checked)",
    "G (moving -> door_closed)",
    "G !(door_open & moving)",
    "G (start -> Y ready_checked)",
    "G (estop -> X !moving)",
    "G (fault -> F[0,5] alarm)",
    "G (req -> F[1,3] ack)",
    "G (start -> (!fault S reset))",
    "G (running -> H[0,3] power_on)",
    "G (direction == REV -> speed <= 50 Hz)",
    "G (mode != LOCAL -> !key_inserted)",
    "G (moving -> O[0,10] start)",
    "G (stop -> X !running)",
    "!start W ready_checked",
    "G (alarm -> (alarm W ack))",
    "G (reset -> (Y fault | Y alarm))",
    "G (brake -> !moving)",
    "G (running -> (power_on & estop_released))",
    "G (start -> (mode == AUTO | mode == MANUAL))",
    "G !(direction == FWD & direction == REV)",
    "G (temp < 80 degC | !running)",
    "G (pressure_ok | !start)",
    "G (button_pressed -> X (light_green | light_red))",
    "G (light_green -> running)",
    "G (light_red -> (fault | stop))",
    "G (start -> F[0,10] running)",
    "G (moving -> speed > 0)",
    "G (interlock -> !moving)",
    "G (released -> O[1,5] interlock)",
    "G (locked -> !door_open)",
    "G (door_open -> Z (door_open | door_closed))",
    "G (estop -> G[0,3] !running)",
    "G (confirm -> O button_pressed)",
    "G ((running & fault) -> X stop)",
    "G (start -> !O[1,3] stop)",
    "G (start -> (ready_checked T !fault))",
    "G (mode == MANUAL -> (!running | key_inserted))",
    "F stop -> O start",
    "G (direction == REV -> Y speed <= 50 Hz)",
    "G (fault -> (!start W reset))",
    "G (ack -> O alarm)",
    "G (power_on -> (H[0,2] !fault | reset))",
    "G (start -> X (running | fault))",
    "G (running -> (running S start))",
    "G ((door_open & X door_closed) -> X X (locked | !locked))",
    "G (key_inserted -> (mode != LOCAL | !start))",
    "G (speed <= 50 Hz | mode == AUTO)",
    "G ((light_green & light_red) -> fault)",
    "G (stop -> F[0,8] !moving)",
    "G (moving -> (door_closed S (guard_closed & door_closed)))",
];

struct Rule {
    aut: Automaton,
    cache: Cache,
    map: Vec<u32>,
}

/// Parse and compile the rule base; `names` collects the global atom table.
fn compile(names: &mut Vec<String>) -> Vec<Rule> {
    RULES
        .iter()
        .map(|src| {
            let f: Formula = parse(src).expect("rule parses");
            let map = f
                .atoms()
                .iter()
                .map(|a| {
                    let key = a.to_string();
                    let i = names.iter().position(|n| *n == key).unwrap_or_else(|| {
                        names.push(key);
                        names.len() - 1
                    });
                    i as u32
                })
                .collect();
            let aut = Automaton::new(&f).expect("rule compiles");
            let cache = aut.create_cache();
            Rule { aut, cache, map }
        })
        .collect()
}

/// A deterministic panel-like trace: atoms change rarely.
fn trace(atoms: usize, len: usize, seed: u64) -> Vec<Vec<Tri>> {
    let mut x = seed;
    let mut state: Vec<Tri> = (0..atoms).map(|k| Tri::from(k % 3 == 0)).collect();
    (0..len)
        .map(|_| {
            for v in &mut state {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                if (x >> 33) % 100 < 3 {
                    *v = !*v;
                }
            }
            state.clone()
        })
        .collect()
}

fn run_all(rules: &mut [Rule], trace: &[Vec<Tri>]) -> usize {
    let mut violated = 0;
    for r in rules.iter_mut() {
        let mut m = r.aut.monitor(&mut r.cache);
        for s in trace {
            m.step_mapped(s, &r.map);
        }
        if let Ok(rep) = m.finish()
            && rep.earliest_violation.is_some()
        {
            violated += 1;
        }
    }
    violated
}

fn benches(c: &mut Criterion) {
    let mut names = Vec::new();
    let mut rules = compile(&mut names);
    let short = trace(names.len(), 50, 7);
    // Warm-up: the caches learn the states this trace needs.
    run_all(&mut rules, &short);

    c.bench_function("ltl/rule_base_50_rules_x_50_states", |b| {
        b.iter(|| run_all(black_box(&mut rules), black_box(&short)))
    });

    {
        let r = &mut rules[0];
        let mut m = r.aut.monitor(&mut r.cache);
        let letters = [
            short[0].clone(),
            short[1].clone(),
            short[2].clone(),
            short[3].clone(),
        ];
        for l in &letters {
            m.step_mapped(l, &r.map);
        }
        let mut i = 0;
        c.bench_function("ltl/one_rule_step_warm", |b| {
            b.iter(|| {
                i = (i + 1) & 3;
                m.step_mapped(black_box(&letters[i]), &r.map)
            })
        });
    }

    c.bench_function("ltl/parse_and_compile_50_rules", |b| {
        b.iter(|| {
            let mut n = Vec::new();
            black_box(compile(&mut n).len())
        })
    });

    let long = trace(names.len(), 1_000_000, 11);
    run_all(&mut rules, &long);
    let mut g = c.benchmark_group("ltl/throughput");
    g.sample_size(10);
    g.throughput(Throughput::Elements(50 * 1_000_000));
    g.bench_function("50_rules_x_1e6_steps", |b| {
        b.iter(|| run_all(black_box(&mut rules), black_box(&long)))
    });
    g.finish();
}

criterion_group!(ltl, benches);
criterion_main!(ltl);
