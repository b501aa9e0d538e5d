//! Generated panel specs for tests of scale.

/// A spec of `n` buttons (`n >= 6`), each lighting its own lamp `v{i}`
/// (no button turns one off), a rule that the first six lamps come on
/// eventually, and one snapshot `off` with every lamp off: every prefix
/// of a search has `n` successors, so its frontier grows as fast as a
/// spec that size allows.
pub fn buttons(n: usize) -> String {
    let mut s = String::from(
        "[panel]\nname = \"buttons\"\ntitle = \"Buttons\"\nconfidence_threshold = 0.9\n\
         default_snapshot = \"off\"\n\n[[clause]]\nid = \"B-1\"\ndocument = \"manual\"\n\
         section = \"1\"\ntext = \"The first six lamps come on at some point.\"\n",
    );
    for i in 0..n {
        s += &format!(
            "\n[[variable]]\nname = \"v{i}\"\ntype = \"bool\"\nrole = \"lamp\"\n\n\
             [[control]]\nid = \"b{i}\"\nkind = \"button\"\n\n[[action]]\n\
             primitive = \"control_trigger\"\ncontrol = \"b{i}\"\narg = \"press\"\n\
             set = {{ v{i} = true }}\n"
        );
    }
    let off: Vec<String> = (0..n).map(|i| format!("v{i} = false")).collect();
    s += &format!(
        "\n[[action]]\nprimitive = \"wait\"\nset = {{}}\n\n[[rule]]\nid = \"R-1\"\n\
         formula = \"F v0 & F v1 & F v2 & F v3 & F v4 & F v5\"\nclauses = [\"B-1\"]\n\
         explain = \"the first six lamps come on\"\n\n[snapshot.off]\nbits = {{ {} }}\n",
        off.join(", ")
    );
    s
}

/// A small panel without `[fsm]`: a lamp `lit` that the button
/// `on_button` lights only when `power` holds (no action gives power), a
/// rule `G(lit -> power)`, a task `light` ("light the lamp", goal `lit`),
/// and one snapshot `on` (the default) with `power` as given; `extra` is
/// appended.
pub fn lamp(power: bool, extra: &str) -> String {
    format!(
        r#"[panel]
name = "lamp"
title = "A lamp"
confidence_threshold = 0.9
default_snapshot = "on"

[[clause]]
id = "L-1"
document = "lamp manual"
section = "1"
text = "Switch the lamp on only when power is present."

[[variable]]
name = "power"
type = "bool"
role = "permissive"

[[variable]]
name = "lit"
type = "bool"
role = "lamp"

[[control]]
id = "on_button"
kind = "button"

[[action]]
primitive = "control_trigger"
control = "on_button"
arg = "press"
cases = [ {{ when = "power", set = {{ lit = true }} }}, {{ set = {{}} }} ]

[[action]]
primitive = "wait"
set = {{}}

[[rule]]
id = "R-1"
formula = "G(lit -> power)"
clauses = ["L-1"]
explain = "the lamp is lit only with power"

[[task]]
id = "light"
phrases = ["light the lamp"]
goal = "lit"

[snapshot.on]
bits = {{ power = {power}, lit = false }}
{extra}"#
    )
}
