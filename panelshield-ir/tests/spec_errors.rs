//! Every kind of spec error is reported with file, line, column and what was
//! expected — and all errors of a file come together.

use panelshield_ir::Panel;

const BASE: &str = r#"[panel]
name = "t"
title = "test panel"
confidence_threshold = 0.9

[[clause]]
id = "C-1"
document = "manual"
section = "1"
text = "Do things safely."

[[variable]]
name = "power"
type = "bool"
role = "state"

[[variable]]
name = "mode"
type = "enum"
values = ["A", "B"]
role = "mode"

[[variable]]
name = "temp"
type = "number"
unit = "C"
range = [0.0, 100.0]
role = "reading"

[[control]]
id = "mode_sel"
kind = "selector"
positions = ["A", "B"]

[[control]]
id = "go"
kind = "button"
"#;

/// Load BASE + extra and return the diagnostics as `line:col: message`.
fn errors(extra: &str) -> Vec<String> {
    let text = format!("{BASE}{extra}");
    match Panel::from_toml("t.toml", &text) {
        Ok(_) => vec![],
        Err(d) => {
            d.0.iter()
                .map(|d| format!("{}:{}: {}", d.line, d.column, d.message))
                .collect()
        }
    }
}

fn base_lines() -> usize {
    BASE.lines().count()
}

#[test]
fn base_spec_is_valid() {
    assert_eq!(errors(""), Vec::<String>::new());
}

#[test]
fn toml_syntax_error_is_located() {
    let e = errors("[[variable]\nname = 1\n");
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].starts_with(&format!("{}:", base_lines() + 1)), "{e:?}");
    assert!(e[0].contains("TOML syntax"), "{e:?}");
}

#[test]
fn unknown_section_and_field() {
    let e = errors(
        "[[varible]]\nname = \"x\"\n\n[[control]]\nid = \"b\"\nkind = \"button\"\nlabl = \"B\"\n",
    );
    assert_eq!(e.len(), 2, "{e:?}");
    assert!(
        e.iter().any(|m| m.contains("unknown section `varible`")),
        "{e:?}"
    );
    assert!(
        e.iter().any(|m| m.contains("unknown field `labl`")),
        "{e:?}"
    );
}

#[test]
fn malformed_number_and_wrong_type() {
    let e = errors(
        "[[variable]]\nname = \"p\"\ntype = \"number\"\nunit = \"bar\"\nrange = [0.0, \"ten\"]\nrole = \"reading\"\n",
    );
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].starts_with(&format!("{}:", base_lines() + 5)), "{e:?}");
    let e = errors(
        "[[variable]]\nname = \"p\"\ntype = \"number\"\nunit = \"bar\"\nrange = [10.0, 0.0]\nrole = \"reading\"\n",
    );
    assert!(e[0].contains("finite min <= max"), "{e:?}");
}

#[test]
fn duplicates_and_bad_names() {
    let e = errors(
        "[[variable]]\nname = \"power\"\ntype = \"bool\"\nrole = \"state\"\n\n[[control]]\nid = \"Go2\"\nkind = \"button\"\n\n[[clause]]\nid = \"C-1\"\ndocument = \"m\"\nsection = \"2\"\ntext = \"x\"\n",
    );
    assert_eq!(e.len(), 3, "{e:?}");
    assert!(
        e.iter().any(|m| m.contains("duplicate variable `power`")),
        "{e:?}"
    );
    assert!(
        e.iter().any(|m| m.contains("control id `Go2` must match")),
        "{e:?}"
    );
    assert!(
        e.iter().any(|m| m.contains("duplicate clause id `C-1`")),
        "{e:?}"
    );
}

#[test]
fn guard_errors_point_into_the_string() {
    let line = base_lines() + 5;
    let e = errors(
        "[[action]]\nprimitive = \"control_trigger\"\ncontrol = \"go\"\narg = \"press\"\ncases = [ { when = \"power & mode == C\", set = { power = true } }, { set = {} } ]\n",
    );
    assert_eq!(e.len(), 1, "{e:?}");
    // `mode == C` starts at byte 27 of the line: `cases = [ { when = "` is 20 chars.
    assert_eq!(
        e[0],
        format!("{line}:29: `C` is not a value of `mode`; expected one of A, B")
    );
    let e = errors(
        "[[action]]\nprimitive = \"control_trigger\"\ncontrol = \"go\"\narg = \"press\"\ncases = [ { when = \"power &\", set = {} }, { set = {} } ]\n",
    );
    assert!(
        e[0].contains("expected a proposition, found end of input"),
        "{e:?}"
    );
}

