//! The formula syntax tree: an arena of nodes plus an atom table.

use std::collections::HashMap;
use std::fmt;
use std::ops::Range;

/// Index of an atom in [`Formula::atoms`].
///
/// Identical atoms (same name, same comparison) share one id, so a valuation
/// is one [`Tri`](crate::Tri) per id, in `formula.atoms()` order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(transparent)]
pub struct AtomId(u32);

impl AtomId {
    /// The id with the given index.
    #[inline]
    #[must_use]
    pub const fn new(index: u32) -> AtomId {
        AtomId(index)
    }
    /// The index into [`Formula::atoms`].
    #[inline]
    #[must_use]
    pub const fn index(self) -> usize {
        self.0 as usize
    }
    /// The raw value.
    #[inline]
    #[must_use]
    pub const fn as_u32(self) -> u32 {
        self.0
    }
}

/// Index of a node in [`Formula::nodes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(transparent)]
pub struct NodeId(u32);

impl NodeId {
    /// The index into [`Formula::nodes`].
    #[inline]
    #[must_use]
    pub const fn index(self) -> usize {
        self.0 as usize
    }
    pub(crate) const fn from_index(i: usize) -> NodeId {
        NodeId(i as u32)
    }
}

/// The operator and the value of a comparison atom such as
/// `speed_hz <= 50 Hz`: the types the IR's propositions use too, read by
/// the one value lexer ([`panelshield_tri::atom`]).
pub use panelshield_tri::atom::{CmpOp, Literal};

/// An atomic proposition: a name, or a comparison `name OP value`.
///
/// The crate treats every atom as an opaque proposition whose truth value at
/// each step is supplied by the caller: `speed <= 50` and `speed <= 60` are
/// two independent atoms here (the caller may add constraints relating them).
#[derive(Clone, Debug)]
pub struct Atom {
    /// The name, `[a-z_][a-z0-9_]*`.
    pub name: String,
    /// The comparison, if any.
    pub cmp: Option<(CmpOp, Literal)>,
    /// Byte span of the first occurrence in the source text.
    pub span: Range<usize>,
}

impl Atom {
    /// Whether two atoms denote the same proposition (spans ignored).
    #[must_use]
    pub fn same(&self, other: &Atom) -> bool {
        self.name == other.name && self.cmp == other.cmp
    }

    /// The comparison, borrowed: the form a panel model resolves an atom
    /// from (`panelshield_ir::Model::resolve_atom(&a.name, a.comparison())`).
    #[must_use]
    pub fn comparison(&self) -> Option<(CmpOp, &Literal)> {
        self.cmp.as_ref().map(|(op, v)| (*op, v))
    }
}

impl PartialEq for Atom {
    /// Equality ignores the span.
    fn eq(&self, other: &Atom) -> bool {
        self.same(other)
    }
}

impl fmt::Display for Atom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)?;
        if let Some((op, v)) = &self.cmp {
            write!(f, " {} {v}", op.symbol())?;
        }
        Ok(())
    }
}

/// Step bounds `[lo,hi]` of a bounded operator, `lo <= hi`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Bounds {
    /// Lower bound in steps (inclusive).
    pub lo: u32,
    /// Upper bound in steps (inclusive).
    pub hi: u32,
}

/// Unary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UnaryOp {
    /// `!` (also `~`).
    Not,
    /// `X`, strong next: false at the last step.
    Next,
    /// `WX` (also `N`), weak next: true at the last step.
    WeakNext,
    /// `F` (also `<>`), eventually.
    Eventually,
    /// `G` (also `[]`), always.
    Always,
    /// `Y`, yesterday: false at step 0.
    Yesterday,
    /// `Z` (also `WY`), weak yesterday: true at step 0.
    WeakYesterday,
    /// `O`, once.
    Once,
    /// `H`, historically.
    Historically,
    /// `F[a,b]`: at some step in `i+a ..= i+b` (false if the trace ends before `i+a`).
    EventuallyIn(Bounds),
    /// `G[a,b]`: at every step in `i+a ..= i+b` that exists.
    AlwaysIn(Bounds),
    /// `O[a,b]`: at some step in `i-b ..= i-a` that exists.
    OnceIn(Bounds),
    /// `H[a,b]`: at every step in `i-b ..= i-a` that exists.
    HistoricallyIn(Bounds),
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinaryOp {
    /// `&` (also `&&`).
    And,
    /// `|` (also `||`).
    Or,
    /// `->`.
    Implies,
    /// `<->`.
    Iff,
    /// `U`, strong until.
    Until,
    /// `R`, release (weak).
    Release,
    /// `W`, weak until.
    WeakUntil,
    /// `M`, strong release.
    StrongRelease,
    /// `S`, since (strong).
    Since,
    /// `T`, trigger (weak dual of since).
    Trigger,
    /// `U[a,b]`: `ψ` at some step `j` in `i+a ..= i+b`, `φ` at every step in `i .. j`.
    UntilIn(Bounds),
}

