//! Bad `[fsm]` tables give located errors: every finding of the section at
//! once, each with the line (and column) of what is wrong.

use panelshield_fsm::Automaton;
use panelshield_ir::Panel;

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");
const MARK: &str =
    "\n# ---------------------------------------------------------------- safety automaton";

/// The VFD spec without its `[fsm]` section.
fn base() -> &'static str {
    let cut = VFD.find(MARK).expect("the fsm section marker");
    &VFD[..cut]
}

/// The VFD spec's `[fsm]` section.
fn section() -> &'static str {
    &VFD[VFD.find(MARK).expect("marker")..]
}

/// Compile `text` (a whole spec) and return its diagnostics as
/// `line:col: message` (the panel itself must load).
fn errors(text: &str) -> Vec<String> {
    let panel =
        Panel::from_toml("t.toml", text).unwrap_or_else(|d| panic!("the panel must load:\n{d}"));
    match Automaton::from_panel(&panel) {
        Ok(_) => panic!("expected diagnostics"),
        Err(d) => {
            d.0.iter()
                .map(|d| format!("{}:{}: {}", d.line, d.column, d.message))
                .collect()
        }
    }
}

/// The 1-based line of the `nth` occurrence of `needle` in `text`.
fn line(text: &str, needle: &str, nth: usize) -> usize {
    let mut from = 0;
    let mut at = 0;
    for _ in 0..=nth {
        at = from
            + text[from..]
                .find(needle)
                .unwrap_or_else(|| panic!("`{needle}` not in the text"));
        from = at + needle.len();
    }
    text[..at].matches('\n').count() + 1
}

/// Assert one diagnostic starts with `line:` and contains `msg`.
fn has(errs: &[String], line: usize, msg: &str) {
    assert!(
        errs.iter()
            .any(|e| e.starts_with(&format!("{line}:")) && e.contains(msg)),
        "no diagnostic at line {line} containing {msg:?}; got:\n{}",
        errs.join("\n")
    );
}

#[test]
fn the_vfd_section_compiles() {
    let panel = Panel::from_toml("vfd.toml", VFD).unwrap();
    if let Err(d) = Automaton::from_panel(&panel) {
        panic!("{d}");
    }
    // The helpers cut where the section starts.
    assert!(section().contains("\n[fsm]\n") && !base().contains("[fsm]"));
}

#[test]
fn a_spec_without_a_section_says_so() {
    let errs = errors(base());
    assert_eq!(errs.len(), 1);
    assert!(errs[0].contains("no `[fsm]` section"), "{errs:?}");
}

