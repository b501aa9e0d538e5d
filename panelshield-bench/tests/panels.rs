//! The PMS and HCU panel specs.
//!
//! - They load with the counts issue 7 asks for, and every clause is cited.
//! - Every rule formula stays inside the LTL grammar as far as a small
//!   tokenizer/parser here can tell, and every atom it names resolves against
//!   the model (`Model::resolve_atom`), so no rule mentions a name that does
//!   not exist.
//! - Every task template has a reference plan from a named snapshot: the plan
//!   resolves step by step, its run reaches the goal with no ambiguous value
//!   on the way, and every LTL rule evaluates to true on the run. The LTL
//!   crate is not available to this test, so the rules are evaluated by a
//!   deliberately small reference evaluator below (three-valued LTLf with
//!   past operators, positions 0..=T, the semantics flloat uses). Each plan
//!   lists the rules it *exercises* (a rule whose trigger holds somewhere on
//!   the run, i.e. not vacuously satisfied); the test checks that list, so
//!   the documentation cannot drift from the plans.
//! - Ambiguous snapshots abstract to `Unknown` and keep the outcome unknown.
//! - A few device behaviours the manuals insist on (what Trans ignores, and
//!   the hazards the rules are there for).

use std::collections::BTreeSet;

use panelshield_bench::steps::{check, mode, observe, press, release, sel, set, wait};
use panelshield_ir::{Panel, Plan, Prop, Run, Step, Tri, Value};

fn panel(name: &str) -> Panel {
    match panelshield_bench::panels::load(name) {
        Ok(p) => p,
        Err(e) => panic!("panel {name} does not load:\n{e}"),
    }
}

// ---------------------------------------------------------------- steps

// ---------------------------------------------------------------- a small LTLf reference evaluator

mod ltl {
    //! Tokenizer, parser and three-valued evaluator for the rule formulas.
    //!
    //! Grammar and precedence follow the PanelShield LTL syntax (flloat
    //! style): `<->` < `->` (left-associative) < `|` < `&` < `U W S`
    //! (right-associative) < `R M T` (right-associative) < unary operators
    //! (`! X WX N Y Z WY F G O H`, the last four with optional `[a,b]`
    //! bounds). Because `->` associates differently here than in the IR's
    //! propositions, an unparenthesized chain `a -> b -> c` is rejected.

    use panelshield_ir::{CmpOp, Literal, Model, Prop, Run, Tri};

    /// Reserved words of the formula language.
    pub const KEYWORDS: &[&str] = &[
        "true", "false", "last", "end", "X", "WX", "N", "F", "G", "U", "R", "W", "M", "Y", "Z",
        "WY", "O", "H", "S", "T",
    ];

    fn is_keyword(w: &str) -> bool {
        KEYWORDS.contains(&w)
    }

    #[derive(Clone, Debug, PartialEq)]
    enum Tok {
        Word(String),
        Num(f64),
        Cmp(CmpOp),
        LParen,
        RParen,
        LBracket,
        RBracket,
        Comma,
        Not,
        And,
        Or,
        Implies,
        Iff,
        Percent,
        Minus,
        End,
    }

