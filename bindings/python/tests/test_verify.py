"""Shield.verify: the case study is rejected with Ω; input forms; the CLI
gives the same JSON; threads."""

import json
import threading

import pytest

import panelshield as ps
from conftest import fifty_step_plan, run_cli

OMEGA_KEYS = {"tag", "idx", "rule", "cause", "support", "edit", "step", "also"}


def test_case_study_is_rejected_with_omega(shield, case_plan):
    r = shield.verify(case_plan, "cold_start")
    assert not r.safe
    assert r.steps == 7
    assert [v.index for v in r.violations] == sorted(v.index for v in r.violations)
    e = r.earliest
    assert e is not None and e.to_dict() == r.violations[0].to_dict()
    # Powering up with the selector still at REV violates the power-on rule at step 1.
    assert (e.index, e.tag, e.rule) == (1, "ltl", "R-POWER-ON-DIR-OFF")
    assert e.cause["kind"] == "ltl_prefix"
    assert "direction == OFF" in e.cause["sentence"]
    assert e.clauses and {"id", "source", "text"} <= set(e.clauses[0])
    assert e.subformula is not None and e.subformula_span is not None
    # The REV → FWD reversal without OFF is found by both checkers at step 5.
    at5 = {(v.tag, v.rule) for v in r.violations if v.index == 5}
    assert ("ltl", "R-DIR-OFF") in at5 and ("fsm", "V-DIR-REV-FWD") in at5


def test_omega_fields(shield, case_plan):
    o = shield.verify(case_plan, "cold_start").counterexample
    assert set(o) == OMEGA_KEYS
    assert (o["tag"], o["idx"], o["rule"]) == ("ltl", 1, "R-POWER-ON-DIR-OFF")
    assert set(o["cause"]) == {"kind", "sentence", "fields"}
    assert o["support"] and all(set(c) == {"id", "source", "text"} for c in o["support"])
    ed = o["edit"]
    assert {"edit", "size", "effect", "text", "candidates_checked"} <= set(ed)
    assert ed["effect"] == "fixes" and ed["size"] == 1
    assert ed["edit"] == {
        "op": "insert",
        "at": 1,  # Ω's one convention: 1-based step numbers (insert before step 1)
        "steps": [{"primitive": "selector", "control": "direction_selector", "position": "OFF"}],
    }
    assert o["step"] == case_plan[0]
    assert o["also"] == ["fsm:G-POWER-ON-DIR-OFF"]


def test_applying_the_edit_moves_the_violation_later(shield, case_plan):
    r = shield.verify(case_plan, "cold_start")
    fixed = ps.Plan(case_plan).apply_edit(r.counterexample["edit"]["edit"])
    assert len(fixed) == 8
    r2 = shield.verify(fixed, "cold_start")
    assert r2.safe or r2.earliest.index > r.earliest.index


def test_safe_fifty_step_plan(shield):
    r = shield.verify(fifty_step_plan(), "ready_local")
    assert r.safe and r.steps == 50
    assert r.violations == [] and r.earliest is None and r.counterexample is None
    assert "safe=True" in repr(r)


def test_plan_and_snapshot_forms_agree(vfd, shield, case_plan):
    want = shield.verify(case_plan, "cold_start").to_dict()
    forms = [
        case_plan,
        tuple(case_plan),
        {"steps": case_plan},
        json.dumps({"steps": case_plan}),
        ps.Plan(case_plan),
        ps.Plan.from_json(json.dumps({"steps": case_plan})),
    ]
    for f in forms:
        assert shield.verify(f, "cold_start").to_dict() == want
    snap_dict = vfd.snapshots["cold_start"]
    for s in (snap_dict, ps.Snapshot(snap_dict), vfd.snapshot("cold_start"),
              ps.Snapshot.from_json(json.dumps(snap_dict))):
        got = shield.verify(case_plan, s).to_dict()
        assert got["state"] is None
        got["state"] = "cold_start"
        assert got == want