#[test]
fn action_errors() {
    let e = errors(concat!(
        "[[action]]\nprimitive = \"selector\"\ncontrol = \"go\"\nset = {}\n\n",
        "[[action]]\nprimitive = \"control_trigger\"\ncontrol = \"nope\"\nset = {}\n\n",
        "[[action]]\nprimitive = \"selector\"\ncontrol = \"mode_sel\"\ncases = [ { when = \"power\", set = { mode = \"$arg\" } } ]\n\n",
        "[[action]]\nprimitive = \"control_trigger\"\ncontrol = \"go\"\narg = \"press\"\nset = { temp = 150 }\n\n",
        "[[action]]\nprimitive = \"teleport\"\nset = {}\n\n",
    ));
    assert_eq!(e.len(), 5, "{e:?}");
    assert!(
        e.iter()
            .any(|m| m.contains("`selector` cannot act on button `go`")),
        "{e:?}"
    );
    assert!(
        e.iter().any(|m| m.contains("unknown control `nope`")),
        "{e:?}"
    );
    assert!(
        e.iter()
            .any(|m| m.contains("the last case must have no `when`")),
        "{e:?}"
    );
    assert!(
        e.iter()
            .any(|m| m.contains("`temp`: 150 C is outside the range [0, 100]")),
        "{e:?}"
    );
    assert!(
        e.iter().any(|m| m.contains("unknown primitive `teleport`")),
        "{e:?}"
    );
}

#[test]
fn duplicate_action_semantics() {
    let e = errors(concat!(
        "[[action]]\nprimitive = \"control_trigger\"\ncontrol = \"go\"\narg = \"press\"\nset = {}\n\n",
        "[[action]]\nprimitive = \"control_trigger\"\ncontrol = \"go\"\narg = \"press\"\nset = { power = true }\n",
    ));
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].contains("duplicate action"), "{e:?}");
}

#[test]
fn rule_errors() {
    let e = errors(
        "[[rule]]\nid = \"R\"\nformula = \"G power\"\nclauses = [\"C-9\"]\nexplain = \"x\"\n\n[[rule]]\nid = \"R\"\nformula = \"F power\"\nclauses = [\"C-1\"]\nexplain = \"y\"\n",
    );
    assert_eq!(e.len(), 2, "{e:?}");
    assert!(e[0].contains("unknown clause id `C-9`"), "{e:?}");
    assert!(e[1].contains("duplicate rule id `R`"), "{e:?}");
}

#[test]
fn snapshot_errors() {
    let e =
        errors("[snapshot.s]\nbits = { power = true, powr = false }\nstates = { mode = \"C\" }\n");
    assert_eq!(e.len(), 2, "{e:?}");
    assert!(
        e.iter()
            .any(|m| m.contains("bits.powr: unknown variable `powr`")),
        "{e:?}"
    );
    assert!(
        e.iter()
            .any(|m| m.contains("states.mode: `C` is not a value of `mode`")),
        "{e:?}"
    );
}

#[test]
fn observe_and_initial() {
    let e = errors(
        "[[variable]]\nname = \"checked\"\ntype = \"bool\"\nrole = \"memory\"\nobserve = \"none\"\n",
    );
    assert!(e[0].contains("needs an `initial` value"), "{e:?}");
    let e = errors(
        "[[variable]]\nname = \"checked\"\ntype = \"bool\"\nrole = \"memory\"\nobserve = \"none\"\ninitial = 3\n",
    );
    assert!(e[0].contains("expected true or false"), "{e:?}");
}

#[test]
fn all_errors_of_a_file_come_together() {
    let e = errors(concat!(
        "[[variable]]\nname = \"x\"\ntype = \"float\"\nrole = \"state\"\n\n",
        "[[control]]\nid = \"lamp\"\nkind = \"indicator\"\nshows = \"nothing\"\n\n",
        "[[atom]]\nname = \"bad\"\ndef = \"power & & mode == A\"\n\n",
        "[[task]]\nid = \"t\"\nphrases = [\"do\"]\ngoal = \"temp <= 50 F\"\n",
    ));
    assert_eq!(e.len(), 4, "{e:?}");
    assert!(e[0].contains("unknown type `float`"), "{e:?}");
    assert!(e[1].contains("unknown variable `nothing`"), "{e:?}");
    assert!(e[2].contains("expected a proposition, found `&`"), "{e:?}");
    assert!(e[3].contains("`temp` is in C, not F"), "{e:?}");
    // Diagnostics are in file order.
    let lines: Vec<usize> = e
        .iter()
        .map(|m| m.split(':').next().unwrap().parse().unwrap())
        .collect();
    assert!(lines.windows(2).all(|w| w[0] <= w[1]), "{lines:?}");
}