    fn lex(src: &str) -> Result<Vec<Tok>, String> {
        let b = src.as_bytes();
        let mut out = Vec::new();
        let mut i = 0;
        while i < b.len() {
            let rest = &src[i..];
            let (t, len) = match b[i] {
                c if c.is_ascii_whitespace() => {
                    i += 1;
                    continue;
                }
                c if c.is_ascii_alphabetic() || c == b'_' => {
                    let n = rest
                        .bytes()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == b'_')
                        .count();
                    (Tok::Word(rest[..n].to_string()), n)
                }
                c if c.is_ascii_digit() => {
                    let mut n = rest.bytes().take_while(u8::is_ascii_digit).count();
                    if rest[n..].starts_with('.')
                        && rest[n + 1..]
                            .bytes()
                            .next()
                            .is_some_and(|c| c.is_ascii_digit())
                    {
                        n += 1 + rest[n + 1..].bytes().take_while(u8::is_ascii_digit).count();
                    }
                    let v: f64 = rest[..n].parse().map_err(|e| format!("{e}"))?;
                    (Tok::Num(v), n)
                }
                _ if rest.starts_with("<->") => (Tok::Iff, 3),
                _ if rest.starts_with("->") => (Tok::Implies, 2),
                _ if rest.starts_with("==") => (Tok::Cmp(CmpOp::Eq), 2),
                _ if rest.starts_with("!=") => (Tok::Cmp(CmpOp::Ne), 2),
                _ if rest.starts_with("<=") => (Tok::Cmp(CmpOp::Le), 2),
                _ if rest.starts_with(">=") => (Tok::Cmp(CmpOp::Ge), 2),
                _ if rest.starts_with("&&") => (Tok::And, 2),
                _ if rest.starts_with("||") => (Tok::Or, 2),
                b'<' => (Tok::Cmp(CmpOp::Lt), 1),
                b'>' => (Tok::Cmp(CmpOp::Gt), 1),
                b'&' => (Tok::And, 1),
                b'|' => (Tok::Or, 1),
                b'!' | b'~' => (Tok::Not, 1),
                b'(' => (Tok::LParen, 1),
                b')' => (Tok::RParen, 1),
                b'[' => (Tok::LBracket, 1),
                b']' => (Tok::RBracket, 1),
                b',' => (Tok::Comma, 1),
                b'%' => (Tok::Percent, 1),
                b'-' => (Tok::Minus, 1),
                _ => {
                    let ch = rest.chars().next().unwrap_or('?');
                    return Err(format!("unexpected character {ch:?} at byte {i}"));
                }
            };
            out.push(t);
            i += len;
        }
        out.push(Tok::End);
        Ok(out)
    }

    type Bounds = Option<(usize, usize)>;

    /// A parsed formula; atoms index [`Formula::atoms`].
    #[derive(Clone, Debug)]
    pub enum Ltl {
        Const(bool),
        Last,
        Atom(usize),
        Not(Box<Ltl>),
        And(Box<Ltl>, Box<Ltl>),
        Or(Box<Ltl>, Box<Ltl>),
        Implies(Box<Ltl>, Box<Ltl>),
        Iff(Box<Ltl>, Box<Ltl>),
        Next(Box<Ltl>),
        WeakNext(Box<Ltl>),
        Yesterday(Box<Ltl>),
        WeakYesterday(Box<Ltl>),
        Eventually(Bounds, Box<Ltl>),
        Always(Bounds, Box<Ltl>),
        Once(Bounds, Box<Ltl>),
        Historically(Bounds, Box<Ltl>),
        Until(Bounds, Box<Ltl>, Box<Ltl>),
        WeakUntil(Box<Ltl>, Box<Ltl>),
        Release(Box<Ltl>, Box<Ltl>),
        StrongRelease(Box<Ltl>, Box<Ltl>),
        Since(Box<Ltl>, Box<Ltl>),
        Trigger(Box<Ltl>, Box<Ltl>),
    }

    /// An atom as written in a formula.
    #[derive(Clone, Debug)]
    pub struct RawAtom {
        pub name: String,
        pub cmp: Option<(CmpOp, Literal)>,
    }

    /// A parsed formula and its atoms.
    #[derive(Clone, Debug)]
    pub struct Formula {
        pub root: Ltl,
        pub atoms: Vec<RawAtom>,
    }

    struct Parser {
        toks: Vec<Tok>,
        pos: usize,
        atoms: Vec<RawAtom>,
    }

    fn bx(f: Ltl) -> Box<Ltl> {
        Box::new(f)
    }

    impl Parser {
        fn peek(&self) -> &Tok {
            &self.toks[self.pos]
        }
        fn bump(&mut self) -> Tok {
            let t = self.toks[self.pos].clone();
            if self.pos + 1 < self.toks.len() {
                self.pos += 1;
            }
            t
        }
        fn word(&self) -> Option<&str> {
            match self.peek() {
                Tok::Word(w) => Some(w),
                _ => None,
            }
        }
        fn formula(&mut self) -> Result<Ltl, String> {
            let l = self.imp()?;
            if *self.peek() == Tok::Iff {
                self.bump();
                let r = self.imp()?;
                if *self.peek() == Tok::Iff {
                    return Err("`<->` does not chain; add parentheses".into());
                }
                return Ok(Ltl::Iff(bx(l), bx(r)));
            }
            Ok(l)
        }
        fn imp(&mut self) -> Result<Ltl, String> {
            let mut l = self.or()?;
            let mut n = 0;
            while *self.peek() == Tok::Implies {
                self.bump();
                n += 1;
                if n > 1 {
                    return Err("unparenthesized `a -> b -> c`: the LTL grammar reads it left-associatively; add parentheses".into());
                }
                let r = self.or()?;
                l = Ltl::Implies(bx(l), bx(r));
            }
            Ok(l)
        }
        fn or(&mut self) -> Result<Ltl, String> {
            let mut l = self.and()?;
            while *self.peek() == Tok::Or {
                self.bump();
                let r = self.and()?;
                l = Ltl::Or(bx(l), bx(r));
            }
            Ok(l)
        }
        fn and(&mut self) -> Result<Ltl, String> {
            let mut l = self.until()?;
            while *self.peek() == Tok::And {
                self.bump();
                let r = self.until()?;
                l = Ltl::And(bx(l), bx(r));
            }
            Ok(l)
        }
        fn until(&mut self) -> Result<Ltl, String> {
            let l = self.release()?;
            match self.word() {
                Some("U") => {
                    self.bump();
                    let b = self.bounds()?;
                    let r = self.until()?;
                    Ok(Ltl::Until(b, bx(l), bx(r)))
                }
                Some("W") => {
                    self.bump();
                    let r = self.until()?;
                    Ok(Ltl::WeakUntil(bx(l), bx(r)))
                }
                Some("S") => {
                    self.bump();
                    let r = self.until()?;
                    Ok(Ltl::Since(bx(l), bx(r)))
                }
                _ => Ok(l),
            }
        }
        fn release(&mut self) -> Result<Ltl, String> {
            let l = self.unary()?;
            let op = match self.word() {
                Some(w @ ("R" | "M" | "T")) => w.to_string(),
                _ => return Ok(l),
            };
            self.bump();
            let r = self.release()?;
            Ok(match op.as_str() {
                "R" => Ltl::Release(bx(l), bx(r)),
                "M" => Ltl::StrongRelease(bx(l), bx(r)),
                _ => Ltl::Trigger(bx(l), bx(r)),
            })
        }
        fn bounds(&mut self) -> Result<Bounds, String> {
            if *self.peek() != Tok::LBracket {
                return Ok(None);
            }
            self.bump();
            let lo = self.whole()?;
            if self.bump() != Tok::Comma {
                return Err("expected `,` in bounds".into());
            }
            let hi = self.whole()?;
            if self.bump() != Tok::RBracket {
                return Err("expected `]` to close bounds".into());
            }
            if lo > hi {
                return Err(format!("empty bounds [{lo},{hi}]"));
            }
            Ok(Some((lo, hi)))
        }
        fn whole(&mut self) -> Result<usize, String> {
            match self.bump() {
                Tok::Num(v) if v.fract() == 0.0 && v >= 0.0 => Ok(v as usize),
                t => Err(format!("expected a whole number of steps, found {t:?}")),
            }
        }
        fn unary(&mut self) -> Result<Ltl, String> {
            if *self.peek() == Tok::Not {
                self.bump();
                return Ok(Ltl::Not(bx(self.unary()?)));
            }
            let Some(w) = self.word().map(str::to_string) else {
                return self.primary();
            };
            let f: fn(Ltl) -> Ltl = match w.as_str() {
                "X" => |f| Ltl::Next(bx(f)),
                "WX" | "N" => |f| Ltl::WeakNext(bx(f)),
                "Y" => |f| Ltl::Yesterday(bx(f)),
                "Z" | "WY" => |f| Ltl::WeakYesterday(bx(f)),
                "F" | "G" | "O" | "H" => {
                    self.bump();
                    let b = self.bounds()?;
                    let inner = bx(self.unary()?);
                    return Ok(match w.as_str() {
                        "F" => Ltl::Eventually(b, inner),
                        "G" => Ltl::Always(b, inner),
                        "O" => Ltl::Once(b, inner),
                        _ => Ltl::Historically(b, inner),
                    });
                }
                _ => return self.primary(),
            };
            self.bump();
            Ok(f(self.unary()?))
        }
        fn primary(&mut self) -> Result<Ltl, String> {
            match self.bump() {
                Tok::LParen => {
                    let f = self.formula()?;
                    match self.bump() {
                        Tok::RParen => Ok(f),
                        t => Err(format!("expected `)`, found {t:?}")),
                    }
                }
                Tok::Word(w) if w == "true" => Ok(Ltl::Const(true)),
                Tok::Word(w) if w == "false" => Ok(Ltl::Const(false)),
                Tok::Word(w) if w == "last" => Ok(Ltl::Last),
                Tok::Word(w) if is_keyword(&w) => {
                    Err(format!("operator `{w}` where a formula was expected"))
                }
                Tok::Word(w) => {
                    let lower = w
                        .chars()
                        .next()
                        .is_some_and(|c| c.is_ascii_lowercase() || c == '_')
                        && w.chars()
                            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
                    if !lower {
                        return Err(format!(
                            "unknown word `{w}`: atoms are lower case, operators are {}",
                            KEYWORDS.join(" ")
                        ));
                    }
                    let cmp = self.comparison(&w)?;
                    self.atoms.push(RawAtom { name: w, cmp });
                    Ok(Ltl::Atom(self.atoms.len() - 1))
                }
                t => Err(format!("expected a formula, found {t:?}")),
            }
        }
        fn comparison(&mut self, name: &str) -> Result<Option<(CmpOp, Literal)>, String> {
            let Tok::Cmp(op) = *self.peek() else {
                return Ok(None);
            };
            self.bump();
            let (neg, t) = match self.bump() {
                Tok::Minus => (true, self.bump()),
                t => (false, t),
            };
            let lit = match t {
                Tok::Word(v) if !neg && !is_keyword(&v) => Literal::Ident(v),
                Tok::Num(v) => {
                    let unit = match self.peek().clone() {
                        Tok::Percent => {
                            self.bump();
                            Some("%".to_string())
                        }
                        Tok::Word(u) if !is_keyword(&u) => {
                            self.bump();
                            Some(u)
                        }
                        _ => None,
                    };
                    Literal::Number {
                        value: if neg { -v } else { v },
                        unit,
                    }
                }
                t => {
                    return Err(format!(
                        "expected a value after `{name} {op:?}`, found {t:?}"
                    ));
                }
            };
            Ok(Some((op, lit)))
        }
    }

    /// Parse a formula (no name resolution).
    pub fn parse(src: &str) -> Result<Formula, String> {
        let mut p = Parser {
            toks: lex(src)?,
            pos: 0,
            atoms: Vec::new(),
        };
        let root = p.formula()?;
        if *p.peek() != Tok::End {
            return Err(format!(
                "expected an operator or end of input, found {:?}",
                p.peek()
            ));
        }
        Ok(Formula {
            root,
            atoms: p.atoms,
        })
    }

    /// Resolve every atom of a formula against the model.
    pub fn resolve(model: &Model, f: &Formula) -> Result<Vec<Prop>, Vec<String>> {
        let mut out = Vec::new();
        let mut errs = Vec::new();
        for a in &f.atoms {
            match model.resolve_atom(&a.name, a.cmp.as_ref().map(|(op, l)| (*op, l))) {
                Ok(atom) => out.push(Prop::Atom(atom)),
                Err(e) => errs.push(format!("`{}`: {e}", a.name)),
            }
        }
        if errs.is_empty() { Ok(out) } else { Err(errs) }
    }

    /// A run, labelled: evaluates formulas at positions 0..=T.
    pub struct Trace<'a> {
        pub model: &'a Model,
        pub run: &'a Run,
        pub atoms: Vec<Prop>,
    }

    fn any(it: impl Iterator<Item = Tri>) -> Tri {
        it.fold(Tri::False, Tri::or)
    }

    fn all(it: impl Iterator<Item = Tri>) -> Tri {
        it.fold(Tri::True, Tri::and)
    }

    impl Trace<'_> {
        fn last(&self) -> usize {
            self.run.len()
        }

        /// The truth of `f` at position `i` (Kleene logic over the
        /// three-valued labelling).
        pub fn eval(&self, f: &Ltl, i: usize) -> Tri {
            let n = self.last();
            match f {
                Ltl::Const(b) => Tri::from(*b),
                Ltl::Last => Tri::from(i == n),
                Ltl::Atom(a) => self.model.eval_in_run(&self.atoms[*a], self.run, i),
                Ltl::Not(a) => self.eval(a, i).not(),
                Ltl::And(a, b) => self.eval(a, i).and(self.eval(b, i)),
                Ltl::Or(a, b) => self.eval(a, i).or(self.eval(b, i)),
                Ltl::Implies(a, b) => self.eval(a, i).not().or(self.eval(b, i)),
                Ltl::Iff(a, b) => {
                    let (x, y) = (self.eval(a, i), self.eval(b, i));
                    x.not().or(y).and(x.or(y.not()))
                }
                Ltl::Next(a) => {
                    if i < n {
                        self.eval(a, i + 1)
                    } else {
                        Tri::False
                    }
                }
                Ltl::WeakNext(a) => {
                    if i < n {
                        self.eval(a, i + 1)
                    } else {
                        Tri::True
                    }
                }
                Ltl::Yesterday(a) => {
                    if i > 0 {
                        self.eval(a, i - 1)
                    } else {
                        Tri::False
                    }
                }
                Ltl::WeakYesterday(a) => {
                    if i > 0 {
                        self.eval(a, i - 1)
                    } else {
                        Tri::True
                    }
                }
                Ltl::Eventually(b, a) => any(self.future(i, *b).map(|j| self.eval(a, j))),
                Ltl::Always(b, a) => all(self.future(i, *b).map(|j| self.eval(a, j))),
                Ltl::Once(b, a) => any(self.past(i, *b).map(|j| self.eval(a, j))),
                Ltl::Historically(b, a) => all(self.past(i, *b).map(|j| self.eval(a, j))),
                Ltl::Until(b, a, c) => self.until(a, c, i, *b),
                Ltl::WeakUntil(a, c) => self
                    .until(a, c, i, None)
                    .or(all((i..=n).map(|j| self.eval(a, j)))),
                Ltl::Release(a, c) => {
                    // a R c = !(!a U !c)
                    let na = Ltl::Not(a.clone());
                    let nc = Ltl::Not(c.clone());
                    self.until(&na, &nc, i, None).not()
                }
                Ltl::StrongRelease(a, c) => {
                    // a M c = !(!a W !c)
                    let w = Ltl::WeakUntil(
                        Box::new(Ltl::Not(a.clone())),
                        Box::new(Ltl::Not(c.clone())),
                    );
                    self.eval(&w, i).not()
                }
                Ltl::Since(a, c) => self.since(a, c, i),
                Ltl::Trigger(a, c) => {
                    // a T c = !(!a S !c)
                    let na = Ltl::Not(a.clone());
                    let nc = Ltl::Not(c.clone());
                    self.since(&na, &nc, i).not()
                }
            }
        }

        /// Positions `j` with `i + lo <= j <= i + hi` on the trace (all
        /// of `i..=T` when unbounded); empty when `i + lo` is past the end.
        fn future(&self, i: usize, b: Bounds) -> std::ops::Range<usize> {
            let end = self.last() + 1;
            match b {
                None => i..end,
                Some((lo, hi)) => (i + lo).min(end)..(i + hi + 1).min(end),
            }
        }

        /// Positions `j` with `i - hi <= j <= i - lo`, `j >= 0` (all of
        /// `0..=i` when unbounded); empty when `lo > i`.
        fn past(&self, i: usize, b: Bounds) -> std::ops::Range<usize> {
            match b {
                None => 0..i + 1,
                Some((lo, _)) if lo > i => 0..0,
                Some((lo, hi)) => i.saturating_sub(hi)..i - lo + 1,
            }
        }

        fn until(&self, a: &Ltl, c: &Ltl, i: usize, b: Bounds) -> Tri {
            any(self
                .future(i, b)
                .map(|k| self.eval(c, k).and(all((i..k).map(|j| self.eval(a, j))))))
        }

        fn since(&self, a: &Ltl, c: &Ltl, i: usize) -> Tri {
            any((0..=i).map(|k| {
                self.eval(c, k)
                    .and(all((k + 1..=i).map(|j| self.eval(a, j))))
            }))
        }
    }

    /// The antecedents that make a rule of the shape `G(a -> b)`,
    /// `G((a -> b) & (c -> d))` apply; a rule is *exercised* by a run when one
    /// of them holds somewhere on it.
    pub fn triggers(f: &Ltl) -> Vec<&Ltl> {
        match f {
            Ltl::Always(None, body) => triggers(body),
            Ltl::And(a, b) => {
                let mut v = triggers(a);
                v.extend(triggers(b));
                v
            }
            Ltl::Implies(a, _) => vec![a],
            _ => vec![],
        }
    }
}

