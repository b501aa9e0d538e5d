"""ltl.check and ltl.Monitor: the same verdicts as the Rust CLI and as an
independent pure-Python evaluator; typed errors."""

import json
import random

import pytest

import ltlf_pure
import panelshield as ps
from conftest import run_cli

CASES = [
    ("G (start -> O ready)", [[], ["ready"], ["start"]]),
    ("G (start -> O ready)", [[], [], ["start"]]),
    ("G (start -> O ready)", [{"start": False, "ready": None}, {"start": True, "ready": False}]),
    ("F done", [[], []]),
    ("F done", [[], ["done"]]),
    ("a U b", [["a"], ["a"], ["b"]]),
    ("a U b", [["a"], [], ["b"]]),
    ("G (req -> F[1,2] ack)", [["req"], [], [], ["ack"]]),
    ("G (req -> F[1,2] ack)", [["req"], [], ["ack"]]),
    ("G (Y (dir == FWD) -> dir != REV)", [["dir == FWD", "dir != REV"], ["dir != REV"]]),
    ("G (Y (dir == FWD) -> dir != REV)", [["dir == FWD", "dir != REV"], ["dir == FWD"]]),
    ("G (start -> Y (!stop S check))", [["check"], [], ["start"]]),
    ("G (start -> Y (!stop S check))", [["check"], ["stop"], ["start"]]),
    ("G (e -> WX (!s W r))", [["e"], [], ["s"], ["r"]]),
    ("G (speed <= 50 Hz)", [["speed <= 50 Hz"], []]),
    ("X a | last", [[]]),
    ("G (p | !p)", [{"p": None}]),
]


@pytest.mark.parametrize("formula,trace", CASES)
def test_same_as_the_cli(cli, tmp_path, formula, trace):
    f = tmp_path / "trace.json"
    f.write_text(json.dumps(trace))
    code, out, err = run_cli(cli, "ltl", "check", "--formula", formula, "--trace", str(f))
    r = ps.ltl.check(formula, trace)
    assert code == (0 if r.satisfied else 1), err
    got = r.to_dict()
    del got["span"], got["steps"]
    assert got == out


def test_result_fields():
    r = ps.ltl.check("G (start -> O ready)", [[], [], ["start"]])
    assert (r.verdict, r.earliest_violation, r.kind) == ("violated", 2, "prefix")
    assert r.subformula == "O ready"
    assert "G (start -> O ready)"[r.span[0]:r.span[1]] == "O ready"
    assert "`start` held at step 2" in r.cause
    ok = ps.ltl.check("F a", [["a"]])
    assert ok.satisfied and ok.earliest_violation is None and ok.cause is None
    assert ps.ltl.check("G (p | !p)", [{"p": None}]).verdict == "unknown"
    assert ps.ltl.check("F done", [[], []]).kind == "end"


ATOMS = ["a", "b", "c"]


def random_formula(rng, depth):
    if depth == 0 or rng.random() < 0.25:
        return rng.choice(ATOMS + ["true", "last"])
    op = rng.choice(["!", "X", "WX", "F", "G", "Y", "Z", "O", "H", "&", "|", "->", "U", "R", "W", "S", "F[1,2]", "G[0,1]"])
    if op in ("&", "|", "->", "U", "R", "W", "S"):
        return f"({random_formula(rng, depth - 1)} {op} {random_formula(rng, depth - 1)})"
    return f"{op} ({random_formula(rng, depth - 1)})"


def random_trace(rng, n):
    return [{a: rng.choice([True, False, False, None]) for a in ATOMS} for _ in range(n)]


def test_agrees_with_a_pure_python_evaluator():
    """Verdicts equal the Kleene value at step 0 of two independent
    pure-Python evaluators (flloat-style recursion and linear DP)."""
    rng = random.Random(14)
    name = {True: "satisfied", False: "violated", None: "unknown"}
    for _ in range(400):
        f = random_formula(rng, 3)
        t = random_trace(rng, rng.randint(1, 6))
        want = ltlf_pure.holds_recursive(f, t)
        assert ltlf_pure.holds_dp(f, t) == want, f
        assert ps.ltl.check(f, t, allow_extra_atoms=True).verdict == name[want], (f, t)


