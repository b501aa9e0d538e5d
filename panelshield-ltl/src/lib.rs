//! LTL on finite traces (LTLf) with past operators, for PanelShield's
//! temporal checker: a parser and printer, a reference semantics, and an
//! incremental monitor that reports the exact earliest violation.
//!
//! # What this crate guarantees
//!
//! * **Exact verdicts.** For every formula and every non-empty trace of
//!   three-valued steps, the monitor's final verdict is the Kleene value of
//!   the formula at step 0 under the semantics below ([`holds`]), and its
//!   earliest violation index is the smallest bad prefix as defined below —
//!   equal, not approximated. Both are checked exhaustively against the
//!   reference semantics and an independent tableau oracle on small
//!   formulas and traces, and by property tests on larger ones.
//! * **Incremental and allocation-free after warm-up.** [`Monitor::step`]
//!   reads one state valuation and returns the four-valued verdict on the
//!   prefix so far. Once the automaton states a trace needs are cached, a
//!   step is a letter-index computation and one table load, with no heap
//!   allocation (a counting-allocator test checks this).
//! * **No panics, bounded recursion.** Every input is either accepted or
//!   rejected with an error carrying a byte span; nesting deeper than
//!   [`MAX_DEPTH`] (or a tree deeper than [`MAX_TREE_DEPTH`]) is an error,
//!   not a stack overflow. Empty traces are an
//!   error ([`TraceError::Empty`]).
//! * **Round trip.** `parse(&f.to_string())` equals `f` (modulo spans) for
//!   every formula (property test and fuzz target).
//!
//! The crate knows nothing about panels or robots: atoms are opaque
//! propositions whose values the caller supplies.
//!
//! # Example
//!
//! ```
//! use panelshield_ltl::{parse, Automaton, PrefixVerdict, Tri, Verdict, ViolationKind};
//!
//! // "Whenever `start` holds, `ready_checked` must have held at or before it."
//! let f = parse("G (start -> O ready_checked)")?;
//! let start = f.lookup_atom("start").unwrap().index();
//! let ready = f.lookup_atom("ready_checked").unwrap().index();
//! let step = |s: bool, r: bool| {
//!     let mut v = vec![Tri::False; f.atoms().len()];
//!     v[start] = s.into();
//!     v[ready] = r.into();
//!     v
//! };
//! let trace = vec![step(false, false), step(false, false), step(true, false)];
//!
//! let aut = Automaton::new(&f)?;
//! let mut cache = aut.create_cache(); // reuse across plans
//! let mut m = aut.monitor(&mut cache);
//! assert_eq!(m.step(&trace[0]), PrefixVerdict::PresumablyTrue);
//! assert_eq!(m.step(&trace[1]), PrefixVerdict::PresumablyTrue);
//! assert_eq!(m.step(&trace[2]), PrefixVerdict::ViolatedForGood);
//! let report = m.finish()?;
//! assert_eq!(report.verdict, Verdict::Violated);
//! assert_eq!(report.earliest_violation, Some(2));
//! assert_eq!(report.kind, Some(ViolationKind::Prefix));
//!
//! let why = panelshield_ltl::explain(&f, &trace)?.unwrap();
//! assert_eq!(why.subformula, "O ready_checked");
//! assert_eq!(why.cause, "`start` held at step 2 but `ready_checked` never held at or before step 2");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Syntax
//!
//! The syntax is that of flloat / LTLf2DFA (same operators, same precedence)
//! extended with past, weak and bounded operators and Spot-style aliases, so
//! formulas from that ecosystem parse unchanged.
//!
//! ```text
//! formula  = imp [ "<->" imp ] ;                      (* not associative *)
//! imp      = or { "->" or } ;                         (* left-assoc., as flloat *)
//! or       = and { ( "|" | "||" ) and } ;             (* left-assoc. *)
//! and      = until { ( "&" | "&&" ) until } ;         (* left-assoc. *)
//! until    = release [ ( "U" [ bounds ] | "W" | "S" ) until ] ;   (* right-assoc. *)
//! release  = unary [ ( "R" | "M" | "T" ) release ] ;  (* right-assoc. *)
//! unary    = unop unary | primary ;
//! unop     = "!" | "~" | "X" | "WX" | "N" | "Y" | "Z" | "WY"
//!          | ( "F" | "G" | "O" | "H" ) [ bounds ] | "<>" | "[]" ;
//! primary  = "true" | "false" | "last" | "end" | atom | "(" formula ")" ;
//! bounds   = "[" int "," int "]" ;                    (* lo <= hi <= MAX_BOUND *)
//! atom     = name [ cmp value ] ;
//! cmp      = "==" | "!=" | "<" | "<=" | ">" | ">=" ;
//! value    = word | [ "-" ] number [ unit ] ;
//! unit     = ( "%" | word ) { "/" word } ;            (* first word not a keyword *)
//! name     = /[a-z_][a-z0-9_]*/ ;                     (* not a keyword *)
//! word     = /[A-Za-z_][A-Za-z0-9_]*/ ;
//! number   = /[0-9]+(\.[0-9]+)?/ ;
//! int      = /[0-9]+/ ;
//! ```
//!
//! * Keywords: `true false last end` (also capitalised or all upper case)
//!   and `X WX N F G U R W M Y Z WY O H S T`. A keyword is never an atom;
//!   operators must be separated from their operands (`G F a`, `G(F a)`,
//!   not `GFa`). Whitespace is free elsewhere. `N` is `WX`, `WY` is `Z`,
//!   `[]` is `G`, `<>` is `F`, `~` is `!`, `&&`/`||` are `&`/`|`.
//! * Precedence, loosest first: `<->`, `->`, `|`, `&`, the until group
//!   `U U[a,b] W S`, the release group `R M T`, then the unary operators.
//!   So `a U b R c` is `a U (b R c)` and `F a U b` is `(F a) U b`.
//!   `a -> b -> c` is `(a -> b) -> c` as in flloat (Spot reads it the other
//!   way, so write the parentheses); a chain `a <-> b <-> c` is rejected
//!   because flloat gives it the non-binary meaning "all equal".
//! * Atoms are names `[a-z_][a-z0-9_]*` and comparisons `name OP value`,
//!   e.g. `door_open`, `direction == REV`, `mode != LOCAL`,
//!   `speed_hz <= 50`, `speed <= 50 Hz`, `t >= 2.5s`, `level < 80 %`,
//!   `v < 0.5 m/s`. A unit directly follows the number (with or without a
//!   space) and is `%` or a word that is not a keyword, optionally
//!   continued by `/word` segments; a unit cannot be a keyword (write
//!   `degF`, not `F`). Numbers are finite; `-0` is `0`. Identical atoms
//!   (same name, operator, value and unit, whatever the spacing) share one
//!   [`AtomId`]; the atom table is [`Formula::atoms`].
//! * Comparisons are opaque propositions: the crate does not know that
//!   `speed <= 50` implies `speed <= 60`. Satisfiability and implication
//!   ([`is_satisfiable`], [`implies`]) treat every atom as independent.
//! * [`MAX_DEPTH`] (256) bounds the nesting depth (parentheses, unary and
//!   right-associative operators); the operands of a left-associative
//!   chain such as `a | b | c` do not nest, and [`MAX_TREE_DEPTH`] (1024)
//!   bounds the depth of the tree they build. [`MAX_BOUND`] (4096) bounds
//!   the bounds.
//!
//! # Semantics
//!
//! A trace `π = π_0 … π_{n-1}` is a non-empty sequence of steps; each step
//! gives every atom a value in [`Tri`] (`True`, `False`, `Unknown`). The
//! value `φ(i)` of a formula at step `i` is a [`Tri`] computed with
//! Kleene's strong connectives (`∧` = minimum and `∨` = maximum in
//! `False < Unknown < True`, `¬` swaps `True` and `False`); "or over a
//! range" is false on an empty range and "and over a range" is true. This
//! is De Giacomo & Vardi's LTLf when every atom is known.
//!
//! | formula | value at step `i` |
//! |---|---|
//! | `p` | `π_i(p)` |
//! | `true`, `false` | constants |
//! | `last` | true iff `i = n-1` |
//! | `end` | false (it holds only on the empty trace, as flloat's `G false`) |
//! | `!φ`, `φ & ψ`, `φ \| ψ` | Kleene `¬`, `∧`, `∨` |
//! | `φ -> ψ` | `¬φ(i) ∨ ψ(i)` |
//! | `φ <-> ψ` | `(¬φ(i) ∨ ψ(i)) ∧ (φ(i) ∨ ¬ψ(i))` |
//! | `X φ` (strong next) | `φ(i+1)` if `i+1 < n`, else false |
//! | `WX φ`, `N φ` (weak next) | `φ(i+1)` if `i+1 < n`, else true |
//! | `F φ` | or over `j ∈ [i,n)` of `φ(j)` |
//! | `G φ` | and over `j ∈ [i,n)` of `φ(j)` |
//! | `φ U ψ` | or over `j ∈ [i,n)` of `ψ(j) ∧` (and over `k ∈ [i,j)` of `φ(k)`) |
//! | `φ R ψ` | and over `j ∈ [i,n)` of `ψ(j) ∨` (or over `k ∈ [i,j)` of `φ(k)`) |
//! | `φ W ψ` | and over `j ∈ [i,n)` of `(φ(j) ∨ ψ(j)) ∨` (or over `k ∈ [i,j)` of `ψ(k)`), i.e. `ψ R (φ ∨ ψ)` |
//! | `φ M ψ` | or over `j ∈ [i,n)` of `(φ(j) ∧ ψ(j)) ∧` (and over `k ∈ [i,j)` of `ψ(k)`), i.e. `ψ U (φ ∧ ψ)` |
//! | `Y φ` | `φ(i-1)` if `i > 0`, else false |
//! | `Z φ`, `WY φ` | `φ(i-1)` if `i > 0`, else true |
//! | `O φ` | or over `j ∈ [0,i]` of `φ(j)` |
//! | `H φ` | and over `j ∈ [0,i]` of `φ(j)` |
//! | `φ S ψ` | or over `j ∈ [0,i]` of `ψ(j) ∧` (and over `k ∈ (j,i]` of `φ(k)`) |
//! | `φ T ψ` | and over `j ∈ [0,i]` of `ψ(j) ∨` (or over `k ∈ (j,i]` of `φ(k)`) |
//! | `F[a,b] φ` | or over `j ∈ [i+a, min(i+b, n-1)]` of `φ(j)`: false if the trace ends before `i+a` |
//! | `G[a,b] φ` | and over the same window: vacuously true past the end |
//! | `O[a,b] φ` | or over `j ∈ [max(0,i-b), i-a]` of `φ(j)`: false if `i < a` |
//! | `H[a,b] φ` | and over the same window: vacuously true if `i < a` |
//! | `φ U[a,b] ψ` | or over `j ∈ [i+a, min(i+b,n-1)]` of `ψ(j) ∧` (and over `k ∈ [i,j)` of `φ(k)`) |
//!
//! Bounds count steps. `W` and `M` are Kleene duals (`¬(φ W ψ) = ¬φ M ¬ψ`),
//! as are `U`/`R`, `S`/`T`, `X`/`WX`, `Y`/`Z`, `F`/`G`, `O`/`H`. Kleene
//! logic has no excluded middle: `p | !p` is unknown when `p` is.
//!
//! # Verdicts and the earliest violation
//!
//! The **final verdict** on a trace is the value at step 0: `True` →
//! [`Verdict::Satisfied`], `False` → [`Verdict::Violated`], `Unknown` →
//! [`Verdict::Unknown`].
//!
//! A **continuation** of a prefix `π_0 … π_i` is any finite sequence of
//! further steps, including the empty one (stopping right at `i`). The
//! prefix is **bad** if no continuation makes the value at step 0 `True`.
//! Whether continuations may contain unknown atoms does not matter here:
//! Kleene logic is monotone in information, so if a continuation with
//! unknowns gave `True`, every two-valued refinement of it would too. For
//! two-valued traces this is the classical bad-prefix definition.
//!
//! The **earliest violation index** of a trace that is not satisfied is
//! the smallest `i` such that `π_0 … π_i` is bad, reported with
//! [`ViolationKind::Prefix`] when the verdict is violated. If the verdict
//! is violated but no prefix is bad — the violation comes only from the
//! trace ending, e.g. an unmet `F goal` — the index is the last step, with
//! [`ViolationKind::End`]. When the verdict is unknown the kind is
//! [`ViolationKind::Ambiguous`] and the index is the smallest bad prefix
//! if there is one, else the last step.
//!
//! The **prefix verdict** after each step is four-valued, as in RV-LTL
//! (Bauer, Leucker, Schallhart), extended to unknown atoms:
//!
//! * [`PrefixVerdict::ViolatedForGood`]: the prefix is bad;
//! * [`PrefixVerdict::SatisfiedForGood`]: every continuation, including
//!   ones with unknown atoms, gives `True`;
//! * [`PrefixVerdict::PresumablyTrue`]: the value would be `True` if the
//!   trace stopped now, but not for good;
//! * [`PrefixVerdict::PresumablyFalse`]: the value would be `False` *or
//!   `Unknown`* if the trace stopped now, but some continuation gives
//!   `True` ([`Monitor::value_if_ended`] tells which).
//!
//! An unknown atom can therefore make a prefix bad (the rule can no longer
//! be *shown* to hold), but never satisfied for good where a known value
//! would not.
//!
//! # The monitor
//!
//! [`Automaton::new`] compiles a formula into two negation-free two-valued
//! formulas over "atom is true" / "atom is false" literals (the dual-rail
//! encoding of Kleene logic, exact because every operator is an `or` or an
//! `and` over steps). A DFA state is a pair of canonical residual
//! obligations plus the memory of the past operators; states and
//! transitions are built lazily and cached in a [`Cache`], in the spirit of
//! regex-automata's hybrid engine. Bounded operators are not unrolled into
//! states: a pending `F[0,k] φ` is one deadline (nested deadlines of one
//! operator are merged, keeping the earliest), and a bounded past window
//! over a present-time child is a last-seen counter. Whether a
//! true-accepting state is still reachable is decided per state on demand
//! by a goal-directed search (a letter that would make the formula true if
//! the trace stopped, found by a small DPLL, is tried first), never by
//! enumerating the alphabet; the verdict is then a table lookup. A
//! top-level conjunction whose conjuncts fall into groups with disjoint
//! atoms is monitored as one DFA per group, combined on the fly
//! ([`Automaton::group_count`]): `k` independent `G(p_i -> F q_i)` cost
//! `k` DFAs of three states, not one DFA over the sets of pending
//! obligations; the joint verdict stays exact (groups that are each
//! satisfiable but only at lengths the others cannot match are caught by
//! an exact search over the joint states). One
//! [`Automaton`] is immutable and can be shared; a [`Cache`] is per thread
//! and reused across traces; a [`StreamMonitor`] owns its cache and an
//! `Arc` of the automaton, for streaming use. See the `automaton` module
//! source and the crate README for the construction's invariants and why
//! the earliest index stays exact.
//!
//! Limits: at most [`MAX_ATOMS`] (64) atoms per compiled formula. Deciding
//! that a prefix is bad is PSPACE-hard in general, so proving a state dead
//! explores its reachable closure; translating LTLf to a DFA is doubly
//! exponential in the worst case, and bounded windows with a lower bound
//! `lo > 0` cost `2^lo` states. Rule formulas of the usual shapes have a
//! handful of states, and windows `[0, B]` up to [`MAX_BOUND`] are linear
//! in `B`. A window with a large lower bound keeps one deadline per step,
//! none implying another: `G(F[B,B] p)` builds `B` states of up to `B`
//! deadlines each, so its cost is quadratic in `B` (seconds at
//! `B = MAX_BOUND`; the crate README has the measurements).
//!
//! Explanations ([`explain`]) are computed from the formula's structure and
//! the reference values on the trace, independently of the automaton.
#![deny(missing_docs)]

mod ast;
mod automaton;
mod columns;
mod dfa;
mod explain;
mod parse;
mod pnode;
mod print;
mod product;
mod residual;
mod sat;
mod search;
pub mod selfcheck;
mod semantics;

pub use ast::{
    Atom, AtomId, BinaryOp, Bounds, CmpOp, Formula, Literal, Node, NodeId, NodeKind, UnaryOp,
};
pub use automaton::{
    Automaton, Cache, CompileError, FinalReport, MAX_ATOMS, Monitor, MonitorState, PrefixVerdict,
    StateId, StreamMonitor, Verdict, ViolationKind,
};
pub use columns::{ColumnError, ExtraNames, TraceColumns};
pub use explain::{CheckError, Explanation, Report, check, explain};
/// Kleene three-valued truth (the `panelshield-tri` crate; the IR and the
/// LTL crate share this one type).
pub use panelshield_tri::Tri;
pub use parse::{MAX_BOUND, MAX_DEPTH, MAX_TREE_DEPTH, ParseError, parse};
pub use print::{binary_symbol, unary_symbol};
pub use sat::{are_disjoint, equivalent, find_model, implies, is_satisfiable, jointly_satisfiable};
pub use semantics::{Evaluation, TraceError, evaluate, holds};