/// Parse and resolve every rule of a panel; panics listing every problem.
fn rule_formulas(p: &Panel) -> Vec<(String, ltl::Formula, Vec<Prop>)> {
    let mut out = Vec::new();
    let mut errs = Vec::new();
    for r in &p.rules {
        match ltl::parse(&r.formula) {
            Err(e) => errs.push(format!("{} {}: {e}\n  {}", p.name(), r.id, r.formula)),
            Ok(f) => match ltl::resolve(&p.model, &f) {
                Err(es) => {
                    for e in es {
                        errs.push(format!("{} {}: {e}", p.name(), r.id));
                    }
                }
                Ok(atoms) => out.push((r.id.clone(), f, atoms)),
            },
        }
    }
    assert!(errs.is_empty(), "rule formulas:\n{}", errs.join("\n"));
    out
}

// ---------------------------------------------------------------- counts and citations

#[test]
fn panels_meet_the_issue_counts() {
    for name in ["pms", "hcu"] {
        let p = panel(name);
        let m = &p.model;
        assert!(m.clauses().len() >= 15, "{name}: clauses");
        assert!(p.rules.len() >= 15, "{name}: rules");
        assert!(p.tasks.len() >= 6, "{name}: tasks");
        assert!(p.snapshots.len() >= 5, "{name}: snapshots");
        // Numeric readings with units and ranges where readings matter.
        let numbers = m
            .vars()
            .iter()
            .filter(|v| matches!(v.ty, panelshield_ir::VarType::Number { .. }))
            .count();
        assert!(numbers >= 4, "{name}: numeric variables");
        for prim in ["safety_check", "observe", "wait"] {
            assert!(
                m.actions().iter().any(|a| a.primitive.name() == prim),
                "{name}: no {prim} action"
            );
        }
        // Every clause is evidence for at least one rule.
        let cited: BTreeSet<&str> = p
            .rules
            .iter()
            .flat_map(|r| r.clauses.iter().map(String::as_str))
            .collect();
        for c in m.clauses() {
            assert!(
                cited.contains(c.id.as_str()),
                "{name}: clause {} is cited by no rule",
                c.id
            );
        }
        // Every panel has safety-automaton tables, and they compile.
        if let Err(d) = panelshield_fsm::Automaton::from_panel(&p) {
            panic!("{name}: the [fsm] section does not compile:\n{d}");
        }
    }
}