#[test]
fn name_errors_are_all_reported_together_with_locations() {
    let fsm = r#"
[fsm]
initial = "e_stop"
bogus = 1

[[fsm.action]]
id = "start"
primitive = "control_trigger"
control = "start_button"
arg = "press"

[[fsm.action]]
id = "Bad-Id"
control = "nope_button"

[[fsm.action]]
id = "ghost"
primitive = "selector"
control = "start_button"

[[fsm.mode]]
variable = "e_stop"
id = "M-X"
clauses = ["VFD-M-3.1"]

[[fsm.mode]]
variable = "direction"
id = "M-DIR"
clauses = ["NO-SUCH-CLAUSE"]

[[fsm.transition]]
id = "M-DIR"
variable = "direction"
from = ["FWD", "SIDEWAYS"]
to = "OFF"
by = ["dir_off"]
clauses = []

[[fsm.forbid]]
id = "F-1"
actions = ["start"]
in = "drive_state == RUN"
clauses = ["VFD-M-3.1"]

[[fsm.guard]]
id = "G-1"
actions = ["start"]
interlock = "start_cmd"
clauses = ["VFD-S-2"]

[[fsm.guard]]
id = "G-2"
actions = ["start"]
permissive = "run_enable &"
clauses = ["VFD-S-2"]

[[fsm.transition]]
id = "T-9"
variable = "direction"
from = "OFF"
by = ["start"]
clauses = ["VFD-M-4.2"]
"#;
    let text = format!("{}{fsm}", base());
    let t = text.as_str();
    let errs = errors(t);
    has(
        &errs,
        line(t, "initial = \"e_stop\"", 0),
        "`initial` may only read the automaton's modes (direction); `e_stop` is not one",
    );
    has(&errs, line(t, "bogus", 0), "unknown key `fsm.bogus`");
    has(
        &errs,
        line(t, "id = \"Bad-Id\"", 0),
        "action class id `Bad-Id` must match [a-z_][a-z0-9_]*",
    );
    has(
        &errs,
        line(t, "nope_button", 0),
        "unknown control `nope_button`; the panel has main_switch, local_remote",
    );
    has(
        &errs,
        line(t, "id = \"ghost\"", 0) - 1,
        "action class `ghost` matches no step the panel model gives semantics to; steps here are: control_trigger(start_button, press), control_trigger(start_button, release)",
    );
    has(
        &errs,
        line(t, "variable = \"e_stop\"", 0),
        "`e_stop` is not a mode variable (its role is `interlock`)",
    );
    has(
        &errs,
        line(t, "NO-SUCH-CLAUSE", 0),
        "unknown clause id `NO-SUCH-CLAUSE`",
    );
    has(
        &errs,
        line(t, "id = \"M-DIR\"", 1),
        "duplicate entry id `M-DIR` (first used at line",
    );
    has(
        &errs,
        line(t, "SIDEWAYS", 0),
        "`SIDEWAYS` is not a value of `direction`; expected one of FWD, OFF, REV",
    );
    has(
        &errs,
        line(t, "by = [\"dir_off\"]", 0),
        "unknown action class `dir_off`; declared classes: start, Bad-Id, ghost",
    );
    has(
        &errs,
        line(t, "clauses = []", 0),
        "an entry cites at least one manual clause",
    );
    has(
        &errs,
        line(t, "in = \"drive_state == RUN\"", 0),
        "`in` may only read the automaton's modes (direction); `drive_state` is not one",
    );
    has(
        &errs,
        line(t, "interlock = \"start_cmd\"", 0),
        "`interlock` is a condition on the state the step is taken in; it may not read the step fields",
    );
    has(
        &errs,
        line(t, "id = \"T-9\"", 0) - 1,
        "in [[fsm.transition]]: missing field `to`",
    );
    // A syntax error inside a condition points at its column.
    let l = line(t, "permissive = \"run_enable &\"", 0);
    let col = "permissive = \"run_enable &".len() + 1;
    has(&errs, l, "expected a proposition, found end of input");
    assert!(
        errs.iter().any(|e| e.starts_with(&format!("{l}:{col}:"))),
        "{errs:?}"
    );
    // Every finding together, in file order.
    assert!(errs.len() >= 15, "{}", errs.join("\n"));
    let lines: Vec<usize> = errs
        .iter()
        .map(|e| e.split(':').next().unwrap().parse().unwrap())
        .collect();
    assert!(lines.windows(2).all(|w| w[0] <= w[1]), "{lines:?}");
}

#[test]
fn section_shapes_are_checked() {
    let t = format!("{}\n[fsm]\nmode = 3\n", base());
    let errs = errors(&t);
    has(
        &errs,
        line(&t, "mode = 3", 0),
        "`fsm.mode` must be an array of tables (`[[fsm.mode]]`)",
    );
    has(
        &errs,
        line(&t, "[fsm]", 0),
        "the automaton needs at least one `[[fsm.mode]]`",
    );
    let t = format!("fsm = 1\n{}", base());
    let errs = errors(&t);
    has(&errs, line(&t, "fsm = 1", 0), "`fsm` must be a table");
    let t = format!(
        "{}\n[fsm]\n[[fsm.mode]]\nvariable = \"direction\"\nid = \"M\"\nclauses = [\"VFD-M-4.2\"]\ncolour = \"red\"\n",
        base()
    );
    let errs = errors(&t);
    has(&errs, line(&t, "colour", 0), "unknown field `colour`");
}

/// The VFD section with `old` replaced by `new` (which must occur once).
fn patched(old: &str, new: &str) -> String {
    assert_eq!(VFD.matches(old).count(), 1, "`{old}` must occur once");
    VFD.replace(old, new)
}

#[test]
fn overlapping_transition_entries_are_not_deterministic() {
    let t = format!(
        "{VFD}\n[[fsm.transition]]\nid = \"T-DUP\"\nvariable = \"drive_state\"\nfrom = \"RUN\"\nto = \"READY\"\nby = [\"stop\"]\nclauses = [\"VFD-M-6.3\"]\n"
    );
    let errs = errors(&t);
    has(
        &errs,
        line(&t, "id = \"T-DUP\"", 0) + 2,
        "`drive_state` RUN → READY by `control_trigger(stop_button, press)` is already declared by `T-DRV-STOP` (line",
    );
    assert_eq!(errs.len(), 1, "{errs:?}");
}