/// What a node is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NodeKind {
    /// `true`.
    True,
    /// `false`.
    False,
    /// `last`: holds exactly at the final step.
    Last,
    /// `end`: holds only on the empty trace (flloat's `G false`), so it is
    /// false at every step of the non-empty traces this crate evaluates.
    End,
    /// An atom.
    Atom(AtomId),
    /// A unary operator applied to a subformula.
    Unary(UnaryOp, NodeId),
    /// A binary operator applied to two subformulas.
    Binary(BinaryOp, NodeId, NodeId),
}

/// One node of the syntax tree.
#[derive(Clone, Debug)]
pub struct Node {
    /// What the node is.
    pub kind: NodeKind,
    /// Byte span in [`Formula::source`] (for a parenthesised subformula,
    /// parentheses included).
    pub span: Range<usize>,
}

/// A parsed LTLf formula: an arena of nodes (children always precede their
/// parents), the root, the atom table and the source text.
#[derive(Clone, Debug)]
pub struct Formula {
    pub(crate) nodes: Vec<Node>,
    pub(crate) root: NodeId,
    pub(crate) atoms: Vec<Atom>,
    pub(crate) source: String,
}

impl Formula {
    /// The root node.
    #[must_use]
    pub fn root(&self) -> NodeId {
        self.root
    }
    /// All nodes; children precede parents, the root is the last node reachable.
    #[must_use]
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }
    /// One node. Ids come from this formula; a foreign id past the end gives
    /// the root (no panic).
    #[must_use]
    pub fn node(&self, id: NodeId) -> &Node {
        self.nodes
            .get(id.index())
            .unwrap_or(&self.nodes[self.root.index()])
    }
    /// The atom table, indexed by [`AtomId`].
    #[must_use]
    pub fn atoms(&self) -> &[Atom] {
        &self.atoms
    }
    /// The source text the spans point into.
    #[must_use]
    pub fn source(&self) -> &str {
        &self.source
    }
    /// The spans of implications written as an unparenthesized chain
    /// `a -> b -> c`, in node order: children before parents, so a chain
    /// comes before a longer chain that contains it.
    ///
    /// The grammar reads such a chain left-associatively, `(a -> b) -> c`,
    /// as flloat does; most readers expect `a -> (b -> c)`. The parser
    /// accepts it for compatibility; a caller that wants every formula
    /// unambiguous (PanelShield's rule bases do) rejects a formula with any.
    /// `(a -> b) -> c` and `a -> (b -> c)` are not chains.
    #[must_use]
    pub fn implication_chains(&self) -> Vec<Range<usize>> {
        self.nodes
            .iter()
            .filter_map(|n| {
                let NodeKind::Binary(BinaryOp::Implies, lhs, _) = n.kind else {
                    return None;
                };
                let l = self.node(lhs);
                let NodeKind::Binary(BinaryOp::Implies, a, b) = l.kind else {
                    return None;
                };
                // A parenthesised operand's span includes its parentheses,
                // so it is wider than its own operands' extent.
                let bare = self.node(a).span.start..self.node(b).span.end;
                (l.span == bare).then(|| n.span.clone())
            })
            .collect()
    }

    /// The atom written as `text` (e.g. `"door_open"` or `"speed <= 50 Hz"`),
    /// if the formula mentions it. The text is parsed as one atom, so spacing
    /// does not matter.
    #[must_use]
    pub fn lookup_atom(&self, text: &str) -> Option<AtomId> {
        let atom = crate::parse::parse_atom(text).ok()?;
        self.atoms
            .iter()
            .position(|a| a.same(&atom))
            .map(|i| AtomId(i as u32))
    }
    /// The printed form of the subformula rooted at `id`.
    #[must_use]
    pub fn subformula_string(&self, id: NodeId) -> String {
        crate::print::print_node(self, id)
    }
    /// Nesting depth of the tree (an atom has depth 1).
    #[must_use]
    pub fn depth(&self) -> usize {
        let mut d = vec![0usize; self.nodes.len()];
        for (i, n) in self.nodes.iter().enumerate() {
            d[i] = 1 + match n.kind {
                NodeKind::Unary(_, c) => d[c.index()],
                NodeKind::Binary(_, a, b) => d[a.index()].max(d[b.index()]),
                _ => 0,
            };
        }
        d.get(self.root.index()).copied().unwrap_or(1)
    }

    /// The negation `!(self)` as a new formula (spans point into the old source).
    #[must_use]
    pub fn negated(&self) -> Formula {
        let mut f = self.clone();
        let span = f.nodes[f.root.index()].span.clone();
        f.nodes.push(Node {
            kind: NodeKind::Unary(UnaryOp::Not, f.root),
            span,
        });
        f.root = NodeId::from_index(f.nodes.len() - 1);
        f
    }

    /// The conjunction of `formulas` as one formula, with the atom tables
    /// merged (identical atoms get one id). `None` for an empty list.
    /// Spans of the parts keep pointing into their own sources; the combined
    /// source is the printed conjunction.
    #[must_use]
    pub fn conjunction(formulas: &[&Formula]) -> Option<Formula> {
        let (first, rest) = formulas.split_first()?;
        let mut out = (*first).clone();
        let mut key: HashMap<String, u32> = HashMap::new();
        for (i, a) in out.atoms.iter().enumerate() {
            key.insert(a.to_string(), i as u32);
        }
        let mut roots = vec![out.root];
        for g in rest {
            let offset = out.nodes.len();
            let remap: Vec<u32> = g
                .atoms
                .iter()
                .map(|a| {
                    *key.entry(a.to_string()).or_insert_with(|| {
                        out.atoms.push(a.clone());
                        (out.atoms.len() - 1) as u32
                    })
                })
                .collect();
            let sh = |n: NodeId| NodeId::from_index(n.index() + offset);
            for n in &g.nodes {
                let kind = match n.kind {
                    NodeKind::Atom(a) => NodeKind::Atom(AtomId(remap[a.index()])),
                    NodeKind::Unary(op, c) => NodeKind::Unary(op, sh(c)),
                    NodeKind::Binary(op, a, b) => NodeKind::Binary(op, sh(a), sh(b)),
                    k => k,
                };
                out.nodes.push(Node {
                    kind,
                    span: n.span.clone(),
                });
            }
            roots.push(sh(g.root));
        }
        // A balanced tree keeps the depth logarithmic in the number of parts.
        while roots.len() > 1 {
            let mut next = Vec::with_capacity(roots.len().div_ceil(2));
            for pair in roots.chunks(2) {
                if let [a, b] = pair {
                    out.nodes.push(Node {
                        kind: NodeKind::Binary(BinaryOp::And, *a, *b),
                        span: 0..0,
                    });
                    next.push(NodeId::from_index(out.nodes.len() - 1));
                } else {
                    next.push(pair[0]);
                }
            }
            roots = next;
        }
        out.root = roots[0];
        out.source = out.to_string();
        Some(out)
    }
}

