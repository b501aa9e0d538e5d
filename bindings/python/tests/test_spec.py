"""Panels: loading, what they expose, and SpecError with every diagnostic
located (the same diagnostics as `panelshield spec check`)."""

import pytest

import panelshield as ps
from conftest import REPO, run_cli

VFD_TOML = (REPO / "panelshield-ir" / "panels" / "vfd.toml").read_text()


def test_builtins_load_and_expose_their_parts():
    assert set(ps.Panel.builtin_names()) == {"vfd", "pms", "hcu"}
    for name in ps.Panel.builtin_names():
        p = ps.Panel.builtin(name)
        assert p.name == name and p.rules and p.controls and p.snapshots
    vfd = ps.Panel.builtin("vfd")
    assert len(vfd.rules) == 23
    assert {"id", "formula", "clauses", "explain"} == set(vfd.rules[0])
    ds = next(c for c in vfd.controls if c["id"] == "direction_selector")
    assert ds["kind"] == "selector" and set(ds["positions"]) == {"REV", "OFF", "FWD"}
    assert "cold_start" in vfd.snapshots and "states" in vfd.snapshots["cold_start"]
    assert vfd.clauses and vfd.tasks
    assert len(vfd.source_hash) == 16
    assert repr(vfd).startswith("Panel(name='vfd'")


def test_from_file_and_from_toml_agree(tmp_path):
    f = tmp_path / "vfd.toml"
    f.write_text(VFD_TOML)
    a, b = ps.Panel.from_file(f), ps.Panel.from_toml(VFD_TOML, "x.toml")
    assert a.source_hash == b.source_hash == ps.Panel.builtin("vfd").source_hash
    assert a.rules == b.rules


def broken_spec():
    """The VFD spec with three independent errors on known lines."""
    lines = VFD_TOML.splitlines()
    # 1. a rule formula that does not parse
    i = next(k for k, l in enumerate(lines) if l.startswith("formula = ") and "check_ready -> ready" in l)
    lines[i] = 'formula = "G(check_ready -> )"'
    # 2. a rule over an atom the model does not have
    j = next(k for k, l in enumerate(lines) if l.startswith("formula = ") and "check_standstill" in l)
    lines[j] = 'formula = "G(check_standstill -> at_standstil)"'
    # 3. a control of an unknown kind
    k = next(k for k, l in enumerate(lines) if l.startswith("kind = ") and k > 0)
    lines[k] = 'kind = "levitator"'
    return "\n".join(lines) + "\n", {"parse": i + 1, "atom": j + 1, "kind": k + 1}


def test_spec_error_has_every_diagnostic_located(tmp_path):
    text, bad = broken_spec()
    f = tmp_path / "broken.toml"
    f.write_text(text)
    with pytest.raises(ps.SpecError) as ei:
        ps.Panel.from_file(f)
    e = ei.value
    assert isinstance(e, ps.PanelShieldError) and isinstance(e, ValueError)
    assert all(d.file == str(f) for d in e.diagnostics)
    # The model's errors come first (the rules are compiled once the model
    # loads): the unknown control kind, on its line.
    assert any(d.line == bad["kind"] and "levitator" in d.message for d in e.diagnostics)
    assert (e.file, e.line, e.column, e.message) == (
        e.diagnostics[0].file, e.diagnostics[0].line, e.diagnostics[0].column, e.diagnostics[0].message)
    assert str(e).splitlines()[0] == str(e.diagnostics[0])


def test_rule_errors_are_located_in_the_file(tmp_path):
    text, bad = broken_spec()
    # Keep the control valid: only the two rule errors remain.
    text = text.replace('kind = "levitator"', 'kind = "toggle"', 1)
    lines = text.splitlines()
    f = tmp_path / "rules.toml"
    f.write_text(text)
    with pytest.raises(ps.SpecError) as ei:
        ps.Panel.from_file(f)
    diags = ei.value.diagnostics
    assert len(diags) >= 2
    for d in diags:
        assert 1 <= d.line <= len(lines) and d.column >= 1
    assert {d.line for d in diags} == {bad["parse"], bad["atom"]}
    parse_err = next(d for d in diags if d.line == bad["parse"])
    # the column points into the formula, at the missing operand
    assert lines[parse_err.line - 1][parse_err.column - 1:].startswith(")")
    atom_err = next(d for d in diags if "at_standstil" in d.message)
    assert lines[atom_err.line - 1][atom_err.column - 1:].startswith("at_standstil")