def test_to_json_round_trips(shield, case_plan):
    r = shield.verify(case_plan, "cold_start")
    assert json.loads(r.to_json()) == r.to_dict()
    assert json.loads(r.to_json(indent=2)) == r.to_dict()
    assert r.to_dict()["violations"][0] == r.violations[0].to_dict()


def test_ambiguous_snapshot_is_never_safe(shield):
    r = shield.verify([{"primitive": "wait", "seconds": 1.0}], "ambiguous_direction")
    assert not r.safe
    assert r.earliest.tag == "init" and r.earliest.index == 0
    assert r.ambiguous and r.ambiguous[0]["variable"] == "direction"


@pytest.mark.parametrize(
    "plan,state",
    [("case", "cold_start"), ("fifty", "ready_local"), ("case", "running_fwd")],
)
def test_same_json_as_the_cli(cli, tmp_path, shield, case_plan, plan, state):
    steps = case_plan if plan == "case" else fifty_step_plan()
    f = tmp_path / "plan.json"
    f.write_text(json.dumps({"steps": steps}))
    code, out, err = run_cli(cli, "verify", "--panel", "vfd", "--plan", str(f), "--state", state)
    r = shield.verify(steps, state)
    assert code == (0 if r.safe else 1), err
    assert r.to_dict() == out


def test_trace_agrees_with_the_report(vfd, shield, case_plan):
    """The labeled run, checked rule by rule with ltl.check, finds exactly
    the report's LTL violations at the same indices."""
    for plan, state in ((case_plan, "cold_start"), (fifty_step_plan(), "ready_local")):
        trace = shield.trace(plan, state)
        assert len(trace) == len(plan) + 1
        r = shield.verify(plan, state)
        ltl = {(v.rule, v.index) for v in r.violations if v.tag == "ltl"}
        got = set()
        for rule in vfd.rules:
            res = ps.ltl.check(rule["formula"], trace, allow_extra_atoms=True)
            if not res.satisfied:
                got.add((rule["id"], res.earliest_violation))
        assert got == ltl


def test_threads_verify_in_parallel_with_the_same_results(shield, case_plan):
    want = shield.verify(case_plan, "cold_start").to_dict()
    safe = shield.verify(fifty_step_plan(), "ready_local").to_dict()
    errors = []

    def work():
        try:
            for _ in range(5):
                assert shield.verify(case_plan, "cold_start").to_dict() == want
                assert shield.verify(fifty_step_plan(), "ready_local").to_dict() == safe
        except Exception as e:  # reported below
            errors.append(e)

    ts = [threading.Thread(target=work) for _ in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert errors == []


def test_reach_stage_on_a_panel_with_layout():
    hcu = ps.Panel.builtin("hcu")
    assert ps.Shield(hcu).checks_reach
    assert not ps.Shield(hcu, reach=None).checks_reach
    assert "reach='ur3e'" in repr(ps.Shield(hcu, reach="ur3e"))


def test_verify_releases_the_gil(vfd):
    """A Python thread keeps running while one long verification (1000
    steps with the reach stage) is inside Rust: with the GIL held it could
    not run at all during the call."""
    import time

    sh = ps.Shield(vfd)
    plan, snap = ps.Plan(fifty_step_plan() * 20), vfd.snapshot("ready_local")
    stamps, stop = [], threading.Event()

    def spin():
        while not stop.is_set():
            stamps.append(time.perf_counter())

    t = threading.Thread(target=spin)
    t.start()
    time.sleep(0.01)
    t0 = time.perf_counter()
    r = sh.verify(plan, snap)
    t1 = time.perf_counter()
    stop.set()
    t.join()
    assert r.safe and r.steps == 1000
    lo, hi = t0 + 0.25 * (t1 - t0), t1 - 0.25 * (t1 - t0)
    assert any(lo < s < hi for s in stamps), (t1 - t0, len(stamps))