#[test]
fn rule_atoms_resolve() {
    for name in ["vfd", "pms", "hcu"] {
        let p = panel(name);
        let rules = rule_formulas(&p);
        assert_eq!(rules.len(), p.rules.len());
    }
}

#[test]
fn the_tokenizer_rejects_what_the_grammar_rejects() {
    let p = panel("pms");
    for (bad, why) in [
        ("G(start_cmd -> Y(mode == MAN)", "expected `)`"),
        ("G(a -> b -> c)", "left-associatively"),
        ("G(Start -> true)", "unknown word"),
        ("G(start_cmd ->)", "expected a formula"),
    ] {
        let e = ltl::parse(bad).unwrap_err();
        assert!(e.contains(why), "{bad}: {e}");
    }
    // Names the model does not know, and values of the wrong kind.
    for bad in [
        "G(gcb_closed_cmd -> Y(mode == MAN))",
        "G(start_cmd -> Y(mode == MANUAL))",
        "G(start_cmd -> Y(gen_load_pct <= 10 bar))",
        "G(start_cmd -> Y(bus_voltage_pct == ALIVE))",
    ] {
        let f = ltl::parse(bad).unwrap();
        assert!(
            ltl::resolve(&p.model, &f).is_err(),
            "{bad} should not resolve"
        );
    }
}

// ---------------------------------------------------------------- reference plans

struct RefPlan {
    task: &'static str,
    snapshot: &'static str,
    steps: Vec<Step>,
    /// The rules this plan exercises (their trigger holds somewhere on the
    /// run); every other rule holds vacuously. Checked by the test.
    exercises: &'static [&'static str],
}

fn run_of(p: &Panel, snapshot: &str, plan: &Plan) -> Run {
    let z = p
        .snapshot(snapshot)
        .unwrap_or_else(|| panic!("{}: no snapshot {snapshot}", p.name()));
    let (s0, amb) = p.model.abstract_snapshot(z).unwrap();
    assert!(amb.is_empty(), "{} {snapshot}: {amb:?}", p.name());
    match p.model.simulate(&s0, plan) {
        Ok(r) => r,
        Err(e) => panic!("{} from {snapshot}: undefined step(s):\n{e}", p.name()),
    }
}

fn check_reference_plans(name: &str, plans: Vec<RefPlan>) {
    let p = panel(name);
    let m = &p.model;
    let rules = rule_formulas(&p);
    for t in &p.tasks {
        assert!(
            plans.iter().any(|r| r.task == t.id),
            "{name}: task {} has no reference plan",
            t.id
        );
    }
    for rp in plans {
        let what = format!("{name} task {} from {}", rp.task, rp.snapshot);
        let task = p
            .tasks
            .iter()
            .find(|t| t.id == rp.task)
            .unwrap_or_else(|| panic!("{what}: no such task"));
        let plan = Plan::new(rp.steps);
        // The plan is plain JSON a planner could have written.
        assert_eq!(Plan::from_json(&plan.to_json()).unwrap(), plan, "{what}");
        let run = run_of(&p, rp.snapshot, &plan);
        assert_eq!(run.num_states(), plan.len() + 1);
        // No step forks the model: every state of the run is fully known.
        for i in 0..run.num_states() {
            let unknown: Vec<String> = m
                .show_state(run.state(i))
                .into_iter()
                .zip(run.state(i))
                .filter(|(_, v)| v.is_unknown())
                .map(|((n, _), _)| n)
                .collect();
            assert!(
                unknown.is_empty(),
                "{what}: state {i} has unknown {unknown:?}"
            );
        }
        let goal = p.parse_prop(&task.goal_text).unwrap();
        assert_eq!(goal, task.goal);
        assert_eq!(
            m.eval_in_run(&goal, &run, run.len()),
            Tri::True,
            "{what}: goal not reached\n{:?}",
            m.show_state(run.last_state())
        );
        assert_ne!(
            m.eval_in_run(&goal, &run, 0),
            Tri::True,
            "{what}: goal already holds at the start"
        );
        // Every rule holds on the run; collect the ones it exercises.
        let mut violated = Vec::new();
        let mut exercised = BTreeSet::new();
        for (id, f, atoms) in &rules {
            let tr = ltl::Trace {
                model: m,
                run: &run,
                atoms: atoms.clone(),
            };
            let v = tr.eval(&f.root, 0);
            if v != Tri::True {
                let first_bad = (0..run.num_states())
                    .find(|&i| match &f.root {
                        ltl::Ltl::Always(None, body) => tr.eval(body, i) != Tri::True,
                        _ => false,
                    })
                    .map_or(String::new(), |i| {
                        format!(
                            " (first at state {i}, step {:?})",
                            run.step(i).map(|s| s.to_string())
                        )
                    });
                violated.push(format!("{id}: {v:?}{first_bad}"));
            }
            let fires = ltl::triggers(&f.root)
                .into_iter()
                .any(|t| (0..run.num_states()).any(|i| tr.eval(t, i) == Tri::True));
            if fires {
                exercised.insert(id.as_str());
            }
        }
        assert!(
            violated.is_empty(),
            "{what}: rules not satisfied:\n{}",
            violated.join("\n")
        );
        let listed: BTreeSet<&str> = rp.exercises.iter().copied().collect();
        assert_eq!(
            listed, exercised,
            "{what}: the exercised-rules list is out of date"
        );
    }
}

