//! Scaling of the monitor on the formula families that used to blow up
//! (bounded operators with large bounds, many independent obligations):
//! prints one line per case with the wall time of a cold run (fresh cache:
//! compile, build the states the trace visits, verdicts), the number of
//! DFA states built and the cache's approximate memory.
//!
//! `cargo run --release -p panelshield-ltl --example ltl_scaling`
//! (the criterion benches in `benches/ltl.rs` measure the headline cases).

use std::time::Instant;

use panelshield_ltl::{Automaton, Tri, parse};

/// A small seeded generator (xorshift64*), so runs are repeatable.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn chance(&mut self, num: u64, den: u64) -> bool {
        self.next() % den < num
    }
}

fn case(name: &str, src: &str, trace: &[Vec<Tri>]) {
    // `ltl_scaling NAME` runs only the cases whose name contains NAME (to
    // measure one case's CPU time, e.g. with `perf stat`).
    if let Some(only) = std::env::args().nth(1)
        && !name.contains(&only)
    {
        return;
    }
    let f = parse(src).expect("formula");
    let start = Instant::now();
    let aut = Automaton::new(&f).expect("compile");
    let mut cache = aut.create_cache();
    let rep = aut.check(&mut cache, trace).expect("trace");
    let dt = start.elapsed();
    println!(
        "{name:<48} {:>6} steps {:>10.3} ms {:>7} states {:>9} KiB  {} {:?}",
        trace.len(),
        dt.as_secs_f64() * 1e3,
        aut.state_count(&cache),
        cache.memory_usage() / 1024,
        rep.verdict.as_str(),
        rep.earliest_violation,
    );
}

/// `len` steps over `atoms` atoms, atom `k` true with probability `p[k]`.
fn random(rng: &mut Rng, len: usize, p: &[(u64, u64)]) -> Vec<Vec<Tri>> {
    (0..len)
        .map(|_| {
            p.iter()
                .map(|&(n, d)| Tri::from(rng.chance(n, d)))
                .collect()
        })
        .collect()
}

fn main() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    // G(p -> F[0,B] q): atoms in order p, q.
    for b in [16, 20, 32, 256, 4096] {
        let t = random(&mut rng, 100, &[(1, 2), (1, 8)]);
        case(
            &format!("G(p -> F[0,{b}] q), q 1/8"),
            &format!("G (p -> F[0,{b}] q)"),
            &t,
        );
    }
    let t = random(&mut rng, 10_000, &[(1, 2), (1, 2)]);
    case(
        "G(p -> F[0,4096] q), random 1/2",
        "G (p -> F[0,4096] q)",
        &t,
    );
    let t = random(&mut rng, 10_000, &[(1, 2), (1, 1000)]);
    case("G(p -> F[0,4096] q), q 1/1000", "G (p -> F[0,4096] q)", &t);
    // p at every step, q every 4000 steps: deadlines up to 4000 pending.
    let t: Vec<Vec<Tri>> = (0..10_000)
        .map(|i| vec![Tri::True, Tri::from(i % 4000 == 3999)])
        .collect();
    case(
        "G(p -> F[0,4096] q), q every 4000",
        "G (p -> F[0,4096] q)",
        &t,
    );
    let t: Vec<Vec<Tri>> = (0..10_000)
        .map(|i| {
            vec![
                Tri::True,
                if i % 7 == 0 { Tri::Unknown } else { Tri::False },
            ]
        })
        .collect();
    case(
        "G(p -> F[0,4096] q), q false/unknown",
        "G (p -> F[0,4096] q)",
        &t,
    );
    case("O[0,20] p, one step", "O[0,20] p", &[vec![Tri::True]]);
    let t = random(&mut rng, 10_000, &[(1, 100)]);
    case("G(O[0,4096] p), p 1/100", "G (O[0,4096] p)", &t);
    case("G F[0,4096] p, p 1/100", "G F[0,4096] p", &t);
    case(
        "F[0,4096] G[0,4096] p, p 1/100",
        "F[0,4096] G[0,4096] p",
        &t,
    );
    let t = random(&mut rng, 10_000, &[(99, 100)]);
    case(
        "F[0,4096] G[0,4096] p, p 99/100",
        "F[0,4096] G[0,4096] p",
        &t,
    );
    case(
        "G(p -> F[1,20] q), 8 steps",
        "G (p -> F[1,20] q)",
        &random(&mut rng, 8, &[(1, 2), (1, 4)]),
    );
    case(
        "!stop U[4,4] ready, 1 step",
        "!stop U[4,4] ready",
        &[vec![Tri::False, Tri::True]],
    );
    for k in [6, 8, 10, 20, 32] {
        let src = (0..k)
            .map(|i| format!("G (p{i} -> F q{i})"))
            .collect::<Vec<_>>()
            .join(" & ");
        let probs: Vec<(u64, u64)> = (0..2 * k).map(|_| (1, 3)).collect();
        case(
            &format!("{k} x G(p_i -> F q_i), 1 step"),
            &src,
            &random(&mut rng, 1, &probs),
        );
        case(
            &format!("{k} x G(p_i -> F q_i), 50 steps"),
            &src,
            &random(&mut rng, 50, &probs),
        );
    }
    for k in [10, 20, 63] {
        let src = (0..k)
            .map(|i| format!("G (a{i} -> F a{})", i + 1))
            .collect::<Vec<_>>()
            .join(" & ");
        let probs: Vec<(u64, u64)> = (0..=k).map(|_| (1, 4)).collect();
        case(
            &format!("chain of {k} G(a_i -> F a_i+1), 50 steps"),
            &src,
            &random(&mut rng, 50, &probs),
        );
    }
    // Bounded windows with a large lower bound: a pending deadline per
    // step, none of which implies another.
    let t = random(&mut rng, 10_000, &[(1, 2)]);
    for b in [1200, 4096] {
        case(
            &format!("G(F[{b},{b}] p), 2 steps"),
            &format!("G (F[{b},{b}] p)"),
            &t[..2],
        );
    }
    case("G(F[4096,4096] p), p 1/2", "G (F[4096,4096] p)", &t);
    case("G(G[4096,4096] p), p 1/2", "G (G[4096,4096] p)", &t);
    // The same windows under a trigger: one pending window per `p`.
    let tr = random(&mut rng, 200, &[(1, 2), (1, 2)]);
    for op in ["F", "G"] {
        case(
            &format!("G(p -> {op}[4096,4096] q), 200 steps"),
            &format!("G (p -> {op}[4096,4096] q)"),
            &tr,
        );
    }
    // Nested G F alternation up to the depth limit.
    for k in [40, 80, 100] {
        let src = format!("{}p", "G F ".repeat(k));
        case(&format!("(G F)^{k} p, p 1/2"), &src, &t[..100]);
    }
}