def same_as_spec_check(cli, f):
    """The spec file `f` fails `spec check` (exit 1) and loading it raises
    SpecError with the same diagnostics; those diagnostics."""
    code, out, err = run_cli(cli, "spec", "check", "--panel", str(f))
    assert code == 1, err
    with pytest.raises(ps.SpecError) as ei:
        ps.Panel.from_file(f)
    got = [{"file": d.file, "line": d.line, "column": d.column, "message": d.message}
           for d in ei.value.diagnostics]
    assert got == out["diagnostics"]
    return got


def test_same_diagnostics_as_spec_check(cli, tmp_path):
    text, _ = broken_spec()
    for variant in (text, text.replace('kind = "levitator"', 'kind = "toggle"', 1)):
        f = tmp_path / "b.toml"
        f.write_text(variant)
        same_as_spec_check(cli, f)


def test_layout_and_rule_findings_same_as_spec_check(cli, tmp_path):
    """The full validation (rules, automaton, layout) is one function for
    both: a bad layout entry and a bad rule give the same two diagnostics,
    in file order, from `spec check` and from loading the panel."""
    text = (REPO / "panelshield-ir" / "panels" / "vfd.toml").read_text()
    lamp = "power_lamp = { at = [0.03, 0.18, 0.010] }"
    rule = 'formula = "G(Y(direction == FWD)'
    assert lamp in text and rule in text
    text = text.replace(lamp, lamp[:-2] + ", nosuch_key = 1 }", 1)
    text = text.replace(rule, 'formula = "G(nosuch_atom) & G(Y(direction == FWD)', 1)
    f = tmp_path / "vfd_bad.toml"
    f.write_text(text)
    got = same_as_spec_check(cli, f)
    assert len(got) == 2 and got[0]["line"] < got[1]["line"]
    assert "nosuch_key" in got[0]["message"] and "nosuch_atom" in got[1]["message"]


def test_an_unknown_clause_id_hides_no_formula_error(cli, tmp_path):
    """One pass: a rule citing a clause that does not exist, and a later
    rule whose formula does not parse, are both reported, by `spec check`
    and by loading the panel alike."""
    text = (REPO / "panelshield-ir" / "panels" / "vfd.toml").read_text()
    cite = 'clauses = ["VFD-M-4.2"]'
    later = 'formula = "G((start_cmd | jog_cmd) -> Y(direction != OFF))"'
    assert cite in text and later in text and text.index(cite) < text.index(later)
    text = text.replace(cite, 'clauses = ["VFD-X-9"]', 1)
    text = text.replace(later, 'formula = "G((start_cmd | jog_cmd) -> Y(direction !!= OFF))"', 1)
    f = tmp_path / "vfd_two.toml"
    f.write_text(text)
    got = same_as_spec_check(cli, f)
    assert len(got) == 2, got
    assert "VFD-X-9" in got[0]["message"] and "R-DIR-BEFORE-START" in got[1]["message"]


def test_loading_errors():
    with pytest.raises(FileNotFoundError):
        ps.Panel.from_file("/no/such/panel.toml")
    with pytest.raises(ps.PanelShieldError, match="vfd, pms, hcu"):
        ps.Panel.builtin("toaster")
    with pytest.raises(ps.SpecError) as ei:
        ps.Panel.from_toml("this is = = not toml")
    assert ei.value.file == "<string>" and ei.value.line == 1
    with pytest.raises(ps.SpecError):
        ps.Panel.from_toml("")