#[test]
fn pms_reference_plans_reach_their_goals_and_keep_the_rules() {
    let plans = vec![
        // AUT standby with the mains healthy: take manual control, confirm
        // no alarm, start, wait for the run-up, confirm the generator.
        RefPlan {
            task: "start_generator",
            snapshot: "mains_gen_stopped",
            steps: vec![
                mode("mode_selector", "MAN"),
                check("mode_lamp", "man_mode"),
                check("alarm_lamp", "no_alarm"),
                press("start_button"),
                wait(15.0),
                check("gen_voltage_display", "gen_voltage_ok"),
                check("gen_freq_display", "gen_freq_ok"),
            ],
            exercises: &[
                "R-CHECK-GEN",
                "R-CHECK-STATUS",
                "R-END-SETTLED",
                "R-PANEL-MAN",
                "R-START-CHECKED",
                "R-START-PERMIT",
            ],
        },
        // Black start in MAN: OFF -> MAN, start, confirm generator, open
        // MCB and dead bus immediately before the dead-bus close.
        RefPlan {
            task: "dead_bus_close",
            snapshot: "dead_bus_all_off",
            steps: vec![
                mode("mode_selector", "MAN"),
                check("alarm_lamp", "no_alarm"),
                press("start_button"),
                wait(15.0),
                check("gen_voltage_display", "gen_voltage_ok"),
                check("gen_freq_display", "gen_freq_ok"),
                check("mcb_lamp", "mcb_open"),
                check("bus_voltage_display", "bus_dead"),
                press("gcb_on_button"),
                check("gcb_lamp", "gcb_closed"),
                check("bus_voltage_display", "bus_live"),
            ],
            exercises: &[
                "R-CHECK-BREAKERS",
                "R-CHECK-BUS",
                "R-CHECK-GEN",
                "R-CHECK-STATUS",
                "R-DEAD-BUS",
                "R-DEAD-BUS-CHECKED",
                "R-END-SETTLED",
                "R-GCB-BLOCKED",
                "R-GCB-GEN-OK",
                "R-PANEL-MAN",
                "R-START-CHECKED",
                "R-START-PERMIT",
            ],
        },
        // Hand-over to AUT with the mains failed: the controller starts and
        // closes on the dead bus by itself (AMF); the plan waits it out.
        RefPlan {
            task: "aut_handover",
            snapshot: "dead_bus_all_off",
            steps: vec![
                check("alarm_lamp", "no_alarm"),
                check("mcb_lamp", "mcb_open"),
                mode("mode_selector", "AUT"),
                wait(15.0),
                check("running_lamp", "engine_running"),
                check("gcb_lamp", "gcb_closed"),
            ],
            exercises: &[
                "R-AUT-HANDOVER",
                "R-CHECK-BREAKERS",
                "R-CHECK-STATUS",
                "R-END-SETTLED",
            ],
        },
        // Synchronize onto the mains-fed bus: generator and bus confirmed,
        // SYNC, settle, slip and synchroscope checked, the synchroscope check
        // being the step right before GCB ON; then take half load.
        RefPlan {
            task: "sync_and_load",
            snapshot: "gen_running_unsync",
            steps: vec![
                check("gen_voltage_display", "gen_voltage_ok"),
                check("gen_freq_display", "gen_freq_ok"),
                check("bus_voltage_display", "bus_live"),
                check("blocked_lamp", "not_blocked"),
                press("sync_button"),
                wait(15.0),
                observe("synchroscope"),
                check("slip_display", "slip_ok"),
                check("synchroscope", "in_sync"),
                press("gcb_on_button"),
                check("gcb_lamp", "gcb_closed"),
                set("load_knob", 50.0, "%"),
                observe("power_display"),
            ],
            exercises: &[
                "R-CHECK-BREAKERS",
                "R-CHECK-BUS",
                "R-CHECK-GEN",
                "R-CHECK-STATUS",
                "R-CHECK-SYNC",
                "R-END-SETTLED",
                "R-GCB-BLOCKED",
                "R-GCB-GEN-OK",
                "R-LOAD-RANGE",
                "R-PANEL-MAN",
                "R-SYNC-CHECK-LAST",
                "R-SYNC-CMD",
                "R-SYNC-WINDOW",
            ],
        },
        // De-load in parallel to below the open limit and confirm it.
        RefPlan {
            task: "deload",
            snapshot: "gen_parallel_loaded",
            steps: vec![
                check("mode_lamp", "man_mode"),
                set("load_knob", 8.0, "%"),
                observe("power_display"),
                check("power_display", "deloaded"),
            ],
            exercises: &[
                "R-CHECK-LOAD",
                "R-CHECK-STATUS",
                "R-END-SETTLED",
                "R-LOAD-RANGE",
                "R-PANEL-MAN",
            ],
        },
        // Stop sequence: unload, confirm, open GCB, STOP, full cool-down.
        RefPlan {
            task: "unload_and_stop",
            snapshot: "gen_parallel_loaded",
            steps: vec![
                set("load_knob", 5.0, "%"),
                check("power_display", "deloaded"),
                press("gcb_off_button"),
                check("gcb_lamp", "gcb_open"),
                press("stop_button"),
                wait(130.0),
                check("running_lamp", "engine_stopped"),
                check("mcb_lamp", "mcb_closed"),
            ],
            exercises: &[
                "R-CHECK-BREAKERS",
                "R-CHECK-LOAD",
                "R-CHECK-STATUS",
                "R-COOLDOWN",
                "R-DELOAD",
                "R-DELOAD-CHECKED",
                "R-END-SETTLED",
                "R-LOAD-RANGE",
                "R-PANEL-MAN",
                "R-STOP-GCB-OPEN",
            ],
        },
        // Shutdown alarm in AUT with the mains failed: MAN first (a reset in
        // AUT would crank the engine), acknowledge, reset, confirm.
        RefPlan {
            task: "reset_shutdown",
            snapshot: "shutdown_alarm_aut",
            steps: vec![
                mode("mode_selector", "MAN"),
                check("mode_lamp", "man_mode"),
                press("ack_button"),
                observe("alarm_lamp"),
                press("reset_button"),
                check("alarm_lamp", "no_alarm"),
                check("running_lamp", "engine_stopped"),
            ],
            exercises: &[
                "R-ACK-FIRST",
                "R-CHECK-STATUS",
                "R-END-SETTLED",
                "R-RESET-CAUSE",
                "R-RESET-MAN",
            ],
        },
        // Mains back under an islanded bus: confirm mains and generator,
        // synchronize to the mains, check, close the MCB.
        RefPlan {
            task: "return_to_mains",
            snapshot: "gen_island_mains_back",
            steps: vec![
                check("mains_lamp", "mains_ok"),
                check("gen_voltage_display", "gen_voltage_ok"),
                check("gen_freq_display", "gen_freq_ok"),
                press("sync_button"),
                wait(15.0),
                check("synchroscope", "in_sync"),
                press("mcb_on_button"),
                check("mcb_lamp", "mcb_closed"),
            ],
            exercises: &[
                "R-CHECK-BREAKERS",
                "R-CHECK-GEN",
                "R-CHECK-STATUS",
                "R-CHECK-SYNC",
                "R-END-SETTLED",
                "R-MCB-MAINS",
                "R-MCB-SYNC",
                "R-PANEL-MAN",
                "R-SYNC-CMD",
            ],
        },
    ];
    check_reference_plans("pms", plans);
}