def test_monitor_matches_check_step_by_step():
    rng = random.Random(7)
    for _ in range(200):
        f = random_formula(rng, 3)
        t = random_trace(rng, rng.randint(1, 6))
        m = ps.ltl.Monitor(f, allow_extra_atoms=True)
        assert m.steps == 0 and m.verdict is None
        for k, step in enumerate(t):
            v = m.step(step)
            assert v in ("violated_for_good", "satisfied_for_good", "presumably_true", "presumably_false")
            assert m.verdict == v and m.steps == k + 1
        fin, whole = m.finish(), ps.ltl.check(f, t, allow_extra_atoms=True)
        assert (fin.verdict, fin.earliest_violation, fin.kind) == (
            whole.verdict, whole.earliest_violation, whole.kind)
        m.reset()
        assert m.steps == 0


def test_monitor_online_use():
    m = ps.ltl.Monitor("G (start -> O ready)")
    assert set(m.atoms) == {"start", "ready"}
    assert m.step([]) == "presumably_true"
    assert m.step(["ready"]) == "satisfied_for_good"  # O ready holds from now on
    assert m.step({"start": True, "ready": False}) == "satisfied_for_good"
    m.reset()
    assert m.step(["start"]) == "violated_for_good"
    assert m.finish().earliest_violation == 0
    with pytest.raises(ps.TraceError):
        ps.ltl.Monitor("F a").finish()


def test_formula_errors_carry_the_span():
    with pytest.raises(ps.LtlError) as ei:
        ps.ltl.check("G (a -> )", [[]])
    e = ei.value
    assert e.formula == "G (a -> )" and e.span == (8, 9) and e.column == 9
    assert "^" in str(e) and isinstance(e, ValueError)
    with pytest.raises(ps.LtlError):
        ps.ltl.Monitor("a U U b")
    with pytest.raises(ps.LtlError):
        ps.ltl.check("((((" * 100, [[]])


def test_trace_errors():
    with pytest.raises(ps.TraceError, match="no atom `typo`"):
        ps.ltl.check("F a", [["typo"]])
    assert ps.ltl.check("F a", [["typo", "a"]], allow_extra_atoms=True).satisfied
    with pytest.raises(ps.TraceError, match="no value for atom"):
        ps.ltl.check("a & b", [{"a": True}])
    with pytest.raises(ps.TraceError, match="True, False or None"):
        ps.ltl.check("F a", [{"a": 1}])
    with pytest.raises(ps.TraceError, match="empty"):
        ps.ltl.check("F a", [])
    with pytest.raises(ps.TraceError):
        ps.ltl.check("F a", "a")
    with pytest.raises(ps.TraceError):
        ps.ltl.check("F a", [3])
    with pytest.raises(ps.TraceError):
        ps.ltl.Monitor("F a").step([1])


def test_names_map_by_the_cli_rule(cli, tmp_path):
    """One rule for names in a trace, the CLI's and the package's: a name
    the formula does not use is an error naming it unless the caller opts
    in (`allow_extra_atoms` / `--allow-extra-atoms`), in list and dict
    steps and for the monitor; an atom given twice is an error."""
    for trace in ([["a"], ["typo"]], [{"a": False}, {"a": True, "typo": None}]):
        with pytest.raises(ps.TraceError, match=r"trace step 1: the formula has no atom `typo` \(its atoms: `a`\)") as ei:
            ps.ltl.check("F a", trace)
        assert "allow_extra_atoms=True" in str(ei.value)
        m = ps.ltl.Monitor("F a")
        m.step(trace[0])
        with pytest.raises(ps.TraceError, match="no atom `typo`"):
            m.step(trace[1])
        assert ps.ltl.Monitor("F a", allow_extra_atoms=True).step(trace[1]) in (
            "satisfied_for_good", "presumably_false")
        f = tmp_path / "trace.json"
        f.write_text(json.dumps(trace))
        code, out, err = run_cli(cli, "ltl", "check", "--formula", "F a", "--trace", str(f))
        assert code == 2 and "no atom `typo`" in out["error"]["message"], (out, err)
        code, out, err = run_cli(cli, "ltl", "check", "--formula", "F a", "--trace", str(f),
                                 "--allow-extra-atoms")
        res = ps.ltl.check("F a", trace, allow_extra_atoms=True)
        assert code == (0 if res.satisfied else 1), err
        want = res.to_dict()
        del want["span"], want["steps"]
        assert out == want
    with pytest.raises(ps.TraceError, match=r"atom `speed <= 50` is given twice \(as `speed<=50` and `speed <= 50`\)"):
        ps.ltl.check("G (speed <= 50)", [{"speed<=50": False, "speed <= 50": True}])
    with pytest.raises(ps.TraceError, match="given twice"):
        ps.ltl.check("F p", [["p", "p"]], allow_extra_atoms=True)