#[test]
fn a_direct_transition_conflicts_with_a_required_intermediate() {
    let t = format!(
        "{VFD}\n[[fsm.transition]]\nid = \"T-REVERSE\"\nvariable = \"direction\"\nfrom = \"FWD\"\nto = \"REV\"\nby = [\"dir_rev\"]\nclauses = [\"VFD-M-4.2\"]\n"
    );
    let errs = errors(&t);
    has(
        &errs,
        line(&t, "id = \"V-DIR-FWD-REV\"", 0),
        "`V-DIR-FWD-REV` conflicts with transition `T-REVERSE` (line",
    );
    // A via whose legs are not declared.
    let t = format!(
        "{VFD}\n[[fsm.via]]\nid = \"V-BAD\"\nvariable = \"drive_state\"\nfrom = \"READY\"\nto = \"FAULT\"\nvia = \"JOG\"\nclauses = [\"VFD-M-7.2\"]\n"
    );
    let errs = errors(&t);
    has(
        &errs,
        line(&t, "via = \"JOG\"", 0),
        "`drive_state` has no declared transition JOG → FAULT, so the path through JOG does not exist",
    );
}

#[test]
fn a_transition_out_of_the_fault_state_must_be_the_reset() {
    let t = format!(
        "{VFD}\n[[fsm.transition]]\nid = \"T-POWER-CYCLE\"\nvariable = \"drive_state\"\nfrom = \"FAULT\"\nto = \"NOT_READY\"\nby = [\"power_off\"]\nclauses = [\"VFD-M-2.3\"]\n"
    );
    let errs = errors(&t);
    has(
        &errs,
        line(&t, "by = [\"power_off\"]", 0),
        "`T-POWER-CYCLE` lets `mode_switch(main_switch, OFF)` take mode (control_place=LOCAL, source=PANEL, direction=FWD, drive_state=FAULT) out of fault `FLT-DRIVE` (`drive_state == FAULT`), which only its reset (`reset`) may leave",
    );
}

#[test]
fn a_fault_state_without_an_exit_is_an_error() {
    // Forbid the reset in the fault state itself.
    let t = patched(
        "actions = [\"reset\"]\nunless = \"direction == OFF\"",
        "actions = [\"reset\"]\nin = \"drive_state == FAULT\"",
    );
    let errs = errors(&t);
    has(
        &errs,
        line(&t, "reset = [\"reset\"]", 0),
        "fault `FLT-DRIVE` cannot be left through its reset (`reset`) from (control_place=LOCAL, source=PANEL, direction=FWD, drive_state=FAULT)",
    );
    // …and the reset transitions out of FAULT are dead now.
    has(
        &errs,
        line(&t, "from = [\"NOT_READY\", \"FAULT\"]", 0),
        "transition `T-DRV-RESET-READY` can never be taken",
    );
}

#[test]
fn transitions_the_model_cannot_make_are_dead_entries() {
    let t = format!(
        "{VFD}\n[[fsm.transition]]\nid = \"T-START-TRIPS\"\nvariable = \"drive_state\"\nfrom = \"READY\"\nto = \"FAULT\"\nby = [\"start\"]\nclauses = [\"VFD-M-7.2\"]\n"
    );
    let errs = errors(&t);
    has(
        &errs,
        line(&t, "from = \"READY\"\nto = \"FAULT\"", 0),
        "transition `T-START-TRIPS` can never be taken: no step of the panel model changes `drive_state` READY → FAULT by `start` in a mode where the entry allows it",
    );
    assert_eq!(errs.len(), 1, "{errs:?}");
}