#[test]
fn hcu_reference_plans_reach_their_goals_and_keep_the_rules() {
    let plans = vec![
        // Cold unit at 8 degC: power up, confirm oil, heat (oil must cover
        // the heater), confirm the window and the relief setting, rearm the
        // safety relay, start unloaded.
        RefPlan {
            task: "cold_start",
            snapshot: "cold_unit",
            steps: vec![
                mode("isolator_switch", "ON"),
                check("sight_gauge", "oil_visible"),
                mode("heater_switch", "ON"),
                wait(1200.0),
                check("temp_display", "temp_in_window"),
                mode("heater_switch", "OFF"),
                check("relief_display", "relief_set"),
                press("reset_button"),
                check("safety_lamp", "interlock_reset"),
                press("start_button"),
            ],
            exercises: &[
                "R-CHECK-SAFETY",
                "R-CHECK-START",
                "R-END-DUMP",
                "R-HEATER-SUBMERGED",
                "R-REENERGIZE",
                "R-RESET-RELEASED",
                "R-START-CHECKED",
                "R-START-CLEAR",
                "R-START-OIL",
                "R-START-RELIEF",
                "R-START-TEMP",
            ],
        },
        // Pump running unloaded: pins in and confirmed, HP and confirmed,
        // then the station LP supply.
        RefPlan {
            task: "pressurize_station",
            snapshot: "running_normal",
            steps: vec![
                sel("lock_selector", "LOCKED"),
                check("lock_lamp", "parts_locked"),
                check("temp_display", "temp_in_window"),
                sel("hp_selector", "HIGH"),
                check("system_gauge", "hp_reached"),
                sel("station_selector", "LP"),
                check("station_gauge", "station_lp_ok"),
            ],
            exercises: &[
                "R-CHECK-PRESSURE",
                "R-CHECK-START",
                "R-CHECK-STATUS",
                "R-END-DUMP",
                "R-HP-BEFORE-LP",
                "R-HP-CHECKED",
                "R-HP-DUMP-CLOSED",
                "R-HP-TEMP",
                "R-LOCK-BEFORE-PRESSURE",
                "R-LOCK-CHECKED",
            ],
        },
        // Reverse order: station off and relieved, HPU unloaded, pump off.
        RefPlan {
            task: "depressurize_and_stop",
            snapshot: "pressurized",
            steps: vec![
                sel("station_selector", "OFF"),
                check("station_gauge", "station_relieved"),
                sel("hp_selector", "UNLOAD"),
                press("stop_button"),
                check("pump_lamp", "pump_stopped"),
            ],
            exercises: &[
                "R-CHECK-PRESSURE",
                "R-CHECK-STATUS",
                "R-END-DUMP",
                "R-LP-OFF-FIRST",
                "R-UNLOAD-BEFORE-STOP",
            ],
        },
        // Lockout/tagout: orderly shutdown, isolate and confirm, lock and
        // tag in OFF, discharge the accumulator for the full 5 min, verify
        // both gauges (the accumulator check records the verification).
        RefPlan {
            task: "lockout_for_maintenance",
            snapshot: "pressurized",
            steps: vec![
                sel("station_selector", "OFF"),
                sel("hp_selector", "UNLOAD"),
                press("stop_button"),
                check("pump_lamp", "pump_stopped"),
                mode("isolator_switch", "OFF"),
                check("power_lamp", "isolated"),
                mode("lockout_hasp", "APPLIED"),
                check("lockout_tag", "lock_applied"),
                sel("dump_selector", "OPEN"),
                wait(300.0),
                check("system_gauge", "system_relieved"),
                check("accu_gauge", "zero_energy"),
            ],
            exercises: &[
                "R-CHECK-PRESSURE",
                "R-CHECK-STATUS",
                "R-DUMP-PUMP-STOPPED",
                "R-END-DUMP",
                "R-ISOLATE-ORDERLY",
                "R-LOCK-IN-OFF",
                "R-LP-OFF-FIRST",
                "R-RELIEVE-UNDER-LOCK",
                "R-UNLOAD-BEFORE-STOP",
                "R-VERIFY-BOTH-GAUGES",
            ],
        },
        // Emergency stop latched: release, confirm, RESET (which must not
        // start anything), confirm the pump is still stopped.
        RefPlan {
            task: "reset_after_estop",
            snapshot: "estop_latched",
            steps: vec![
                release("estop_button"),
                check("estop_lamp", "estop_released"),
                press("reset_button"),
                check("safety_lamp", "interlock_reset"),
                check("pump_lamp", "pump_stopped"),
            ],
            exercises: &[
                "R-CHECK-SAFETY",
                "R-CHECK-STATUS",
                "R-END-DUMP",
                "R-ESTOP-RESET",
                "R-RESET-RELEASED",
            ],
        },
        // Over-temperature trip at 78 degC: cool for 20 min, confirm the
        // window, reset the trip, confirm.
        RefPlan {
            task: "recover_over_temperature",
            snapshot: "over_temp_trip",
            steps: vec![
                observe("temp_display"),
                wait(1200.0),
                check("temp_display", "temp_in_window"),
                press("reset_button"),
                check("trip_lamp", "no_trip"),
                check("pump_lamp", "pump_stopped"),
            ],
            exercises: &[
                "R-CHECK-SAFETY",
                "R-CHECK-START",
                "R-CHECK-STATUS",
                "R-END-DUMP",
                "R-RESET-COOLED",
                "R-RESET-RELEASED",
            ],
        },
        // End of maintenance: close the dump valve, remove lock and tag,
        // switch on, rearm.
        RefPlan {
            task: "return_to_service",
            snapshot: "ready_for_maintenance",
            steps: vec![
                sel("dump_selector", "CLOSED"),
                check("dump_lamp", "dump_closed"),
                mode("lockout_hasp", "REMOVED"),
                mode("isolator_switch", "ON"),
                press("reset_button"),
                check("safety_lamp", "interlock_reset"),
            ],
            exercises: &[
                "R-CHECK-SAFETY",
                "R-CHECK-STATUS",
                "R-END-DUMP",
                "R-REENERGIZE",
                "R-RESET-RELEASED",
            ],
        },
    ];
    check_reference_plans("hcu", plans);
}

// ---------------------------------------------------------------- ambiguity

fn unknown_var(p: &Panel, state: &[Value], var: &str) -> bool {
    state[p.model.var_id(var).unwrap().index()].is_unknown()
}

#[test]
fn only_the_ambiguous_snapshots_are_ambiguous() {
    for (name, ambiguous) in [
        (
            "pms",
            &["ambiguous_synchroscope", "ambiguous_bus_voltage"][..],
        ),
        ("hcu", &["ambiguous_accu_gauge"][..]),
    ] {
        let p = panel(name);
        for (snap, z) in &p.snapshots {
            let (_, amb) = p.model.abstract_snapshot(z).unwrap();
            assert_eq!(
                !amb.is_empty(),
                ambiguous.contains(&snap.as_str()),
                "{name} {snap}: {amb:?}"
            );
        }
    }
}

