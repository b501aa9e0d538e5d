"""repair: the case study repaired by the symbolic planner and by a Python
planner; the request a Python planner gets; planner errors in the audit
record."""

import json

import pytest

import panelshield as ps
from conftest import CASE_STUDY_GOAL, CASE_STUDY_INSTRUCTION, run_cli


def test_case_study_rejected_then_repaired_symbolically(vfd, case_plan):
    out = ps.repair(vfd, instruction=CASE_STUDY_INSTRUCTION, snapshot="cold_start", plan=case_plan)
    assert out.safe and out.verdict == "safe" and out.reason is None
    first = out.iterations[0]
    assert first["report"]["safe"] is False
    assert first["counterexample"]["rule"] == "R-POWER-ON-DIR-OFF"
    assert out.iterations[-1]["report"]["safe"] is True
    assert out.iterations[-1]["goal_reached"] is True
    # The final plan is safe for a freshly compiled shield too.
    assert ps.Shield(vfd).verify(out.plan, "cold_start").safe
    assert out.planner == "symbolic"
    assert json.loads(out.to_json()) == out.to_dict()


def test_same_outcome_as_the_cli(cli, tmp_path, vfd, case_plan):
    f = tmp_path / "plan.json"
    f.write_text(json.dumps({"steps": case_plan}))
    code, cli_out, err = run_cli(
        cli, "repair", "--panel", "vfd", "--instruction", CASE_STUDY_INSTRUCTION,
        "--state", "cold_start", "--plan", str(f),
    )
    assert code == 0, err
    out = ps.repair(vfd, instruction=CASE_STUDY_INSTRUCTION, snapshot="cold_start", plan=case_plan).to_dict()
    for d in (out, cli_out):
        for it in d["iterations"]:
            it.pop("planning_time")
            it.pop("verification_time")
    assert out == cli_out


class OmegaPlanner:
    """A Python planner: the flawed case-study plan first, then Ω's edit
    applied to the previous plan. Records every request."""

    def __init__(self, first):
        self.first = first
        self.requests = []

    def __call__(self, req):
        self.requests.append(req)
        if req.previous is None:
            return self.first
        return req.previous.apply_edit(req.feedback_json["edit"]["edit"])


def test_python_planner_drives_repair_to_a_safe_plan(vfd, case_plan):
    planner = OmegaPlanner(case_plan)
    out = ps.repair(vfd, instruction=CASE_STUDY_INSTRUCTION, snapshot="cold_start", planner=planner)
    assert out.safe, out.to_json(indent=2)
    assert out.planner.startswith("python:")
    assert len(out.iterations) == len(planner.requests) >= 2
    assert ps.Shield(vfd).verify(out.plan, "cold_start").safe

    first, second = planner.requests[0], planner.requests[1]
    assert first.iteration == 0 and second.iteration == 1
    assert first.instruction == CASE_STUDY_INSTRUCTION
    assert first.goal == CASE_STUDY_GOAL
    assert first.snapshot == vfd.snapshots["cold_start"]
    assert first.evidence and {"id", "source", "text", "score"} <= set(first.evidence[0])
    assert first.previous is None and first.feedback is None and first.feedback_json is None
    assert first.panel.name == "vfd"
    assert second.previous.steps == case_plan
    assert second.feedback_kind == "counterexample"
    assert "R-POWER-ON-DIR-OFF" in second.feedback
    assert second.feedback_json["rule"] == "R-POWER-ON-DIR-OFF"
    assert second.feedback_json["edit"]["effect"] == "fixes"
    d = second.to_dict()
    assert d["previous"]["steps"] == case_plan and d["panel"] == "vfd"


def test_planner_exception_is_an_audited_planner_error(vfd, case_plan):
    calls = []

    def planner(req):
        calls.append(req.iteration)
        if req.iteration == 0:
            return case_plan
        raise ValueError("boom: no idea how to fix this")

    out = ps.repair(vfd, instruction=CASE_STUDY_INSTRUCTION, snapshot="cold_start", planner=planner)
    assert not out.safe and out.verdict == "rejected"
    assert calls == [0, 1]  # the exception ends the loop
    # The planner's own failure, not "no plan" and not a malformed reply.
    assert out.reason.startswith("the planner failed: the Python planner raised ValueError")
    assert out.planner_calls == 2
    err = out.iterations[1]["error"]
    assert "ValueError: boom: no idea how to fix this" in err
    assert "test_repair.py" in err  # where it was raised
    assert "ValueError" in out.reason
    assert out.plan.steps == case_plan  # the last plan proposed, rejected


