//! Parser: errors with spans, depth limit, precedence, atoms, printing.

use panelshield_ltl::{CmpOp, Literal, MAX_DEPTH, MAX_TREE_DEPTH, parse};

fn err(src: &str) -> (String, std::ops::Range<usize>) {
    match parse(src) {
        Ok(f) => panic!("{src:?} parsed as {f}"),
        Err(e) => (e.to_string(), e.span),
    }
}

#[test]
fn error_messages_and_spans() {
    let cases: &[(&str, &str, std::ops::Range<usize>)] = &[
        (
            "a U",
            "expected formula after 'U', found end of input at 3..3",
            3..3,
        ),
        (
            "G (a -> )",
            "expected formula after '->', found ')' at 8..9",
            8..9,
        ),
        (
            "a U[1,2] )",
            "expected formula after 'U[1,2]', found ')' at 9..10",
            9..10,
        ),
        (
            "F[0,3]",
            "expected formula after 'F[0,3]', found end of input at 6..6",
            6..6,
        ),
        (
            "(a & b",
            "expected ')' to close '(' at 0..1, found end of input at 6..6",
            6..6,
        ),
        (
            "a b",
            "expected a binary operator or end of input, found 'b' at 2..3",
            2..3,
        ),
        ("a )", "unmatched ')' at 2..3", 2..3),
        (
            "a = b",
            "unexpected '=' (equality is written '==') at 2..3",
            2..3,
        ),
        ("a $ b", "unexpected character '$' at 2..3", 2..3),
        (
            "x <= ",
            "expected a value after '<=', found end of input at 5..5",
            5..5,
        ),
        (
            "F[3,1] a",
            "empty bounds [3,1]: the lower bound exceeds the upper at 1..6",
            1..6,
        ),
        ("F[1 a", "expected ',' in bounds, found 'a' at 4..5", 4..5),
        (
            "G[0,99999] a",
            "bound 99999 is larger than the maximum 4096 at 4..9",
            4..9,
        ),
        (
            "F[0.5,1] a",
            "expected a whole number of steps, found '0.5' at 2..5",
            2..5,
        ),
        ("U a", "expected formula, found operator 'U' at 0..1", 0..1),
        (
            "a & Foo",
            "unknown word 'Foo': atoms are written [a-z_][a-z0-9_]*, operators are X WX N F G U R W M Y Z WY O H S T at 4..7",
            4..7,
        ),
        (
            "a <-> b <-> c",
            "'<->' does not chain (flloat reads a chain as 'all equal'); add parentheses at 8..11",
            8..11,
        ),
        ("", "expected formula, found end of input at 0..0", 0..0),
        (
            "v < 2 m/",
            "expected a unit after '/', found end of input at 8..8",
            8..8,
        ),
        ("é", "unexpected character 'é' at 0..2", 0..2),
    ];
    for (src, msg, span) in cases {
        let (m, s) = err(src);
        assert_eq!(&m, msg, "message for {src:?}");
        assert_eq!(&s, span, "span for {src:?}");
    }
}

#[test]
fn depth_limit_is_an_error_not_a_stack_overflow() {
    let ok = format!("{}a", "!".repeat(MAX_DEPTH - 1));
    assert_eq!(parse(&ok).unwrap().depth(), MAX_DEPTH);
    for src in [
        format!("{}a", "!".repeat(MAX_DEPTH)),
        format!("{}a", "X ".repeat(100_000)),
        format!("{}a{}", "(".repeat(100_000), ")".repeat(100_000)),
        format!("a{}", " U a".repeat(100_000)),
    ] {
        let (m, _) = err(&src);
        assert!(m.contains("nested deeper than 256 levels"), "{m}");
    }
    // Chain operands do not nest: a flat disjunction of 257 (or 1000)
    // atoms parses; only a chain deeper than MAX_TREE_DEPTH is refused,
    // and the message says what counts.
    for k in [257, 300, MAX_TREE_DEPTH - 1] {
        let flat = (0..k)
            .map(|i| format!("a{i}"))
            .collect::<Vec<_>>()
            .join(" | ");
        let f = parse(&flat).unwrap_or_else(|e| panic!("{k} operands: {e}"));
        assert_eq!(f.atoms().len(), k);
        let implications = format!("a{}", " -> a".repeat(k - 1));
        parse(&implications).unwrap();
    }
    for src in [
        format!("a{}", " & a".repeat(100_000)),
        format!("a{}", " | b".repeat(MAX_TREE_DEPTH)),
    ] {
        let (m, span) = err(&src);
        assert!(
            m.contains("formula too deep: its syntax tree has more than 1024 levels")
                && m.contains("each operand of a chain"),
            "{m}"
        );
        assert!(span.end <= src.len());
    }
}