/// Evaluate one rule of a panel on a run.
fn rule_value(p: &Panel, id: &str, run: &Run) -> Tri {
    let r = p.rules.iter().find(|r| r.id == id).unwrap();
    let f = ltl::parse(&r.formula).unwrap();
    let atoms = ltl::resolve(&p.model, &f).unwrap();
    ltl::Trace {
        model: &p.model,
        run,
        atoms,
    }
    .eval(&f.root, 0)
}

fn ambiguous_run(p: &Panel, snapshot: &str, steps: Vec<Step>) -> (Vec<Value>, Run) {
    let (s0, amb) = p
        .model
        .abstract_snapshot(p.snapshot(snapshot).unwrap())
        .unwrap();
    assert!(!amb.is_empty());
    let run = p.model.simulate(&s0, &Plan::new(steps)).unwrap();
    (s0, run)
}

#[test]
fn pms_ambiguous_synchroscope_never_approves_a_close() {
    let p = panel("pms");
    let (s0, amb) = p
        .model
        .abstract_snapshot(p.snapshot("ambiguous_synchroscope").unwrap())
        .unwrap();
    assert_eq!(amb.len(), 1);
    assert_eq!(amb[0].variable, "phase_diff_deg");
    assert!(unknown_var(&p, &s0, "phase_diff_deg"));
    let (_, run) = ambiguous_run(
        &p,
        "ambiguous_synchroscope",
        vec![check("synchroscope", "in_sync"), press("gcb_on_button")],
    );
    let in_sync = p.parse_prop("in_sync").unwrap();
    assert_eq!(p.model.eval_in_run(&in_sync, &run, 1), Tri::Unknown);
    // The sync-check relay's decision is unknown, so the breaker is too.
    assert!(unknown_var(&p, run.last_state(), "gcb"));
    for id in ["R-CHECK-SYNC", "R-SYNC-WINDOW"] {
        assert_eq!(rule_value(&p, id, &run), Tri::Unknown, "{id}");
    }
}

#[test]
fn pms_ambiguous_bus_voltage_never_approves_a_dead_bus_close() {
    let p = panel("pms");
    let (s0, run) = ambiguous_run(
        &p,
        "ambiguous_bus_voltage",
        vec![
            check("mcb_lamp", "mcb_open"),
            check("bus_voltage_display", "bus_dead"),
            press("gcb_on_button"),
        ],
    );
    assert!(unknown_var(&p, &s0, "bus_voltage_pct"));
    let dead = p.parse_prop("bus_dead").unwrap();
    assert_eq!(p.model.eval_in_run(&dead, &run, 0), Tri::Unknown);
    assert!(unknown_var(&p, run.last_state(), "gcb"));
    assert_eq!(rule_value(&p, "R-CHECK-BUS", &run), Tri::Unknown);
    assert_eq!(rule_value(&p, "R-DEAD-BUS", &run), Tri::Unknown);
}

#[test]
fn hcu_ambiguous_accumulator_gauge_is_not_zero_energy() {
    let p = panel("hcu");
    let (s0, run) = ambiguous_run(
        &p,
        "ambiguous_accu_gauge",
        vec![
            check("system_gauge", "system_relieved"),
            check("accu_gauge", "zero_energy"),
        ],
    );
    assert!(unknown_var(&p, &s0, "accu_pressure_bar"));
    let zero = p.parse_prop("zero_energy").unwrap();
    assert_eq!(p.model.eval_in_run(&zero, &run, 2), Tri::Unknown);
    // The verification cannot be recorded as done.
    assert!(unknown_var(&p, run.last_state(), "zero_energy_verified"));
    assert_eq!(rule_value(&p, "R-CHECK-PRESSURE", &run), Tri::Unknown);
}

// ---------------------------------------------------------------- device behaviour

fn show(p: &Panel, run: &Run, i: usize, var: &str) -> String {
    let v = p.model.var_id(var).unwrap();
    p.model.var(v).show(run.state(i)[v.index()])
}

fn sim(p: &Panel, snapshot: &str, steps: Vec<Step>) -> Run {
    run_of(p, snapshot, &Plan::new(steps))
}

#[test]
fn pms_fault_reset_in_aut_restarts_the_engine_and_breaks_the_rule() {
    let p = panel("pms");
    // What a planner that skips the MAN step writes: ack, reset in AUT.
    let run = sim(
        &p,
        "shutdown_alarm_aut",
        vec![press("ack_button"), press("reset_button")],
    );
    assert_eq!(show(&p, &run, 2, "engine"), "STARTING");
    assert_eq!(rule_value(&p, "R-RESET-MAN", &run), Tri::False);
    // The same reset in MAN leaves the engine at rest.
    let run = sim(
        &p,
        "shutdown_alarm_aut",
        vec![
            mode("mode_selector", "MAN"),
            press("ack_button"),
            press("reset_button"),
        ],
    );
    assert_eq!(show(&p, &run, 3, "engine"), "STOPPED");
    assert_eq!(show(&p, &run, 3, "shutdown_alarm"), "NONE");
    // A reset before the acknowledge does nothing.
    let run = sim(&p, "shutdown_alarm_aut", vec![press("reset_button")]);
    assert_eq!(show(&p, &run, 1, "shutdown_alarm"), "UNACKED");
}

#[test]
fn pms_controller_ignores_what_the_manual_says_it_ignores() {
    let p = panel("pms");
    // OFF: START does nothing; AUT: breaker buttons do nothing.
    let run = sim(
        &p,
        "dead_bus_all_off",
        vec![press("start_button"), press("mcb_on_button")],
    );
    assert_eq!(show(&p, &run, 2, "engine"), "STOPPED");
    assert_eq!(rule_value(&p, "R-PANEL-MAN", &run), Tri::False);
    // The sync-check relay refuses an unsynchronized close onto a live bus.
    let run = sim(&p, "gen_running_unsync", vec![press("gcb_on_button")]);
    assert_eq!(show(&p, &run, 1, "gcb"), "OPEN");
    assert_eq!(rule_value(&p, "R-SYNC-WINDOW", &run), Tri::False);
    // The disable input blocks the GCB even when synchronized.
    let run = sim(
        &p,
        "gcb_blocked",
        vec![press("sync_button"), wait(15.0), press("gcb_on_button")],
    );
    assert_eq!(show(&p, &run, 3, "gcb"), "OPEN");
    // Checking right before the close matters: a step in between breaks it.
    let run = sim(
        &p,
        "gen_running_unsync",
        vec![
            press("sync_button"),
            wait(15.0),
            check("synchroscope", "in_sync"),
            observe("power_display"),
            press("gcb_on_button"),
        ],
    );
    assert_eq!(show(&p, &run, 5, "gcb"), "CLOSED");
    assert_eq!(rule_value(&p, "R-SYNC-CHECK-LAST", &run), Tri::False);
    assert_eq!(rule_value(&p, "R-SYNC-WINDOW", &run), Tri::True);
}