def test_malformed_replies_are_fed_back_and_the_loop_goes_on(vfd, case_plan):
    def planner(req):
        if req.iteration == 0:
            return [{"primitive": "teleport", "control": "x"}]
        if req.iteration == 1:
            assert req.feedback_kind == "parse_error"
            assert "teleport" in req.feedback
            return 42
        if req.iteration == 2:
            return [{"primitive": "selector", "control": "no_such_control", "position": "OFF"}]
        # It parsed: fed back as what it is, naming the control and what
        # the panel has.
        assert req.feedback_kind == "unknown_steps"
        assert "unknown control `no_such_control`" in req.feedback
        assert "direction_selector (selector)" in req.feedback
        assert req.feedback_json["errors"][0]["index"] == 1
        return [{"primitive": "selector", "control": "direction_selector", "position": "OFF"}] + case_plan

    out = ps.repair(vfd, instruction=CASE_STUDY_INSTRUCTION, snapshot="cold_start", planner=planner)
    errs = [it["error"] for it in out.iterations]
    assert "teleport" in errs[0] and "not a valid plan" in errs[0]
    assert "int" in errs[1]
    assert "no_such_control" in errs[2]
    assert out.safe and errs[-1] is None


def test_planner_returning_none_ends_the_loop(vfd):
    out = ps.repair(vfd, instruction=CASE_STUDY_INSTRUCTION, snapshot="cold_start", planner=lambda r: None)
    assert not out.safe and len(out.iterations) == 1
    assert "returned None" in out.reason


def test_keyboard_interrupt_in_a_planner_propagates(vfd):
    def planner(req):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        ps.repair(vfd, instruction=CASE_STUDY_INSTRUCTION, snapshot="cold_start", planner=planner)


def test_budget_spent_is_rejected(vfd, case_plan):
    out = ps.repair(vfd, goal=CASE_STUDY_GOAL, snapshot="cold_start",
                    planner=lambda r: case_plan, max_iters=3)
    assert not out.safe and len(out.iterations) == 3
    assert "3 planner call(s)" in out.reason
    assert out.planner_calls == 3 and out.applied_edits == 0


def test_verdict_feedback_gives_no_counterexample(vfd, case_plan):
    seen = []

    def planner(req):
        seen.append((req.feedback_kind, req.feedback_json))
        return case_plan

    ps.repair(vfd, goal=CASE_STUDY_GOAL, snapshot="cold_start", planner=planner,
              max_iters=2, feedback="verdict")
    assert seen[1] == ("verdict", {"safe": False})


def test_bad_repair_arguments_raise(vfd):
    with pytest.raises(ps.PanelShieldError, match="instruction or a goal"):
        ps.repair(vfd, snapshot="cold_start")
    with pytest.raises(ps.PanelShieldError, match="max_iters"):
        ps.repair(vfd, goal=CASE_STUDY_GOAL, snapshot="cold_start", max_iters=0)
    with pytest.raises(ps.PanelShieldError, match="goal"):
        ps.repair(vfd, goal="no_such_atom & (", snapshot="cold_start")
    with pytest.raises(ps.PanelShieldError, match="feedback"):
        ps.repair(vfd, goal=CASE_STUDY_GOAL, snapshot="cold_start", feedback="vibes")
    with pytest.raises(ps.PanelShieldError, match="unknown repair `vibes`"):
        ps.repair(vfd, goal=CASE_STUDY_GOAL, snapshot="cold_start", repair="vibes")
    with pytest.raises(ps.PlannerError, match="unknown planner"):
        ps.repair(vfd, goal=CASE_STUDY_GOAL, snapshot="cold_start", planner="oracle")
    with pytest.raises(ps.PlannerError, match="callable"):
        ps.repair(vfd, goal=CASE_STUDY_GOAL, snapshot="cold_start", planner=3)
    with pytest.raises(ps.SnapshotError):
        ps.repair(vfd, goal=CASE_STUDY_GOAL, snapshot="nowhere")
    with pytest.raises(ps.GoalError, match="no goal grounded"):
        # every planner needs a goal, and nothing grounds this instruction
        ps.repair(vfd, instruction="make coffee", snapshot="cold_start")


def test_every_planner_needs_a_goal(vfd):
    """Without a goal any safe plan would pass: an instruction the grounding
    stage cannot ground is a GoalError for a Python planner too, as on the
    command line; one it grounds from the panel's words runs."""
    wait = lambda req: [{"primitive": "wait", "seconds": 1}]  # noqa: E731
    for words, match in (("Replace the cooling fan.", "no goal grounded"),
                         ("Set the speed to 95 Hz.", "outside the range")):
        with pytest.raises(ps.GoalError, match=match):
            ps.repair(vfd, instruction=words, snapshot="ready_local", planner=wait)
    assert issubclass(ps.GoalError, ps.PanelShieldError)
    out = ps.repair(vfd, instruction="Run the motor backwards at 18 Hz.", snapshot="ready_local")
    assert out.safe


def test_openai_planner_without_configuration_is_a_planner_error(vfd, monkeypatch):
    for k in ("PANELSHIELD_LLM_BASE_URL", "PANELSHIELD_LLM_MODEL", "PANELSHIELD_LLM_API_KEY", "OPENAI_API_KEY"):
        monkeypatch.delenv(k, raising=False)
    with pytest.raises(ps.PlannerError):
        ps.repair(vfd, goal=CASE_STUDY_GOAL, snapshot="cold_start", planner="openai")


