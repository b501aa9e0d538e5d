//! Propositions over a symbolic state and the step that produced it.
//!
//! The same atom syntax as the LTL crate, without temporal operators. Used
//! for guards and effects of the device model, derived atoms, goals and
//! checks.
//!
//! ```text
//! prop    = iff ;
//! iff     = implies [ "<->" implies ] ;       (* a chain is an error *)
//! implies = or [ "->" or ] ;                 (* a chain a -> b -> c is an error *)
//! or      = and { ("|" | "||") and } ;
//! and     = unary { ("&" | "&&") unary } ;
//! unary   = ("!" | "~") unary | "(" prop ")" | "true" | "false" | atom ;
//! atom    = name [ cmp value ] ;
//! cmp     = "==" | "!=" | "<" | "<=" | ">" | ">=" ;
//! value   = ident | number [ unit ] ;
//! name    = [a-z_][a-z0-9_]* ;  ident = [A-Za-z_][A-Za-z0-9_]* ;
//! number  = ["-"] digits [ "." digits ] ;  unit = ident | "%" ;
//! ```

use std::ops::Range;

use crate::Tri;
use crate::ids::{ControlId, DerivedId, SymbolId, VarId};
use crate::plan::PrimitiveKind;
use crate::state::Value;
use panelshield_tri::atom::lex_value;

pub use panelshield_tri::atom::{CmpOp, Literal};

/// An atom as written: a name, optionally compared with a value.
#[derive(Clone, Debug, PartialEq)]
pub struct RawAtom {
    /// The name (variable, derived atom or step field).
    pub name: String,
    /// The comparison, if any.
    pub cmp: Option<(CmpOp, Literal)>,
    /// Byte span in the proposition text.
    pub span: Range<usize>,
}

/// A parsed, not yet resolved proposition.
#[derive(Clone, Debug, PartialEq)]
pub enum PropAst {
    /// `true` / `false`.
    Const(bool),
    /// An atom.
    Atom(RawAtom),
    /// `!p`
    Not(Box<PropAst>),
    /// `p & q & …`: a chain is one node of all its operands (two or more),
    /// so its length never deepens the tree.
    And(Vec<PropAst>),
    /// `p | q | …`, one node per chain like [`PropAst::And`].
    Or(Vec<PropAst>),
    /// `p -> q`
    Implies(Box<PropAst>, Box<PropAst>),
    /// `p <-> q`
    Iff(Box<PropAst>, Box<PropAst>),
}

/// A syntax error in a proposition: byte span and what was expected.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message} at {}..{}", span.start, span.end)]
pub struct PropError {
    /// Byte span in the proposition text.
    pub span: Range<usize>,
    /// What was wrong.
    pub message: String,
}

/// Maximum nesting depth of a proposition.
pub const MAX_PROP_DEPTH: usize = 128;

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Name(String),
    Value(Literal),
    LParen,
    RParen,
    Not,
    And,
    Or,
    Implies,
    Iff,
    Cmp(CmpOp),
    End,
}

struct Parser<'a> {
    src: &'a str,
    toks: Vec<(Tok, Range<usize>)>,
    pos: usize,
    depth: usize,
}

