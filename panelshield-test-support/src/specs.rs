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
