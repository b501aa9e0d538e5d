//! Hand-written lexer and precedence-climbing parser.
//!
//! The parser is a plain recursive descent over a token vector. Recursion is
//! guarded by [`MAX_DEPTH`], the nesting of the source (parentheses, unary
//! chains, right-associative chains: what the parser recurses on). A
//! left-associative chain `a | b | c | …` is read by a loop, not by
//! recursion, so it does not count as nesting; it still builds a tree one
//! level deeper per operand, and that depth is bounded separately by
//! [`MAX_TREE_DEPTH`], so every later pass (printer, translation,
//! explanation) recurses at most that many levels and no input can
//! overflow the stack.

use std::collections::HashMap;
use std::ops::Range;

use crate::ast::{
    Atom, AtomId, BinaryOp, Bounds, CmpOp, Formula, Literal, Node, NodeId, NodeKind, UnaryOp,
};
use panelshield_tri::atom::{ValueError, lex_value};

/// Maximum nesting depth of a formula: parentheses, unary operators and
/// right-associative operators (`U W S R M T`) inside one another. The
/// operands of a left-associative chain (`a & b & c`, `a | b | c`,
/// `a -> b -> c`) do not nest. Deeper input is a [`ParseError`], never a
/// stack overflow.
pub const MAX_DEPTH: usize = 256;

/// Maximum depth of the syntax tree. A left-associative chain of `k`
/// operands is a tree `k` levels deep (`((a | b) | c) | …`), so this bounds
/// chains (about a thousand operands; parenthesise longer ones into
/// groups) and keeps every recursive pass within a small stack.
pub const MAX_TREE_DEPTH: usize = 1024;

/// Largest bound accepted in `F[a,b]`, `G[a,b]`, `O[a,b]`, `H[a,b]`,
/// `U[a,b]`. Bounds are steps; the monitor's state grows with them.
pub const MAX_BOUND: u32 = 4096;

/// A syntax error: what was expected, and the byte span where it was not
/// found (an empty span at the end for a premature end of input).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message} at {}..{}", span.start, span.end)]
#[non_exhaustive]
pub struct ParseError {
    /// Byte span of the offending token in the source.
    pub span: Range<usize>,
    /// What went wrong, without the position (e.g. `expected formula after
    /// 'U', found end of input`).
    pub message: String,
}

impl ParseError {
    fn new(span: Range<usize>, message: impl Into<String>) -> ParseError {
        ParseError {
            span,
            message: message.into(),
        }
    }
}

/// Parse a formula. See the crate documentation for the grammar.
///
/// # Errors
/// A [`ParseError`] with the byte span of the problem.
pub fn parse(src: &str) -> Result<Formula, ParseError> {
    let (toks, values) = lex(src)?;
    let mut p = Parser::new(src, toks, values);
    let root = p.formula()?;
    p.expect_end()?;
    Ok(Formula {
        nodes: p.nodes,
        root,
        atoms: p.atoms,
        source: src.to_owned(),
    })
}