fn lex(src: &str) -> Result<Vec<(Tok, Range<usize>)>, PropError> {
    let b = src.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    while i < b.len() {
        let c = b[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let two = |s: &str| src[i..].starts_with(s);
        let (tok, len) = if two("<->") {
            (Tok::Iff, 3)
        } else if two("->") {
            (Tok::Implies, 2)
        } else if two("&&") {
            (Tok::And, 2)
        } else if two("||") {
            (Tok::Or, 2)
        } else if let Some((op, n)) = CmpOp::lex(&b[i..]) {
            // The value after the operator is read by the one value lexer
            // the LTL parser uses too (numbers, units such as `m/s`).
            out.push((Tok::Cmp(op), i..i + n));
            i += n;
            match lex_value(src, i, |_| false) {
                None => {}
                Some(Ok((lit, end))) => {
                    let from = src[i..end].len() - src[i..end].trim_start().len();
                    out.push((Tok::Value(lit), i + from..end));
                    i = end;
                }
                Some(Err(e)) => {
                    return Err(PropError {
                        span: e.span(),
                        message: e.to_string(),
                    });
                }
            }
            continue;
        } else {
            match c {
                b'&' => (Tok::And, 1),
                b'|' => (Tok::Or, 1),
                b'!' | b'~' => (Tok::Not, 1),
                b'(' => (Tok::LParen, 1),
                b')' => (Tok::RParen, 1),
                c if c.is_ascii_alphabetic() || c == b'_' => {
                    let mut j = i + 1;
                    while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
                        j += 1;
                    }
                    (Tok::Name(src[i..j].to_string()), j - i)
                }
                _ => {
                    let ch = src[i..].chars().next().unwrap_or('?');
                    return Err(PropError {
                        span: i..i + ch.len_utf8(),
                        message: format!("unexpected character `{ch}`"),
                    });
                }
            }
        };
        i += len;
        out.push((tok, start..i));
    }
    out.push((Tok::End, src.len()..src.len()));
    Ok(out)
}

fn is_name(s: &str) -> bool {
    let mut cs = s.chars();
    matches!(cs.next(), Some(c) if c.is_ascii_lowercase() || c == '_')
        && cs.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

impl Parser<'_> {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].0
    }
    fn span(&self) -> Range<usize> {
        self.toks[self.pos].1.clone()
    }
    fn bump(&mut self) -> (Tok, Range<usize>) {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }
    fn err<T>(&self, message: impl Into<String>) -> Result<T, PropError> {
        Err(PropError {
            span: self.span(),
            message: message.into(),
        })
    }
    fn describe(&self) -> String {
        match self.peek() {
            Tok::End => "end of input".into(),
            _ => format!("`{}`", &self.src[self.span()]),
        }
    }

    fn iff(&mut self) -> Result<PropAst, PropError> {
        let lhs = self.implies()?;
        if *self.peek() == Tok::Iff {
            self.bump();
            let rhs = self.implies()?;
            if *self.peek() == Tok::Iff {
                return self.err("chained `<->` is ambiguous; add parentheses");
            }
            return Ok(PropAst::Iff(Box::new(lhs), Box::new(rhs)));
        }
        Ok(lhs)
    }
    fn implies(&mut self) -> Result<PropAst, PropError> {
        let lhs = self.or()?;
        if *self.peek() == Tok::Implies {
            self.bump();
            let rhs = self.or()?;
            if *self.peek() == Tok::Implies {
                return self.err(
                    "chained `->` is ambiguous (LTL rules read it left-associative, as flloat does); add parentheses",
                );
            }
            return Ok(PropAst::Implies(Box::new(lhs), Box::new(rhs)));
        }
        Ok(lhs)
    }
    // A chain is read by a loop into one n-ary node: its length costs
    // neither parser recursion nor tree depth (only nesting does, bounded by
    // MAX_PROP_DEPTH), so no later pass can overflow the stack on it.
    fn or(&mut self) -> Result<PropAst, PropError> {
        let first = self.and()?;
        if *self.peek() != Tok::Or {
            return Ok(first);
        }
        let mut operands = vec![first];
        while *self.peek() == Tok::Or {
            self.bump();
            operands.push(self.and()?);
        }
        Ok(PropAst::Or(operands))
    }
    fn and(&mut self) -> Result<PropAst, PropError> {
        let first = self.unary()?;
        if *self.peek() != Tok::And {
            return Ok(first);
        }
        let mut operands = vec![first];
        while *self.peek() == Tok::And {
            self.bump();
            operands.push(self.unary()?);
        }
        Ok(PropAst::And(operands))
    }
    fn nested(
        &mut self,
        f: fn(&mut Self) -> Result<PropAst, PropError>,
    ) -> Result<PropAst, PropError> {
        self.depth += 1;
        if self.depth > MAX_PROP_DEPTH {
            return self.err(format!("proposition nested deeper than {MAX_PROP_DEPTH}"));
        }
        let r = f(self);
        self.depth -= 1;
        r
    }
    fn unary(&mut self) -> Result<PropAst, PropError> {
        match self.peek().clone() {
            Tok::Not => {
                self.bump();
                Ok(PropAst::Not(Box::new(self.nested(Self::unary)?)))
            }
            Tok::LParen => {
                let open = self.bump().1;
                let inner = self.nested(Self::iff)?;
                if *self.peek() != Tok::RParen {
                    return Err(PropError {
                        span: self.span(),
                        message: format!(
                            "expected `)` to close `(` at {}..{}, found {}",
                            open.start,
                            open.end,
                            self.describe()
                        ),
                    });
                }
                self.bump();
                Ok(inner)
            }
            Tok::Name(n) if n == "true" => {
                self.bump();
                Ok(PropAst::Const(true))
            }
            Tok::Name(n) if n == "false" => {
                self.bump();
                Ok(PropAst::Const(false))
            }
            Tok::Name(n) => {
                let sp = self.bump().1;
                if !is_name(&n) {
                    return Err(PropError {
                        span: sp,
                        message: format!(
                            "atom names are lower case ([a-z_][a-z0-9_]*), found `{n}`"
                        ),
                    });
                }
                if let Tok::Cmp(op) = *self.peek() {
                    self.bump();
                    let (lit, end) = self.literal(&n, op)?;
                    return Ok(PropAst::Atom(RawAtom {
                        name: n,
                        cmp: Some((op, lit)),
                        span: sp.start..end,
                    }));
                }
                Ok(PropAst::Atom(RawAtom {
                    name: n,
                    cmp: None,
                    span: sp,
                }))
            }
            _ => self.err(format!("expected a proposition, found {}", self.describe())),
        }
    }
    fn literal(&mut self, name: &str, op: CmpOp) -> Result<(Literal, usize), PropError> {
        match self.peek().clone() {
            Tok::Value(v) => {
                let sp = self.bump().1;
                Ok((v, sp.end))
            }
            _ => self.err(format!(
                "expected a value (name or number) after `{name} {}`, found {}",
                op.symbol(),
                self.describe()
            )),
        }
    }
}