impl PartialEq for Formula {
    /// Structural equality of the trees reachable from the roots, ignoring
    /// spans, arena layout and atom numbering (atoms compare by content).
    fn eq(&self, other: &Formula) -> bool {
        let mut stack = vec![(self.root, other.root)];
        while let Some((a, b)) = stack.pop() {
            let (Some(na), Some(nb)) = (self.nodes.get(a.index()), other.nodes.get(b.index()))
            else {
                return false;
            };
            match (na.kind, nb.kind) {
                (NodeKind::Atom(x), NodeKind::Atom(y)) => {
                    match (self.atoms.get(x.index()), other.atoms.get(y.index())) {
                        (Some(p), Some(q)) if p.same(q) => {}
                        _ => return false,
                    }
                }
                (NodeKind::Unary(o1, c1), NodeKind::Unary(o2, c2)) if o1 == o2 => {
                    stack.push((c1, c2));
                }
                (NodeKind::Binary(o1, l1, r1), NodeKind::Binary(o2, l2, r2)) if o1 == o2 => {
                    stack.push((l1, l2));
                    stack.push((r1, r2));
                }
                (k1, k2) => {
                    let leaf = |k: NodeKind| {
                        !matches!(
                            k,
                            NodeKind::Atom(_) | NodeKind::Unary(..) | NodeKind::Binary(..)
                        )
                    };
                    if !(leaf(k1) && k1 == k2) {
                        return false;
                    }
                }
            }
        }
        true
    }
}