/// Parse a single atom (`name` or `name OP value`).
pub(crate) fn parse_atom(src: &str) -> Result<Atom, ParseError> {
    let (toks, values) = lex(src)?;
    let mut p = Parser::new(src, toks, values);
    let t = p.peek().clone();
    if t.t != T::Word || !is_atom_name(&src[t.span.clone()]) {
        return Err(ParseError::new(t.span, "expected an atom"));
    }
    p.pos += 1;
    let atom = p.atom_rest(t.span)?;
    p.expect_end()?;
    Ok(atom)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum T {
    Word,
    Number,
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
    Boxx,
    Diamond,
    Cmp(CmpOp),
    /// The value after a comparison: index into the lexer's values.
    Value(u32),
    Eof,
}

#[derive(Clone, Debug)]
struct Token {
    t: T,
    span: Range<usize>,
}

/// The tokens of `src`, and the values of its comparisons (read by the
/// value lexer the IR's propositions use too, [`lex_value`]).
fn lex(src: &str) -> Result<(Vec<Token>, Vec<Literal>), ParseError> {
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut values = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        let two = |s: &[u8]| b[i..].starts_with(s);
        let (t, len) = match c {
            b' ' | b'\t' | b'\n' | b'\r' => {
                i += 1;
                continue;
            }
            b'A'..=b'Z' | b'a'..=b'z' | b'_' => {
                let mut j = i + 1;
                while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
                    j += 1;
                }
                (T::Word, j - i)
            }
            b'0'..=b'9' => {
                let mut j = i + 1;
                while j < b.len() && b[j].is_ascii_digit() {
                    j += 1;
                }
                if j + 1 < b.len() && b[j] == b'.' && b[j + 1].is_ascii_digit() {
                    j += 1;
                    while j < b.len() && b[j].is_ascii_digit() {
                        j += 1;
                    }
                }
                (T::Number, j - i)
            }
            b'(' => (T::LParen, 1),
            b')' => (T::RParen, 1),
            b'[' if two(b"[]") => (T::Boxx, 2),
            b'[' => (T::LBracket, 1),
            b']' => (T::RBracket, 1),
            b',' => (T::Comma, 1),
            b'!' if two(b"!=") => {
                i = comparison(src, i, &mut out, &mut values)?;
                continue;
            }
            b'!' | b'~' => (T::Not, 1),
            b'&' if two(b"&&") => (T::And, 2),
            b'&' => (T::And, 1),
            b'|' if two(b"||") => (T::Or, 2),
            b'|' => (T::Or, 1),
            b'-' if two(b"->") => (T::Implies, 2),
            b'<' if two(b"<->") => (T::Iff, 3),
            b'<' if two(b"<>") => (T::Diamond, 2),
            b'<' | b'>' => {
                i = comparison(src, i, &mut out, &mut values)?;
                continue;
            }
            b'=' if two(b"==") => {
                i = comparison(src, i, &mut out, &mut values)?;
                continue;
            }
            b'=' => {
                return Err(ParseError::new(
                    i..i + 1,
                    "unexpected '=' (equality is written '==')",
                ));
            }
            _ => {
                let ch = src[i..].chars().next().unwrap_or('\u{fffd}');
                let n = ch.len_utf8();
                return Err(ParseError::new(
                    i..i + n,
                    format!("unexpected character {ch:?}"),
                ));
            }
        };
        i += len;
        out.push(Token { t, span: start..i });
    }
    out.push(Token {
        t: T::Eof,
        span: b.len()..b.len(),
    });
    Ok((out, values))
}

/// The comparison operator at `i` and the value after it (when one
/// starts there: the parser says what it expected otherwise); the offset
/// after them.
fn comparison(
    src: &str,
    i: usize,
    out: &mut Vec<Token>,
    values: &mut Vec<Literal>,
) -> Result<usize, ParseError> {
    let Some((op, n)) = CmpOp::lex(&src.as_bytes()[i..]) else {
        return Err(ParseError::new(i..i + 1, "expected a comparison operator"));
    };
    out.push(Token {
        t: T::Cmp(op),
        span: i..i + n,
    });
    let at = i + n;
    match lex_value(src, at, is_keyword) {
        None => Ok(at),
        Some(Ok((v, end))) => {
            let start = end - src[at..end].trim_start().len();
            out.push(Token {
                t: T::Value(values.len() as u32),
                span: start..end,
            });
            values.push(v);
            Ok(end)
        }
        Some(Err(e)) => Err(ParseError::new(
            e.span(),
            match &e {
                ValueError::UnitAfterSlash { span } => format!(
                    "expected a unit after '/', found {}",
                    src.get(span.clone())
                        .filter(|t| !t.is_empty())
                        .map_or("end of input".to_owned(), |t| format!("'{t}'"))
                ),
                _ => e.to_string(),
            },
        )),
    }
}

/// `[a-z_][a-z0-9_]*`
pub(crate) fn is_atom_name(s: &str) -> bool {
    let mut cs = s.bytes();
    matches!(cs.next(), Some(b'a'..=b'z' | b'_'))
        && cs.all(|c| matches!(c, b'a'..=b'z' | b'0'..=b'9' | b'_'))
}