/// Parse a proposition.
pub fn parse_prop(src: &str) -> Result<PropAst, PropError> {
    let toks = lex(src)?;
    let mut p = Parser {
        src,
        toks,
        pos: 0,
        depth: 0,
    };
    let ast = p.iff()?;
    if *p.peek() != Tok::End {
        return p.err(format!(
            "expected an operator or end of input, found {}",
            p.describe()
        ));
    }
    Ok(ast)
}

/// A resolved atom: what the labeling Λ evaluates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Atom {
    /// A boolean variable has the given value.
    Bool {
        /// The variable.
        var: VarId,
        /// The value it must have.
        value: bool,
    },
    /// An enumeration variable is (or, negated, is not) a value.
    EnumIs {
        /// The variable.
        var: VarId,
        /// Index of the value in the variable's value list.
        value: u16,
        /// `!=` instead of `==`.
        negate: bool,
    },
    /// A numeric variable compared with a constant (in the variable's unit).
    NumCmp {
        /// The variable.
        var: VarId,
        /// The comparison.
        op: CmpOp,
        /// The constant.
        rhs: f64,
    },
    /// A numeric variable lies inside (or, negated, outside) a named band.
    InBand {
        /// The variable.
        var: VarId,
        /// Index of the band in the variable's band list.
        band: u16,
        /// Lower bound of the band (inclusive).
        lo: f64,
        /// Upper bound of the band (inclusive).
        hi: f64,
        /// `!=` instead of `==`.
        negate: bool,
    },
    /// `prim == p`: the step that produced the state uses primitive `p`.
    Prim {
        /// The primitive.
        kind: PrimitiveKind,
        /// `!=`.
        negate: bool,
    },
    /// `ctl == c`: the producing step acts on control `c`.
    Ctl {
        /// The control.
        control: ControlId,
        /// `!=`.
        negate: bool,
    },
    /// `arg == NAME`: the producing step's named parameter.
    ArgSym {
        /// The interned name.
        sym: SymbolId,
        /// `!=`.
        negate: bool,
    },
    /// `arg OP number`: the producing step's numeric parameter.
    ArgNum {
        /// The comparison.
        op: CmpOp,
        /// The constant.
        rhs: f64,
    },
    /// `stepped`: the state was produced by a step (false only at s0).
    Stepped,
    /// A derived atom declared in the spec.
    Derived(DerivedId),
}