/// The deepest formulas the parser accepts go through every recursive pass
/// (printer, monitor, explanation, satisfiability) on a test thread's
/// stack.
#[test]
fn deepest_accepted_formulas_do_not_overflow_the_stack() {
    use panelshield_ltl::Tri;
    let chain = format!("a{}", " | a".repeat(MAX_TREE_DEPTH - 1));
    let nested = format!("{}a", "!".repeat(MAX_DEPTH - 1));
    let mixed = format!(
        "G ({})",
        (0..MAX_TREE_DEPTH - 2)
            .map(|i| format!("p{}", i % 60))
            .collect::<Vec<_>>()
            .join(" & ")
    );
    for src in [chain, nested, mixed] {
        let f = parse(&src).unwrap();
        assert_eq!(parse(&f.to_string()).unwrap(), f);
        let trace = vec![vec![Tri::False; f.atoms().len()]; 3];
        let r = panelshield_ltl::check(&f, &trace).unwrap();
        assert_eq!(
            r.explanation.is_some(),
            r.report.verdict != panelshield_ltl::Verdict::Satisfied
        );
        panelshield_ltl::is_satisfiable(&f).unwrap();
    }
}

fn same(a: &str, b: &str) {
    assert_eq!(parse(a).unwrap(), parse(b).unwrap(), "{a:?} vs {b:?}");
}

fn differ(a: &str, b: &str) {
    assert_ne!(parse(a).unwrap(), parse(b).unwrap(), "{a:?} vs {b:?}");
}

#[test]
fn precedence_and_associativity() {
    same("a <-> b -> c", "a <-> (b -> c)");
    same("a -> b | c", "a -> (b | c)");
    same("a | b & c", "a | (b & c)");
    same("a & b U c", "a & (b U c)");
    same("a U b R c", "a U (b R c)");
    same("a U b U c", "a U (b U c)");
    same("a R b R c", "a R (b R c)");
    same("a S b W c", "a S (b W c)");
    same("a T b M c", "a T (b M c)");
    same("a -> b -> c", "(a -> b) -> c");
    differ("a -> b -> c", "a -> (b -> c)");
    same("a & b & c", "(a & b) & c");
    differ("a & b & c", "a & (b & c)");
    same("F a U b", "(F a) U b");
    same("!a U b", "(!a) U b");
    same("G a -> F b", "(G a) -> (F b)");
    same("X X a", "X (X a)");
    same("a U[1,3] b R c", "a U[1,3] (b R c)");
    // Aliases.
    same("[] <> a", "G F a");
    same("N a", "WX a");
    same("WY a", "Z a");
    same("~a", "!a");
    same("a && b || c", "(a & b) | c");
    same("TRUE & Last & End", "true & last & end");
    same("G[ 1 , 2 ] a", "G[1,2] a");
}

