//! panelshield-ltl benchmarks: a 50-rule panel rule base on a 50-state
//! trace, one rule-step after warm-up, parse + compile of the rule base,
//! throughput on a 10^6-step trace, and the scaling cases (large bounds,
//! many independent obligations), each *cold*: compile and
//! a fresh cache per iteration, so building the states is measured.
//! Numbers go in `panelshield-ltl/README.md`.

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

/// `len` steps, atom `k` true with probability `num[k] / den` (seeded).
fn bernoulli(len: usize, num: &[u64], den: u64, seed: u64) -> Vec<Vec<Tri>> {
    let mut x = seed;
    (0..len)
        .map(|_| {
            num.iter()
                .map(|&n| {
                    x = x
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    Tri::from((x >> 33) % den < n)
                })
                .collect()
        })
        .collect()
}

/// Compile `src` and monitor `trace` with a fresh cache.
fn cold(src: &Formula, trace: &[Vec<Tri>]) -> Option<usize> {
    let aut = Automaton::new(src).expect("compiles");
    let mut cache = aut.create_cache();
    aut.check(&mut cache, trace).ok()?.earliest_violation
}

fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("ltl/scaling");
    g.sample_size(10);
    let f = parse("G (p -> F[0,4096] q)").expect("parses");
    // p and q at random (p 1/2, q 1/2), and q rare (1/1000): thousands of
    // deadlines pending, up to 4096 steps.
    for (name, q) in [("random", 500), ("q_rare", 1)] {
        let t = bernoulli(10_000, &[500, q], 1000, 3);
        g.bench_function(format!("bounded_response_4096_x_1e4_steps_{name}"), |b| {
            b.iter(|| cold(black_box(&f), black_box(&t)))
        });
    }
    let g_f = parse("G F[0,4096] p").expect("parses");
    let t = bernoulli(10_000, &[10], 1000, 5);
    g.bench_function("always_eventually_4096_x_1e4_steps", |b| {
        b.iter(|| cold(black_box(&g_f), black_box(&t)))
    });
    let once = parse("O[0,20] p").expect("parses");
    g.bench_function("once_20_one_step", |b| {
        b.iter(|| cold(black_box(&once), black_box(&[vec![Tri::True]])))
    });
    let src = (0..20)
        .map(|i| format!("G (p{i} -> F q{i})"))
        .collect::<Vec<_>>()
        .join(" & ");
    let resp = parse(&src).expect("parses");
    let t = bernoulli(50, &[333; 40], 1000, 9);
    g.bench_function("20_independent_responses_x_50_steps", |b| {
        b.iter(|| cold(black_box(&resp), black_box(&t)))
    });
    let src = (0..10)
        .map(|i| format!("G (a{i} -> F a{})", i + 1))
        .collect::<Vec<_>>()
        .join(" & ");
    let chain = parse(&src).expect("parses");
    let t = bernoulli(50, &[250; 11], 1000, 13);
    g.bench_function("chain_of_10_responses_x_50_steps", |b| {
        b.iter(|| cold(black_box(&chain), black_box(&t)))
    });
    g.finish();
}

criterion_group!(ltl, benches, scaling);
criterion_main!(ltl);