/// The facts about the step that produced a state, as atoms see them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepFacts {
    /// The primitive.
    pub kind: PrimitiveKind,
    /// The control, if any.
    pub control: Option<ControlId>,
    /// The parameter.
    pub arg: StepArg,
}

/// A step parameter after interning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepArg {
    /// No parameter (`observe`).
    None,
    /// An interned name.
    Sym(SymbolId),
    /// A number.
    Num(f64),
}

/// A compiled proposition.
#[derive(Clone, Debug, PartialEq)]
pub enum Prop {
    /// A constant.
    Const(bool),
    /// An atom.
    Atom(Atom),
    /// Negation.
    Not(Box<Prop>),
    /// Conjunction of all.
    And(Vec<Prop>),
    /// Disjunction of any.
    Or(Vec<Prop>),
}

impl Atom {
    /// Λ: the atom's truth in `state`, produced by `step` (`None` at s0).
    /// `derived` is the model's table of derived atoms.
    #[inline]
    pub fn eval(&self, state: &[Value], step: Option<&StepFacts>, derived: &[Prop]) -> Tri {
        let neg = |t: Tri, n: bool| if n { t.negate() } else { t };
        match *self {
            Atom::Bool { var, value } => match state[var.index()] {
                Value::Bool(b) => Tri::from(b == value),
                _ => Tri::Unknown,
            },
            Atom::EnumIs { var, value, negate } => match state[var.index()] {
                Value::Enum(v) => neg(Tri::from(v == value), negate),
                _ => Tri::Unknown,
            },
            Atom::NumCmp { var, op, rhs } => match state[var.index()] {
                Value::Num { lo, hi } => op.eval_interval(lo, hi, rhs),
                _ => Tri::Unknown,
            },
            Atom::InBand {
                var,
                lo: blo,
                hi: bhi,
                negate,
                ..
            } => match state[var.index()] {
                Value::Num { lo, hi } => {
                    let inside = if lo >= blo && hi <= bhi {
                        Tri::True
                    } else if hi < blo || lo > bhi {
                        Tri::False
                    } else {
                        Tri::Unknown
                    };
                    neg(inside, negate)
                }
                _ => Tri::Unknown,
            },
            Atom::Prim { kind, negate } => match step {
                Some(s) => neg(Tri::from(s.kind == kind), negate),
                None => Tri::from(negate),
            },
            Atom::Ctl { control, negate } => match step {
                Some(s) => neg(Tri::from(s.control == Some(control)), negate),
                None => Tri::from(negate),
            },
            Atom::ArgSym { sym, negate } => match step {
                Some(StepFacts {
                    arg: StepArg::Sym(a),
                    ..
                }) => neg(Tri::from(*a == sym), negate),
                _ => Tri::from(negate),
            },
            Atom::ArgNum { op, rhs } => match step {
                Some(StepFacts {
                    arg: StepArg::Num(x),
                    ..
                }) => op.eval_interval(*x, *x, rhs),
                _ => Tri::False,
            },
            Atom::Stepped => Tri::from(step.is_some()),
            Atom::Derived(d) => derived
                .get(d.index())
                .map_or(Tri::Unknown, |p| p.eval(state, step, derived)),
        }
    }
}