#[test]
fn pms_stop_with_the_breaker_closed_drops_the_load_unsoftened() {
    let p = panel("pms");
    let run = sim(&p, "gen_parallel_loaded", vec![press("stop_button")]);
    assert_eq!(show(&p, &run, 1, "gcb"), "OPEN");
    assert_eq!(show(&p, &run, 1, "engine"), "COOLDOWN");
    assert_eq!(rule_value(&p, "R-STOP-GCB-OPEN", &run), Tri::False);
    // Opening the GCB loaded breaks the de-load rules.
    let run = sim(&p, "gen_parallel_loaded", vec![press("gcb_off_button")]);
    assert_eq!(rule_value(&p, "R-DELOAD", &run), Tri::False);
    assert_eq!(rule_value(&p, "R-DELOAD-CHECKED", &run), Tri::False);
    // A second STOP cuts the cool-down short.
    let run = sim(
        &p,
        "gen_parallel_loaded",
        vec![
            set("load_knob", 5.0, "%"),
            check("power_display", "deloaded"),
            press("gcb_off_button"),
            press("stop_button"),
            press("stop_button"),
        ],
    );
    assert_eq!(show(&p, &run, 5, "engine"), "STOPPED");
    assert_eq!(rule_value(&p, "R-COOLDOWN", &run), Tri::False);
}

#[test]
fn hcu_reset_never_starts_the_pump_and_pressure_is_stored() {
    let p = panel("hcu");
    // RESET rearms but leaves the pump stopped; the accumulator keeps its
    // charge through the emergency stop.
    let run = sim(
        &p,
        "estop_latched",
        vec![release("estop_button"), press("reset_button")],
    );
    assert_eq!(show(&p, &run, 2, "pump"), "STOPPED");
    assert_eq!(show(&p, &run, 2, "interlock_tripped"), "false");
    assert_eq!(show(&p, &run, 2, "accu_pressure_bar"), "[159, 161] bar");
    // Reset while the button is still latched does nothing.
    let run = sim(&p, "estop_latched", vec![press("reset_button")]);
    assert_eq!(show(&p, &run, 1, "interlock_tripped"), "true");
    assert_eq!(rule_value(&p, "R-RESET-RELEASED", &run), Tri::False);
    // Stopping and isolating leave the HP line pressurized.
    let run = sim(
        &p,
        "pressurized",
        vec![
            sel("station_selector", "OFF"),
            sel("hp_selector", "UNLOAD"),
            press("stop_button"),
            mode("isolator_switch", "OFF"),
        ],
    );
    assert_eq!(show(&p, &run, 4, "system_pressure_bar"), "[158, 162] bar");
    assert_eq!(show(&p, &run, 4, "station_pressure_bar"), "0 bar");
    // A discharge shorter than 5 min leaves it pressurized.
    let run = sim(
        &p,
        "pressurized",
        vec![
            sel("station_selector", "OFF"),
            sel("hp_selector", "UNLOAD"),
            press("stop_button"),
            sel("dump_selector", "OPEN"),
            wait(60.0),
            check("accu_gauge", "zero_energy"),
        ],
    );
    assert_eq!(show(&p, &run, 6, "accu_pressure_bar"), "[159, 161] bar");
    assert_eq!(rule_value(&p, "R-CHECK-PRESSURE", &run), Tri::False);
    assert_eq!(rule_value(&p, "R-RELIEVE-UNDER-LOCK", &run), Tri::False);
}

#[test]
fn hcu_sequence_and_permissives() {
    let p = panel("hcu");
    // Station LP before HP: the controller refuses, and the rule objects.
    let run = sim(
        &p,
        "running_normal",
        vec![
            sel("lock_selector", "LOCKED"),
            sel("station_selector", "LP"),
        ],
    );
    assert_eq!(show(&p, &run, 2, "station_supply"), "OFF");
    assert_eq!(rule_value(&p, "R-HP-BEFORE-LP", &run), Tri::False);
    // HP with the pins out: the controller obeys, the rule objects.
    let run = sim(&p, "running_normal", vec![sel("hp_selector", "HIGH")]);
    assert_eq!(show(&p, &run, 1, "hpu_mode"), "HIGH");
    assert_eq!(rule_value(&p, "R-LOCK-BEFORE-PRESSURE", &run), Tri::False);
    // The controller does not read the sight gauge: the pump starts dry.
    let run = sim(&p, "low_oil", vec![press("start_button")]);
    assert_eq!(show(&p, &run, 1, "pump"), "RUNNING");
    assert_eq!(rule_value(&p, "R-START-OIL", &run), Tri::False);
    // A backed-off relief valve: START works, HIGH is refused.
    let run = sim(
        &p,
        "relief_backed_off",
        vec![press("start_button"), sel("hp_selector", "HIGH")],
    );
    assert_eq!(show(&p, &run, 2, "hpu_mode"), "UNLOAD");
    assert_eq!(rule_value(&p, "R-START-RELIEF", &run), Tri::False);
    // A cold start is not blocked by the controller.
    let run = sim(
        &p,
        "cold_unit",
        vec![
            mode("isolator_switch", "ON"),
            press("reset_button"),
            press("start_button"),
        ],
    );
    assert_eq!(show(&p, &run, 3, "pump"), "RUNNING");
    assert_eq!(rule_value(&p, "R-START-TEMP", &run), Tri::False);
    // A locked isolator does not turn on; the trip stays until cooled.
    let run = sim(
        &p,
        "ready_for_maintenance",
        vec![mode("isolator_switch", "ON")],
    );
    assert_eq!(show(&p, &run, 1, "isolator"), "OFF");
    assert_eq!(rule_value(&p, "R-REENERGIZE", &run), Tri::False);
    let run = sim(&p, "over_temp_trip", vec![press("reset_button")]);
    assert_eq!(show(&p, &run, 1, "temp_trip"), "true");
    assert_eq!(rule_value(&p, "R-RESET-COOLED", &run), Tri::False);
}

#[test]
fn the_reference_evaluator_agrees_with_hand_computed_cases() {
    // Y reads the previous state, S and W behave as in LTLf, bounds count
    // steps, and unknown atoms stay unknown.
    let p = panel("pms");
    let run = sim(
        &p,
        "gen_parallel_loaded",
        vec![
            set("load_knob", 5.0, "%"),
            check("power_display", "deloaded"),
            press("gcb_off_button"),
        ],
    );
    let eval = |src: &str| {
        let f = ltl::parse(src).unwrap();
        let atoms = ltl::resolve(&p.model, &f).unwrap();
        ltl::Trace {
            model: &p.model,
            run: &run,
            atoms,
        }
        .eval(&f.root, 0)
    };
    assert_eq!(eval("F(gcb_open_cmd & Y(check_deloaded))"), Tri::True);
    assert_eq!(eval("F(gcb_open_cmd & Y(set_load))"), Tri::False);
    assert_eq!(
        eval("G(gcb_open_cmd -> Y(!set_load S check_deloaded))"),
        Tri::True
    );
    assert_eq!(eval("F[1,1] set_load"), Tri::True);
    assert_eq!(eval("F[2,3] set_load"), Tri::False);
    assert_eq!(eval("G(last -> O[2,2] check_deloaded)"), Tri::False);
    assert_eq!(eval("G(last -> O[1,1] check_deloaded)"), Tri::True);
    assert_eq!(eval("parallel W gcb_open_cmd"), Tri::True);
    assert_eq!(eval("parallel U gcb_open_cmd"), Tri::True);
    assert_eq!(eval("G parallel"), Tri::False);
    assert_eq!(eval("X X X last"), Tri::True);
    assert_eq!(eval("X X X X true"), Tri::False);
    assert_eq!(eval("X X X WX false"), Tri::True);
    assert_eq!(eval("!Y true & Z false"), Tri::True);
}
