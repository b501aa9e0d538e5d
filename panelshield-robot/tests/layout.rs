//! The `[layout]` section: reading, validation against the model, located
//! diagnostics (every finding of a file together).

use panelshield_ir::{ControlKind, Panel};
use panelshield_robot::{Geometry, KnobGeometry, Layout};

const MINI: &str = include_str!("fixtures/mini.toml");

fn panel(text: &str) -> Panel {
    Panel::from_toml("mini.toml", text).unwrap_or_else(|e| panic!("{e}"))
}

/// Replace `from` (which must occur exactly once) by `to`.
fn edit(from: &str, to: &str) -> String {
    assert_eq!(MINI.matches(from).count(), 1, "`{from}` must occur once");
    MINI.replacen(from, to, 1)
}

/// The 1-based line of the first occurrence of `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in the text"));
    text[..at].matches('\n').count() + 1
}

fn errors(text: &str) -> Vec<(usize, String)> {
    let p = panel(text);
    match Layout::from_panel(&p) {
        Ok(_) => panic!("the layout should not validate"),
        Err(d) => d.0.iter().map(|x| (x.line, x.to_string())).collect(),
    }
}

#[test]
fn the_fixture_layout_validates() {
    let p = panel(MINI);
    let l = Layout::from_panel(&p).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(l.panel_name(), "mini");
    assert_eq!(l.controls().len(), 8);
    // A control without any action needs no entry.
    assert!(l.control_by_name("spare_lamp").is_none());
    let sel = l.control_by_name("direction_selector").unwrap();
    assert_eq!(sel.kind(), ControlKind::Selector);
    match sel.geometry() {
        Geometry::Selector { angles, source } => {
            let want = [-45.0f64, 0.0, 45.0].map(f64::to_radians);
            assert_eq!(angles.len(), 3);
            for (a, b) in angles.iter().zip(want) {
                assert!((a - b).abs() < 1e-15);
            }
            assert_eq!(source.name(), "direction");
        }
        g => panic!("{g:?}"),
    }
    // The toggle's position is read from the boolean its mode switches set.
    match l.control_by_name("power_switch").unwrap().geometry() {
        Geometry::Toggle {
            source: Some(s),
            travel,
            ..
        } => {
            assert_eq!(s.name(), "power");
            assert_eq!(*travel, 0.02);
        }
        g => panic!("{g:?}"),
    }
    match l.control_by_name("speed_knob").unwrap().geometry() {
        Geometry::Knob(KnobGeometry::Absolute { name, min, max, .. }) => {
            assert_eq!((name.as_str(), *min, *max), ("speed", 0.0, 60.0));
        }
        g => panic!("{g:?}"),
    }
    match l.control_by_name("run_lamp").unwrap().geometry() {
        Geometry::View { offset } => assert_eq!(offset.z, 0.12),
        g => panic!("{g:?}"),
    }
    assert!((l.home()[0] - 53f64.to_radians()).abs() < 1e-15);
    assert_eq!(l.top(), 0.035);
}

#[test]
fn bad_angle_list_is_located() {
    // An array instead of a table of position = angle.
    let t = edit(
        "angles = { FWD = -45, OFF = 0, REV = 45 }",
        "angles = [-45, 0, 45]",
    );
    let e = errors(&t);
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(e[0].0, line_of(&t, "angles = [-45"));
    assert!(e[0].1.contains("direction_selector"), "{}", e[0].1);
    assert!(e[0].1.contains("mini.toml:"), "{}", e[0].1);

    // A missing position, an unknown one and an angle out of range: all
    // three reported.
    let t = edit(
        "angles = { FWD = -45, OFF = 0, REV = 45 }",
        "angles = { FWD = -45, OFF = 0, BACK = 45 }",
    );
    let e = errors(&t);
    assert_eq!(e.len(), 2, "{e:?}");
    let line = line_of(&t, "BACK = 45");
    assert!(e.iter().all(|(l, _)| *l == line), "{e:?}");
    assert!(
        e.iter()
            .any(|(_, m)| m.contains("`BACK` is not a position of selector `direction_selector`")),
        "{e:?}"
    );
    assert!(
        e.iter().any(|(_, m)| m.contains("lacks position(s) REV")),
        "{e:?}"
    );

    let t = edit("REV = 45 }", "REV = 200 }");
    let e = errors(&t);
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(
        e[0].1.contains("angles.REV") && e[0].1.contains("[-180, 180]"),
        "{e:?}"
    );

    let t = edit("OFF = 0, REV = 45", "OFF = 0, REV = 0.5");
    let e = errors(&t);
    assert!(e[0].1.contains("less than 1° apart"), "{e:?}");
}