#[test]
fn atoms_and_interning() {
    let f = parse("direction == REV & speed <= 50 Hz & t >= 2.5s & level < 80 % & v < 0.5 m/s & x > -3 & mode == R & door_open").unwrap();
    let a = f.atoms();
    assert_eq!(a.len(), 8);
    assert_eq!(a[0].name, "direction");
    assert_eq!(a[0].cmp, Some((CmpOp::Eq, Literal::Ident("REV".into()))));
    assert_eq!(
        a[1].cmp,
        Some((
            CmpOp::Le,
            Literal::Number {
                value: 50.0,
                unit: Some("Hz".into())
            }
        ))
    );
    assert_eq!(
        a[2].cmp,
        Some((
            CmpOp::Ge,
            Literal::Number {
                value: 2.5,
                unit: Some("s".into())
            }
        ))
    );
    assert_eq!(
        a[3].cmp,
        Some((
            CmpOp::Lt,
            Literal::Number {
                value: 80.0,
                unit: Some("%".into())
            }
        ))
    );
    assert_eq!(
        a[4].cmp,
        Some((
            CmpOp::Lt,
            Literal::Number {
                value: 0.5,
                unit: Some("m/s".into())
            }
        ))
    );
    assert_eq!(
        a[5].cmp,
        Some((
            CmpOp::Gt,
            Literal::Number {
                value: -3.0,
                unit: None
            }
        ))
    );
    assert_eq!(a[6].cmp, Some((CmpOp::Eq, Literal::Ident("R".into()))));
    assert_eq!(a[7].cmp, None);
    assert_eq!(&f.source()[a[1].span.clone()], "speed <= 50 Hz");
    // Identical atoms share an id, whatever the spacing or spelling of the number.
    let g = parse("speed<=50Hz & speed <= 50.0 Hz & a & a & x == -0 & x == 0").unwrap();
    assert_eq!(g.atoms().len(), 3);
    assert_eq!(
        g.lookup_atom("speed <=   50 Hz").map(|i| i.index()),
        Some(0)
    );
    assert_eq!(g.lookup_atom("a").map(|i| i.index()), Some(1));
    assert_eq!(g.lookup_atom("nope"), None);
    // Keywords are not atoms.
    assert!(
        parse("true & last & end & false")
            .unwrap()
            .atoms()
            .is_empty()
    );
    // A keyword cannot be a unit: `x < 5 U y` is an until.
    let u = parse("x < 5 U y").unwrap();
    assert_eq!(u.to_string(), "x < 5 U y");
    assert_eq!(u.atoms().len(), 2);
}

#[test]
fn printer_output() {
    for (src, printed) in [
        (
            "G(start -> O ready_checked)",
            "G (start -> O ready_checked)",
        ),
        ("a -> (b -> c)", "a -> (b -> c)"),
        ("(a -> b) -> c", "a -> b -> c"),
        ("a & (b & c)", "a & (b & c)"),
        ("!(a & b)", "!(a & b)"),
        ("!!a", "!!a"),
        ("[] (a -> <> b)", "G (a -> F b)"),
        ("(a U b) U c", "(a U b) U c"),
        ("F[0,3] (a U[1,2] b)", "F[0,3] (a U[1,2] b)"),
        ("speed<=50Hz", "speed <= 50 Hz"),
        ("level<80%", "level < 80 %"),
        ("N WY a", "WX Z a"),
        ("(a <-> b) <-> c", "(a <-> b) <-> c"),
    ] {
        let f = parse(src).unwrap();
        assert_eq!(f.to_string(), printed, "{src}");
        assert_eq!(parse(printed).unwrap(), f, "round trip of {src}");
    }
}

#[test]
fn spans_cover_subformulas() {
    let src = "G (start -> O ready_checked)";
    let f = parse(src).unwrap();
    let texts: Vec<&str> = f.nodes().iter().map(|n| &src[n.span.clone()]).collect();
    assert!(texts.contains(&"O ready_checked"));
    // A parenthesised subformula's span includes its parentheses.
    assert!(texts.contains(&"(start -> O ready_checked)"));
    assert_eq!(&src[f.node(f.root()).span.clone()], src);
}

#[test]
fn implication_chains_are_found_by_span() {
    let chains = |src: &str| parse(src).expect(src).implication_chains();
    // The chain itself, and inside larger formulas (its span is the outer
    // implication's, parentheses included when it is written in them).
    assert_eq!(chains("a -> b -> c"), vec![0..11]);
    assert_eq!(chains("G(a -> b -> c)"), vec![1..14]);
    assert_eq!(chains("a -> b -> c -> d"), vec![0..11, 0..16]);
    assert_eq!(chains("(a) -> (b) -> c"), vec![0..15]);
    assert_eq!(chains("x & (a -> b -> c) | y"), vec![4..17]);
    // Parenthesised either way, or no chain at all.
    for src in [
        "(a -> b) -> c",
        "((a -> b)) -> c",
        "a -> (b -> c)",
        "(a) -> (b) | c",
        "a -> b",
        "G(a -> F b) -> c",
        "a & b -> c",
        "true",
    ] {
        assert_eq!(chains(src), Vec::<std::ops::Range<usize>>::new(), "{src}");
    }
}