impl Prop {
    /// Kleene evaluation.
    pub fn eval(&self, state: &[Value], step: Option<&StepFacts>, derived: &[Prop]) -> Tri {
        match self {
            Prop::Const(b) => Tri::from(*b),
            Prop::Atom(a) => a.eval(state, step, derived),
            Prop::Not(p) => p.eval(state, step, derived).negate(),
            Prop::And(ps) => {
                let mut acc = Tri::True;
                for p in ps {
                    let v = match p {
                        Prop::Atom(a) => a.eval(state, step, derived),
                        _ => p.eval(state, step, derived),
                    };
                    acc = acc.and(v);
                    if acc == Tri::False {
                        break;
                    }
                }
                acc
            }
            Prop::Or(ps) => {
                let mut acc = Tri::False;
                for p in ps {
                    let v = match p {
                        Prop::Atom(a) => a.eval(state, step, derived),
                        _ => p.eval(state, step, derived),
                    };
                    acc = acc.or(v);
                    if acc == Tri::True {
                        break;
                    }
                }
                acc
            }
        }
    }

    /// Every variable the proposition reads (derived atoms expanded).
    pub fn vars(&self, derived: &[Prop], out: &mut Vec<VarId>) {
        match self {
            Prop::Const(_) => {}
            Prop::Atom(
                Atom::Bool { var, .. }
                | Atom::EnumIs { var, .. }
                | Atom::NumCmp { var, .. }
                | Atom::InBand { var, .. },
            ) => {
                if !out.contains(var) {
                    out.push(*var)
                }
            }
            Prop::Atom(Atom::Derived(d)) => {
                if let Some(p) = derived.get(d.index()) {
                    p.vars(derived, out)
                }
            }
            Prop::Atom(_) => {}
            Prop::Not(p) => p.vars(derived, out),
            Prop::And(ps) | Prop::Or(ps) => ps.iter().for_each(|p| p.vars(derived, out)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_precedence_and_comparisons() {
        let p = parse_prop("a & b | !c -> speed_hz <= 50 Hz").unwrap();
        match p {
            PropAst::Implies(l, r) => {
                assert!(matches!(&*l, PropAst::Or(v) if v.len() == 2));
                match *r {
                    PropAst::Atom(RawAtom {
                        name,
                        cmp: Some((CmpOp::Le, Literal::Number { value, unit })),
                        span,
                    }) => {
                        assert_eq!(name, "speed_hz");
                        assert_eq!(value, 50.0);
                        assert_eq!(unit.as_deref(), Some("Hz"));
                        assert_eq!(span, 14..31);
                    }
                    other => panic!("{other:?}"),
                }
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            parse_prop("direction == REV").unwrap(),
            PropAst::Atom(_)
        ));
        assert!(matches!(
            parse_prop("level >= 20%").unwrap(),
            PropAst::Atom(RawAtom {
                cmp: Some((_, Literal::Number { .. })),
                ..
            })
        ));
    }

    #[test]
    fn errors_say_where_and_what() {
        let e = parse_prop("a & ").unwrap_err();
        assert_eq!(e.span, 4..4);
        assert!(e.message.contains("expected a proposition"), "{e}");
        let e = parse_prop("(a | b").unwrap_err();
        assert!(e.message.contains("expected `)`"), "{e}");
        let e = parse_prop("speed ==").unwrap_err();
        assert!(e.message.contains("after `speed ==`"), "{e}");
        let e = parse_prop("Running").unwrap_err();
        assert_eq!(e.span, 0..7);
        let e = parse_prop("a $ b").unwrap_err();
        assert_eq!(e.span, 2..3);
        let e = parse_prop("a -> b -> c").unwrap_err();
        assert!(e.message.contains("chained `->`"), "{e}");
        assert!(parse_prop("a -> (b -> c)").is_ok());
        let deep = "!".repeat(1000) + "a";
        assert!(
            parse_prop(&deep)
                .unwrap_err()
                .message
                .contains("nested deeper")
        );
    }
}
