//! The printer: prints a form that parses back to the same tree.
//!
//! Parentheses are inserted exactly where precedence or associativity
//! require them, so `parse(&f.to_string())` equals `f` (modulo spans)
//! for every formula; aliases print in their canonical spelling (`N` as
//! `WX`, `WY` as `Z`, `[]` as `G`, `<>` as `F`, `~` as `!`, `&&` as `&`).

use std::fmt::{self, Write};

use crate::ast::{BinaryOp, Formula, NodeId, NodeKind, UnaryOp};

const IFF: u8 = 1;
const IMP: u8 = 2;
const OR: u8 = 3;
const AND: u8 = 4;
const UNTIL: u8 = 5;
const RELEASE: u8 = 6;
const UNARY: u8 = 7;
const PRIMARY: u8 = 8;

fn level(f: &Formula, n: NodeId) -> u8 {
    match f.node(n).kind {
        NodeKind::Binary(op, ..) => binary_level(op),
        NodeKind::Unary(..) => UNARY,
        _ => PRIMARY,
    }
}

fn binary_level(op: BinaryOp) -> u8 {
    match op {
        BinaryOp::Iff => IFF,
        BinaryOp::Implies => IMP,
        BinaryOp::Or => OR,
        BinaryOp::And => AND,
        BinaryOp::Until | BinaryOp::WeakUntil | BinaryOp::Since | BinaryOp::UntilIn(_) => UNTIL,
        BinaryOp::Release | BinaryOp::StrongRelease | BinaryOp::Trigger => RELEASE,
    }
}

/// The canonical spelling of a unary operator (`F[1,3]` for bounded ones).
#[must_use]
pub fn unary_symbol(op: UnaryOp) -> String {
    match op {
        UnaryOp::Not => "!".into(),
        UnaryOp::Next => "X".into(),
        UnaryOp::WeakNext => "WX".into(),
        UnaryOp::Eventually => "F".into(),
        UnaryOp::Always => "G".into(),
        UnaryOp::Yesterday => "Y".into(),
        UnaryOp::WeakYesterday => "Z".into(),
        UnaryOp::Once => "O".into(),
        UnaryOp::Historically => "H".into(),
        UnaryOp::EventuallyIn(b) => format!("F[{},{}]", b.lo, b.hi),
        UnaryOp::AlwaysIn(b) => format!("G[{},{}]", b.lo, b.hi),
        UnaryOp::OnceIn(b) => format!("O[{},{}]", b.lo, b.hi),
        UnaryOp::HistoricallyIn(b) => format!("H[{},{}]", b.lo, b.hi),
    }
}

/// The canonical spelling of a binary operator.
#[must_use]
pub fn binary_symbol(op: BinaryOp) -> String {
    match op {
        BinaryOp::And => "&".into(),
        BinaryOp::Or => "|".into(),
        BinaryOp::Implies => "->".into(),
        BinaryOp::Iff => "<->".into(),
        BinaryOp::Until => "U".into(),
        BinaryOp::Release => "R".into(),
        BinaryOp::WeakUntil => "W".into(),
        BinaryOp::StrongRelease => "M".into(),
        BinaryOp::Since => "S".into(),
        BinaryOp::Trigger => "T".into(),
        BinaryOp::UntilIn(b) => format!("U[{},{}]", b.lo, b.hi),
    }
}

fn write_node(f: &Formula, n: NodeId, min: u8, out: &mut String) -> fmt::Result {
    if level(f, n) < min {
        out.push('(');
        write_node(f, n, 0, out)?;
        out.push(')');
        return Ok(());
    }
    match f.node(n).kind {
        NodeKind::True => out.push_str("true"),
        NodeKind::False => out.push_str("false"),
        NodeKind::Last => out.push_str("last"),
        NodeKind::End => out.push_str("end"),
        NodeKind::Atom(a) => match f.atoms().get(a.index()) {
            Some(atom) => write!(out, "{atom}")?,
            None => out.push_str("<bad atom>"),
        },
        NodeKind::Unary(op, c) => {
            out.push_str(&unary_symbol(op));
            if op != UnaryOp::Not {
                out.push(' ');
            }
            write_node(f, c, UNARY, out)?;
        }
        NodeKind::Binary(op, a, b) => {
            let (lmin, rmin) = match binary_level(op) {
                IFF => (IMP, IMP),
                IMP => (IMP, OR),
                OR => (OR, AND),
                AND => (AND, UNTIL),
                UNTIL => (RELEASE, UNTIL),
                _ => (UNARY, RELEASE),
            };
            write_node(f, a, lmin, out)?;
            write!(out, " {} ", binary_symbol(op))?;
            write_node(f, b, rmin, out)?;
        }
    }
    Ok(())
}

pub(crate) fn print_node(f: &Formula, n: NodeId) -> String {
    let mut s = String::new();
    // Writing into a String cannot fail.
    let _ = write_node(f, n, 0, &mut s);
    s
}

impl fmt::Display for Formula {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        out.write_str(&print_node(self, self.root()))
    }
}