/// The four unary operators that take optional bounds.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Bk {
    F,
    G,
    O,
    H,
}

impl Bk {
    fn bounded(self, b: Bounds) -> UnaryOp {
        match self {
            Bk::F => UnaryOp::EventuallyIn(b),
            Bk::G => UnaryOp::AlwaysIn(b),
            Bk::O => UnaryOp::OnceIn(b),
            Bk::H => UnaryOp::HistoricallyIn(b),
        }
    }
    fn unbounded(self) -> UnaryOp {
        match self {
            Bk::F => UnaryOp::Eventually,
            Bk::G => UnaryOp::Always,
            Bk::O => UnaryOp::Once,
            Bk::H => UnaryOp::Historically,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kw {
    True,
    False,
    Last,
    End,
    Un(UnaryOp),
    Bounded(Bk),
    Bin(BinaryOp),
    U,
}

fn keyword(w: &str) -> Option<Kw> {
    Some(match w {
        "true" | "True" | "TRUE" => Kw::True,
        "false" | "False" | "FALSE" => Kw::False,
        "last" | "Last" | "LAST" => Kw::Last,
        "end" | "End" | "END" => Kw::End,
        "X" => Kw::Un(UnaryOp::Next),
        "WX" | "N" => Kw::Un(UnaryOp::WeakNext),
        "F" => Kw::Bounded(Bk::F),
        "G" => Kw::Bounded(Bk::G),
        "Y" => Kw::Un(UnaryOp::Yesterday),
        "Z" | "WY" => Kw::Un(UnaryOp::WeakYesterday),
        "O" => Kw::Bounded(Bk::O),
        "H" => Kw::Bounded(Bk::H),
        "U" => Kw::U,
        "R" => Kw::Bin(BinaryOp::Release),
        "W" => Kw::Bin(BinaryOp::WeakUntil),
        "M" => Kw::Bin(BinaryOp::StrongRelease),
        "S" => Kw::Bin(BinaryOp::Since),
        "T" => Kw::Bin(BinaryOp::Trigger),
        _ => return None,
    })
}

/// Whether `w` is a reserved word of the formula language.
pub(crate) fn is_keyword(w: &str) -> bool {
    keyword(w).is_some()
}

struct Parser<'s> {
    src: &'s str,
    toks: Vec<Token>,
    values: Vec<Literal>,
    pos: usize,
    nodes: Vec<Node>,
    depth: Vec<u16>,
    atoms: Vec<Atom>,
    atom_index: HashMap<String, AtomId>,
    nesting: usize,
}

impl<'s> Parser<'s> {
    fn new(src: &'s str, toks: Vec<Token>, values: Vec<Literal>) -> Parser<'s> {
        Parser {
            src,
            toks,
            values,
            pos: 0,
            nodes: Vec::new(),
            depth: Vec::new(),
            atoms: Vec::new(),
            atom_index: HashMap::new(),
            nesting: 0,
        }
    }

    fn peek(&self) -> &Token {
        // The token vector always ends with Eof and `pos` never passes it.
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }

    fn bump(&mut self) -> Token {
        let t = self.peek().clone();
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        t
    }

    fn text(&self, t: &Token) -> &'s str {
        &self.src[t.span.clone()]
    }

    fn describe(&self, t: &Token) -> String {
        if t.t == T::Eof {
            "end of input".to_owned()
        } else {
            format!("'{}'", self.text(t))
        }
    }

    fn peek_kw(&self) -> Option<Kw> {
        let t = self.peek();
        if t.t == T::Word {
            keyword(self.text(t))
        } else {
            None
        }
    }

    fn enter(&mut self, span: Range<usize>) -> Result<(), ParseError> {
        self.nesting += 1;
        if self.nesting > MAX_DEPTH {
            return Err(ParseError::new(
                span,
                format!("formula nested deeper than {MAX_DEPTH} levels"),
            ));
        }
        Ok(())
    }

    fn leave(&mut self) {
        self.nesting -= 1;
    }

    fn push(&mut self, kind: NodeKind, span: Range<usize>) -> Result<NodeId, ParseError> {
        let d = 1 + match kind {
            NodeKind::Unary(_, c) => self.depth[c.index()],
            NodeKind::Binary(_, a, b) => self.depth[a.index()].max(self.depth[b.index()]),
            _ => 0,
        };
        if usize::from(d) > MAX_TREE_DEPTH {
            return Err(ParseError::new(
                span,
                format!(
                    "formula too deep: its syntax tree has more than {MAX_TREE_DEPTH} levels \
                     (each operand of a chain such as `a | b | c` adds one; group a long \
                     chain with parentheses)"
                ),
            ));
        }
        self.nodes.push(Node { kind, span });
        self.depth.push(d);
        Ok(NodeId::from_index(self.nodes.len() - 1))
    }

    fn span_of(&self, n: NodeId) -> Range<usize> {
        self.nodes[n.index()].span.clone()
    }

    fn binary(&mut self, op: BinaryOp, a: NodeId, b: NodeId) -> Result<NodeId, ParseError> {
        let span = self.span_of(a).start..self.span_of(b).end;
        self.push(NodeKind::Binary(op, a, b), span)
    }

    fn expect_end(&mut self) -> Result<(), ParseError> {
        let t = self.peek().clone();
        if t.t == T::Eof {
            Ok(())
        } else if t.t == T::RParen {
            Err(ParseError::new(t.span, "unmatched ')'"))
        } else {
            Err(ParseError::new(
                t.span.clone(),
                format!(
                    "expected a binary operator or end of input, found {}",
                    self.describe(&t)
                ),
            ))
        }
    }

    /// formula = imp [ "<->" imp ]
    fn formula(&mut self) -> Result<NodeId, ParseError> {
        let span = self.peek().span.clone();
        self.enter(span)?;
        let r = self.iff();
        self.leave();
        r
    }

    fn iff(&mut self) -> Result<NodeId, ParseError> {
        let lhs = self.imp()?;
        if self.peek().t != T::Iff {
            return Ok(lhs);
        }
        self.bump();
        let rhs = self.operand("<->", Self::imp)?;
        if self.peek().t == T::Iff {
            let t = self.peek().clone();
            return Err(ParseError::new(
                t.span,
                "'<->' does not chain (flloat reads a chain as 'all equal'); add parentheses",
            ));
        }
        self.binary(BinaryOp::Iff, lhs, rhs)
    }

    /// Parse the right operand of `op` with `f`, turning a missing formula
    /// into "expected formula after 'op'".
    fn operand(
        &mut self,
        op: &str,
        f: fn(&mut Self) -> Result<NodeId, ParseError>,
    ) -> Result<NodeId, ParseError> {
        if !self.starts_formula() {
            let t = self.peek().clone();
            return Err(ParseError::new(
                t.span.clone(),
                format!("expected formula after '{op}', found {}", self.describe(&t)),
            ));
        }
        f(self)
    }

    fn starts_formula(&self) -> bool {
        let t = self.peek();
        match t.t {
            T::LParen | T::Not | T::Boxx | T::Diamond => true,
            T::Word => {
                let w = self.text(t);
                match keyword(w) {
                    Some(Kw::Bin(_) | Kw::U) => false,
                    Some(_) => true,
                    None => true, // atoms, and unknown words (reported later)
                }
            }
            _ => false,
        }
    }

    /// imp = or { "->" or }   (left-associative, as in flloat)
    fn imp(&mut self) -> Result<NodeId, ParseError> {
        let mut lhs = self.or()?;
        while self.peek().t == T::Implies {
            self.bump();
            let rhs = self.operand("->", Self::or)?;
            lhs = self.binary(BinaryOp::Implies, lhs, rhs)?;
        }
        Ok(lhs)
    }

    fn or(&mut self) -> Result<NodeId, ParseError> {
        let mut lhs = self.and()?;
        while self.peek().t == T::Or {
            let t = self.bump();
            let op = self.text(&t);
            let rhs = self.operand(op, Self::and)?;
            lhs = self.binary(BinaryOp::Or, lhs, rhs)?;
        }
        Ok(lhs)
    }

    fn and(&mut self) -> Result<NodeId, ParseError> {
        let mut lhs = self.until()?;
        while self.peek().t == T::And {
            let t = self.bump();
            let op = self.text(&t);
            let rhs = self.operand(op, Self::until)?;
            lhs = self.binary(BinaryOp::And, lhs, rhs)?;
        }
        Ok(lhs)
    }

    /// until = release [ ("U" [bounds] | "W" | "S") until ]   (right-associative)
    fn until(&mut self) -> Result<NodeId, ParseError> {
        let lhs = self.release()?;
        let op_start = self.peek().span.start;
        let op = match self.peek_kw() {
            Some(Kw::U) => {
                self.bump();
                match self.bounds()? {
                    Some(b) => BinaryOp::UntilIn(b),
                    None => BinaryOp::Until,
                }
            }
            Some(Kw::Bin(op @ (BinaryOp::WeakUntil | BinaryOp::Since))) => {
                self.bump();
                op
            }
            _ => return Ok(lhs),
        };
        let name = self.src[op_start..self.toks[self.pos - 1].span.end].to_owned();
        let span = self.peek().span.clone();
        self.enter(span)?;
        let rhs = self.operand(&name, Self::until);
        self.leave();
        self.binary(op, lhs, rhs?)
    }

    /// release = unary [ ("R" | "M" | "T") release ]   (right-associative)
    fn release(&mut self) -> Result<NodeId, ParseError> {
        let lhs = self.unary()?;
        let op = match self.peek_kw() {
            Some(Kw::Bin(
                op @ (BinaryOp::Release | BinaryOp::StrongRelease | BinaryOp::Trigger),
            )) => {
                self.bump();
                op
            }
            _ => return Ok(lhs),
        };
        let name = self.text(&self.toks[self.pos - 1]).to_owned();
        let span = self.peek().span.clone();
        self.enter(span)?;
        let rhs = self.operand(&name, Self::release);
        self.leave();
        self.binary(op, lhs, rhs?)
    }

    /// `[lo,hi]` directly after a bounded operator, if present.
    fn bounds(&mut self) -> Result<Option<Bounds>, ParseError> {
        if self.peek().t != T::LBracket {
            return Ok(None);
        }
        let open = self.bump();
        let lo = self.bound_number()?;
        let t = self.bump();
        if t.t != T::Comma {
            return Err(ParseError::new(
                t.span.clone(),
                format!("expected ',' in bounds, found {}", self.describe(&t)),
            ));
        }
        let hi = self.bound_number()?;
        let t = self.bump();
        if t.t != T::RBracket {
            return Err(ParseError::new(
                t.span.clone(),
                format!("expected ']' to close bounds, found {}", self.describe(&t)),
            ));
        }
        if lo > hi {
            return Err(ParseError::new(
                open.span.start..t.span.end,
                format!("empty bounds [{lo},{hi}]: the lower bound exceeds the upper"),
            ));
        }
        Ok(Some(Bounds { lo, hi }))
    }

    fn bound_number(&mut self) -> Result<u32, ParseError> {
        let t = self.bump();
        let text = self.text(&t);
        if t.t != T::Number || text.contains('.') {
            return Err(ParseError::new(
                t.span.clone(),
                format!(
                    "expected a whole number of steps, found {}",
                    self.describe(&t)
                ),
            ));
        }
        match text.parse::<u32>() {
            Ok(n) if n <= MAX_BOUND => Ok(n),
            _ => Err(ParseError::new(
                t.span,
                format!("bound {text} is larger than the maximum {MAX_BOUND}"),
            )),
        }
    }

    fn unary(&mut self) -> Result<NodeId, ParseError> {
        let t = self.peek().clone();
        let op = match t.t {
            T::Not => Some(UnaryOp::Not),
            T::Boxx => Some(UnaryOp::Always),
            T::Diamond => Some(UnaryOp::Eventually),
            T::Word => match keyword(self.text(&t)) {
                Some(Kw::Un(op)) => Some(op),
                Some(Kw::Bounded(_)) => None, // handled below (needs bounds)
                _ => None,
            },
            _ => None,
        };
        let (op, name) = if let Some(op) = op {
            self.bump();
            (op, self.text(&t).to_owned())
        } else if let Some(Kw::Bounded(bk)) = self.peek_kw() {
            self.bump();
            match self.bounds()? {
                Some(b) => (
                    bk.bounded(b),
                    self.src[t.span.start..self.toks[self.pos - 1].span.end].to_owned(),
                ),
                None => (bk.unbounded(), self.text(&t).to_owned()),
            }
        } else {
            return self.primary();
        };
        self.enter(t.span.clone())?;
        let operand = self.operand(&name, Self::unary);
        self.leave();
        let operand = operand?;
        let span = t.span.start..self.span_of(operand).end;
        self.push(NodeKind::Unary(op, operand), span)
    }

    fn primary(&mut self) -> Result<NodeId, ParseError> {
        let t = self.bump();
        match t.t {
            T::LParen => {
                let inner = self.formula()?;
                let close = self.bump();
                if close.t != T::RParen {
                    return Err(ParseError::new(
                        close.span.clone(),
                        format!(
                            "expected ')' to close '(' at {}..{}, found {}",
                            t.span.start,
                            t.span.end,
                            self.describe(&close)
                        ),
                    ));
                }
                // The span of a parenthesised subformula includes the parentheses.
                self.nodes[inner.index()].span = t.span.start..close.span.end;
                Ok(inner)
            }
            T::Word => {
                let w = self.text(&t);
                match keyword(w) {
                    Some(Kw::True) => self.push(NodeKind::True, t.span),
                    Some(Kw::False) => self.push(NodeKind::False, t.span),
                    Some(Kw::Last) => self.push(NodeKind::Last, t.span),
                    Some(Kw::End) => self.push(NodeKind::End, t.span),
                    Some(_) => Err(ParseError::new(
                        t.span.clone(),
                        format!("expected formula, found operator '{w}'"),
                    )),
                    None if is_atom_name(w) => {
                        let atom = self.atom_rest(t.span)?;
                        let span = atom.span.clone();
                        let id = self.intern(atom);
                        self.push(NodeKind::Atom(id), span)
                    }
                    None => Err(ParseError::new(
                        t.span.clone(),
                        format!(
                            "unknown word '{w}': atoms are written [a-z_][a-z0-9_]*, operators are X WX N F G U R W M Y Z WY O H S T"
                        ),
                    )),
                }
            }
            _ => Err(ParseError::new(
                t.span.clone(),
                format!("expected formula, found {}", self.describe(&t)),
            )),
        }
    }

    fn intern(&mut self, atom: Atom) -> AtomId {
        let key = atom.to_string();
        if let Some(&id) = self.atom_index.get(&key) {
            return id;
        }
        let id = AtomId::new(self.atoms.len() as u32);
        self.atoms.push(atom);
        self.atom_index.insert(key, id);
        id
    }

    /// After the name of an atom: an optional `OP value`.
    fn atom_rest(&mut self, name_span: Range<usize>) -> Result<Atom, ParseError> {
        let name = self.src[name_span.clone()].to_owned();
        let T::Cmp(op) = self.peek().t else {
            return Ok(Atom {
                name,
                cmp: None,
                span: name_span,
            });
        };
        let op_tok = self.bump();
        let t = self.bump();
        let (value, end) = match t.t {
            T::Value(ix) => (self.values[ix as usize].clone(), t.span.end),
            _ => {
                return Err(ParseError::new(
                    t.span.clone(),
                    format!(
                        "expected a value after '{}', found {}",
                        self.text(&op_tok),
                        self.describe(&t)
                    ),
                ));
            }
        };
        Ok(Atom {
            name,
            cmp: Some((op, value)),
            span: name_span.start..end,
        })
    }
}