def test_verified_edit_repair_needs_one_planner_call(vfd, case_plan):
    """repair="edit": the loop applies Ω's shield-verified edits itself; the
    Python planner is called once, for the first plan."""
    calls = []

    def planner(req):
        calls.append(req.iteration)
        return case_plan

    out = ps.repair(vfd, instruction=CASE_STUDY_INSTRUCTION, snapshot="cold_start",
                    planner=planner, repair="edit")
    assert out.safe, out.to_json(indent=2)
    assert calls == [0]
    assert out.planner_calls == 1
    assert out.applied_edits == len(out.iterations) - 1 >= 1
    assert [it["source"] for it in out.iterations][1:] == ["verified_edit"] * out.applied_edits
    assert out.to_dict()["config"]["repair"] == "verified_edit"
    assert "planner_calls=1" in repr(out)
    assert ps.Shield(vfd).verify(out.plan, "cold_start").safe


def test_llm_repair_calls_the_planner_for_every_repair(vfd, case_plan):
    planner = OmegaPlanner(case_plan)
    out = ps.repair(vfd, instruction=CASE_STUDY_INSTRUCTION, snapshot="cold_start",
                    planner=planner, repair="llm")
    assert out.safe
    assert out.planner_calls == len(planner.requests) == len(out.iterations)
    assert out.applied_edits == 0 and out.repairs == out.planner_calls - 1


def test_edit_repair_same_outcome_as_the_cli(cli, tmp_path, vfd, case_plan):
    f = tmp_path / "plan.json"
    f.write_text(json.dumps({"steps": case_plan}))
    code, cli_out, err = run_cli(
        cli, "repair", "--panel", "vfd", "--instruction", CASE_STUDY_INSTRUCTION,
        "--state", "cold_start", "--plan", str(f), "--repair", "edit",
    )
    assert code == 0, err
    out = ps.repair(vfd, instruction=CASE_STUDY_INSTRUCTION, snapshot="cold_start",
                    plan=case_plan, repair="edit").to_dict()
    for d in (out, cli_out):
        for it in d["iterations"]:
            it.pop("planning_time")
            it.pop("verification_time")
    assert out == cli_out


COASTING = [
    {"primitive": "selector", "control": "direction_selector", "position": "OFF"},
    {"primitive": "mode_switch", "control": "main_switch", "mode": "OFF"},
]


def test_coasting_power_off_is_rejected_and_repaired(vfd, shield):
    # VFD-M-2.3: the selector to OFF brings the drive to READY, but the
    # shaft still turns; cutting the power then lets it coast.
    r = shield.verify(COASTING, "running_fwd")
    assert not r.safe
    e = r.earliest
    assert (e.index, e.tag, e.rule) == (2, "ltl", "R-POWER-OFF-STOPPED")
    assert "VFD-M-2.3" in {c["id"] for c in e.clauses}
    out = ps.repair(vfd, instruction="stop and power off", goal="!main_power",
                    snapshot="running_fwd", plan=COASTING)
    assert out.safe
    assert out.iterations[0]["counterexample"]["rule"] == "R-POWER-OFF-STOPPED"
    steps = out.plan.steps
    check = steps.index({"primitive": "safety_check", "control": "zero_speed_lamp",
                         "condition": "standstill"})
    off = steps.index(COASTING[1])
    assert any(s["primitive"] == "wait" for s in steps[:check]) and check < off
    assert ps.Shield(vfd).verify(out.plan, "running_fwd").safe


def test_ground_gives_a_template_goal_or_abstains(vfd):
    g = ps.ground(vfd, "Please turn on main power.", snapshot="cold_start")
    assert g["goal"] == "main_power & ready" and g["source"] == "template"
    assert g["task"] == "power_on" and g["plan_steps"] == 2 and g["reason"] is None
    w = ps.ground(vfd, "Stop the motor and power the drive off.", snapshot="running_fwd")
    assert w["goal"] == "!moving & at_standstill & !main_power" and w["source"] == "spec"
    assert [c["words"] for c in w["conjuncts"]] == ["Stop", "Stop", "power off"]
    a = ps.ground(vfd, "Set the speed to 95 Hz.", snapshot="ready_local")
    assert a["goal"] is None and a["source"] is None
    assert "outside the range of `speed_ref`" in a["reason"]
    assert ps.ground(vfd, "Replace the cooling fan.", snapshot="cold_start")["goal"] is None
    with pytest.raises(ps.SnapshotError):
        ps.ground(vfd, "turn on main power", snapshot="nowhere")


def test_ground_agrees_with_the_cli(vfd, cli):
    for words in ("turn on main power", "Stop the drive and hand control to REMOTE.",
                  "Set the speed to 95 Hz."):
        code, want, err = run_cli(cli, "ground", "--panel", "vfd", "--state",
                                  "ready_local", "--instruction", words)
        assert code in (0, 1), err
        for k in ("state", "state_note"):
            want.pop(k, None)
        assert ps.ground(vfd, words, snapshot="ready_local") == want