#[test]
fn unknown_and_missing_controls_are_located() {
    // A typo: the entry is unknown, and the real control then lacks one.
    let t = edit("start_button = { at", "strat_button = { at");
    let e = errors(&t);
    assert_eq!(e.len(), 2, "{e:?}");
    let unknown = e
        .iter()
        .find(|(_, m)| m.contains("unknown control `strat_button`"))
        .expect("unknown");
    assert_eq!(unknown.0, line_of(&t, "strat_button = "));
    assert!(
        unknown.1.contains("start_button"),
        "lists the panel's controls: {}",
        unknown.1
    );
    let missing = e
        .iter()
        .find(|(_, m)| m.contains("has no entry for `start_button`"))
        .expect("missing");
    assert_eq!(missing.0, line_of(&t, "[layout.controls]"));

    // Several missing controls in one finding.
    let t = edit("run_lamp = { at = [0.08, 0.18, 0.010] }\n", "");
    let t = t.replacen(
        "trim_knob = { at = [0.23, 0.02, 0.020], turn = -30 }\n",
        "",
        1,
    );
    let e = errors(&t);
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(
        e[0].1.contains("`trim_knob`") && e[0].1.contains("`run_lamp`"),
        "{e:?}"
    );
}

#[test]
fn kinds_units_and_ranges_are_checked() {
    let cases: &[(&str, &str, &str)] = &[
        // Key for another kind.
        (
            "start_button = { at = [0.03, 0.02, 0.015], press = 0.005 }",
            "start_button = { at = [0.03, 0.02, 0.015], press = 0.005, travel = 0.01 }",
            "`travel` applies to toggles; `start_button` is a button",
        ),
        // Missing required key.
        (
            "start_button = { at = [0.03, 0.02, 0.015], press = 0.005 }",
            "start_button = { at = [0.03, 0.02, 0.015] }",
            "button `start_button` needs `press`",
        ),
        // Centimetres instead of metres.
        (
            "start_button = { at = [0.03, 0.02, 0.015]",
            "start_button = { at = [3, 2, 1.5]",
            "more than 2 m from the panel origin",
        ),
        (
            "press = 0.005, hold = true",
            "press = 5, hold = true",
            "`jog_button.press` (press depth, m) = 5",
        ),
        // Wrong arity.
        (
            "run_lamp = { at = [0.08, 0.18, 0.010] }",
            "run_lamp = { at = [0.08, 0.18] }",
            "`run_lamp.at` (x, y, z in the panel frame, m) needs 3 numbers",
        ),
        // Not a unit vector; pointing into the panel.
        (
            "run_lamp = { at = [0.08, 0.18, 0.010] }",
            "run_lamp = { at = [0.08, 0.18, 0.010], normal = [0, 0, 2] }",
            "must be a unit vector",
        ),
        (
            "run_lamp = { at = [0.08, 0.18, 0.010] }",
            "run_lamp = { at = [0.08, 0.18, 0.010], normal = [0, 0, -1] }",
            "must point out of the panel",
        ),
        // Unknown key (serde's message, located).
        (
            "run_lamp = { at = [0.08, 0.18, 0.010] }",
            "run_lamp = { at = [0.08, 0.18, 0.010], veiw = [0, 0, 0.1] }",
            "unknown field `veiw`",
        ),
        // Toggle throw not a unit vector.
        (
            "throw = [0.0, 1.0]",
            "throw = [0.0, 0.5]",
            "`power_switch.throw` must be a unit vector",
        ),
        // Knob styles.
        (
            "per_unit = -4.5, zero = 135",
            "per_unit = -4.5, zero = 135, turn = 10",
            "either `per_unit`",
        ),
        (
            "per_unit = -4.5, zero = 135",
            "per_unit = -9, zero = 135",
            "must stay within ±360°",
        ),
        (
            "turn = -30 }",
            "per_unit = 2 }",
            "`trim`, a reading variable, which does not tell where the knob stands",
        ),
        // Overlapping controls.
        (
            "jog_button = { at = [0.13, 0.02, 0.015]",
            "jog_button = { at = [0.035, 0.02, 0.015]",
            "controls must be at least 0.01 m apart",
        ),
        // Section-level keys.
        (
            "view_distance = 0.12",
            "view_distance = 0.12\nspeed = 3",
            "unknown key `layout.speed`",
        ),
        (
            "tcp = [0.0, 0.0, 0.10, 0.0, 0.0, 0.0]",
            "tcp = [0.01, 0.0, 0.10, 0.0, 0.0, 0.0]",
            "must lie on the flange axis",
        ),
        (
            "home = [53.0, -57.0, 120.0, 116.0, -143.0, 0.0]",
            "home = [53.0, -57.0, 190.0, 116.0, -143.0, 0.0]",
            "`layout.home` joint 3 = 190° is outside its limits",
        ),
        (
            "panel = [-0.40, -0.40, 0.15,",
            "panel = [-40, -40, 15,",
            "more than 2 m from the robot base",
        ),
    ];
    for (from, to, want) in cases {
        let t = edit(from, to);
        let e = errors(&t);
        assert!(
            e.iter().any(|(_, m)| m.contains(want)),
            "editing `{from}` → `{to}`: expected a finding containing `{want}`, got {e:?}"
        );
        // Every finding is located on a line of the edited entry or the
        // section headers.
        let line = line_of(&t, to.lines().last().unwrap_or(to));
        let headers = [line_of(&t, "[layout]"), line_of(&t, "[layout.controls]")];
        assert!(
            e.iter()
                .all(|(l, _)| *l == line || headers.contains(l) || (*l).abs_diff(line) <= 1),
            "`{to}`: {e:?} (entry at line {line})"
        );
    }
}

#[test]
fn a_missing_section_or_key_is_reported() {
    let start = MINI.find("[layout]").unwrap();
    let end = MINI.find("[[action]]").unwrap();
    let without = format!("{}{}", &MINI[..start], &MINI[end..]);
    let e = errors(&without);
    assert_eq!(e.len(), 1);
    assert!(e[0].1.contains("no `[layout]` section"), "{e:?}");

    let t = edit("home = [53.0, -57.0, 120.0, 116.0, -143.0, 0.0]\n", "");
    let e = errors(&t);
    assert_eq!(e.len(), 1, "{e:?}");
    assert!(e[0].1.contains("lacks `home`"), "{e:?}");
    assert_eq!(e[0].0, line_of(&t, "[layout]"));
}

#[test]
fn a_selector_whose_position_the_model_does_not_tell_is_rejected() {
    // The selector's actions set nothing: its position cannot be read.
    let t = MINI.replace(
        "control = \"direction_selector\"\nset = { direction = \"$arg\" }",
        "control = \"direction_selector\"\nset = {}",
    );
    let e = errors(&t);
    assert!(
        e.iter().any(|(_, m)| m
            .contains("cannot tell the current position of selector `direction_selector`")),
        "{e:?}"
    );
}