#[test]
fn unreachable_modes_must_be_marked_and_marks_must_be_true() {
    // Without the REMOTE mark, its eight modes are unreachable and unmarked.
    let mark = "[[fsm.unreachable]]\nid = \"U-REMOTE-RUN\"";
    let cut = VFD.find(mark).unwrap();
    let t = &VFD[..cut];
    let errs = errors(t);
    has(
        &errs,
        line(t, "initial = \"drive_state == NOT_READY\"", 0),
        "8 modes cannot be reached from the initial modes (`drive_state == NOT_READY`) and are not marked in `[[fsm.unreachable]]`: (control_place=REMOTE, source=PANEL, direction=FWD, drive_state=RUN)",
    );
    assert!(errs[0].contains("and 2 more"), "{errs:?}");
    // A mark on a reachable mode is wrong.
    let t = format!(
        "{VFD}\n[[fsm.unreachable]]\nid = \"U-WRONG\"\nstate = \"drive_state == READY & source == VFD & control_place == LOCAL & direction == OFF\"\nclauses = [\"VFD-M-2.1\"]\n"
    );
    let errs = errors(&t);
    has(
        &errs,
        line(&t, "state = \"drive_state == READY & source == VFD", 0),
        "`U-WRONG` marks modes unreachable that the initial modes reach: (control_place=LOCAL, source=VFD, direction=OFF, drive_state=READY)",
    );
    // An entry that selects nothing.
    let t = format!(
        "{VFD}\n[[fsm.forbid]]\nid = \"F-NEVER\"\nactions = [\"start\"]\nin = \"drive_state == RUN & drive_state == JOG\"\nclauses = [\"VFD-M-6.1\"]\n"
    );
    let errs = errors(&t);
    has(
        &errs,
        line(&t, "in = \"drive_state == RUN & drive_state == JOG\"", 0),
        "forbid entry `F-NEVER` never applies: its condition selects no mode",
    );
}

#[test]
fn forbid_and_guard_need_exactly_one_condition() {
    let t = format!(
        "{VFD}\n[[fsm.forbid]]\nid = \"F-BOTH\"\nactions = [\"start\"]\nin = \"direction == OFF\"\nunless = \"direction == FWD\"\nclauses = [\"VFD-M-4.1\"]\n\n[[fsm.guard]]\nid = \"G-NONE\"\nactions = [\"start\"]\nclauses = [\"VFD-S-2\"]\n"
    );
    let errs = errors(&t);
    has(
        &errs,
        line(&t, "unless = \"direction == FWD\"", 0),
        "give either `in` (forbidden in these modes) or `unless` (forbidden outside them), not both",
    );
    has(
        &errs,
        line(&t, "id = \"G-NONE\"", 0),
        "a guard needs `interlock = \"PROP\"` (forbidden while it holds) or `permissive = \"PROP\"` (required)",
    );
}

#[test]
fn duplicate_classes_and_oversized_products_are_rejected() {
    let t = format!("{VFD}\n[[fsm.action]]\nid = \"start\"\ncontrol = \"start_button\"\n");
    let errs = errors(&t);
    // Occurrence 0 is the IR action `start`, 1 the class, 2 the duplicate.
    let first = line(&t, "id = \"start\"", 1);
    let msg = format!("duplicate action class `start` (first declared at line {first})");
    has(&errs, line(&t, "id = \"start\"", 2), &msg);
    // Seven mode variables of four values: 16384 modes, above the limit.
    let mut spec = String::from(
        "[panel]\nname = \"big\"\ntitle = \"t\"\nconfidence_threshold = 0.9\n[[clause]]\nid = \"C\"\ndocument = \"d\"\nsection = \"s\"\ntext = \"t\"\n",
    );
    for i in 0..7 {
        spec.push_str(&format!("[[variable]]\nname = \"m{i}\"\ntype = \"enum\"\nvalues = [\"A\", \"B\", \"C\", \"D\"]\nrole = \"mode\"\n"));
    }
    spec.push_str("\n[fsm]\n");
    for i in 0..7 {
        spec.push_str(&format!(
            "[[fsm.mode]]\nvariable = \"m{i}\"\nid = \"M-{i}\"\nclauses = [\"C\"]\n"
        ));
    }
    let errs = errors(&spec);
    has(
        &errs,
        line(&spec, "[[fsm.mode]]", 0),
        "the mode product has 16384 states × 0 inputs; at most 4096 states",
    );
    // Entries that mention the dropped modes add no "not a mode" flood: the
    // product diagnostic is the only one about the modes.
    let mut spec = spec.replace("\n[fsm]\n", "\n[fsm]\ninitial = \"m0 == A\"\n");
    for i in 0..7 {
        spec.push_str(&format!(
            "[[fsm.transition]]\nid = \"T-{i}\"\nvariable = \"m{i}\"\nfrom = \"A\"\nto = \"B\"\nclauses = [\"C\"]\n"
        ));
    }
    let errs = errors(&spec);
    has(
        &errs,
        line(&spec, "[[fsm.mode]]", 0),
        "the mode product has 16384 states",
    );
    let flood: Vec<&String> = errs
        .iter()
        .filter(|e| e.contains("not a mode of the automaton") || e.contains("may only read"))
        .collect();
    assert!(flood.is_empty(), "{}", errs.join("\n"));
}
