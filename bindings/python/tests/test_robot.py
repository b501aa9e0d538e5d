"""robot.fk / robot.ik: round trips, the CLI's numbers, typed errors."""

import math
import random

import pytest

import panelshield as ps
from conftest import run_cli

LIMIT = 2 * math.pi


def close_angles(a, b, tol=1e-6):
    return all(abs(math.remainder(x - y, 2 * math.pi)) < tol for x, y in zip(a, b))


@pytest.mark.parametrize("model", ["ur3", "ur3e"])
def test_fk_ik_round_trip(model):
    rng = random.Random(3)
    for _ in range(300):
        q = [rng.uniform(-math.pi, math.pi) for _ in range(6)]
        q[4] = rng.choice([-1, 1]) * rng.uniform(0.2, 2.9)  # away from the wrist singularity
        pose = ps.robot.fk(model, q)
        res = ps.robot.ik(model, pose, seed=q)
        assert res.reachable and len(res) >= 1
        assert close_angles(res.selected, q), (q, res.selected)
        for sol, (dp, dr) in zip(res.solutions, res.errors):
            back = ps.robot.fk(model, sol)
            assert max(abs(a - b) for a, b in zip(back["position"], pose["position"])) < 1e-6
            assert dp < 1e-6 and dr < 1e-6


def test_pose_forms_and_fields():
    q = [0.1, -1.2, 1.0, -0.5, 1.4, 0.3]
    pose = ps.robot.fk("ur3", q)
    assert set(pose) == {"position", "rotation_vector", "matrix"}
    assert len(pose["matrix"]) == 4 and pose["matrix"][3] == [0.0, 0.0, 0.0, 1.0]
    vec = pose["position"] + pose["rotation_vector"]
    a, b = ps.robot.ik("ur3", pose, seed=q), ps.robot.ik("ur3", vec, seed=tuple(q))
    assert a.solutions == b.solutions
    assert len(a.singularities) == len(a.solutions)
    assert set(a.singularities[0]) == {"shoulder", "elbow", "wrist"}


def test_same_numbers_as_the_cli(cli):
    q = [0.1, -1.2, 1.0, -0.5, 1.4, 0.3]
    code, out, err = run_cli(cli, "robot", "fk", "--model", "ur3", "--joints", ",".join(map(str, q)))
    assert code == 0, err
    assert ps.robot.fk("ur3", q) == out
    pose = out["position"] + out["rotation_vector"]
    code, out, err = run_cli(cli, "robot", "ik", "--model", "ur3",
                             "--pose", ",".join(repr(x) for x in pose),
                             "--seed", ",".join(map(str, q)))
    assert code == 0, err
    res = ps.robot.ik("ur3", pose, seed=q)
    assert [list(s) for s in res.solutions] == out["solutions"]
    assert res.out_of_limits == out["out_of_limits"]


def test_out_of_range_numbers_are_refused_as_by_the_cli(cli):
    """One rule for both (the robot crate's check_six): a number beyond its
    range is refused by the CLI (exit 2) and raises RobotError in Python,
    with the same words, never a NaN pose."""
    cases = [
        ("fk", "--joints", [1e308] * 6, lambda v: ps.robot.fk("ur3", v)),
        ("fk", "--joints", [0, 0, 1001, 0, 0, 0], lambda v: ps.robot.fk("ur3", v)),
        ("ik", "--pose", [101, 0, 0.3, 0, 3.14, 0], lambda v: ps.robot.ik("ur3", v)),
        ("fk", "--tcp", [0, 0, 1e9, 0, 0, 0],
         lambda v: ps.robot.fk("ur3", [0.0] * 6, tcp=v)),
    ]
    for cmd, option, v, call in cases:
        args = ["robot", cmd, "--model", "ur3", option, ",".join(repr(float(x)) for x in v)]
        if cmd == "fk" and option == "--tcp":
            args += ["--joints", "0,0,0,0,0,0"]
        if cmd == "ik":
            args += ["--seed", "0,0,0,0,0,0"]
        code, _, err = run_cli(cli, *args)
        assert code == 2, (args, err)
        assert "out of range" in err, err
        with pytest.raises(ps.RobotError, match="out of range"):
            call(v)


def test_unreachable_is_a_result_not_an_error():
    res = ps.robot.ik("ur3", [2.0, 0.0, 0.3, 0.0, 3.14, 0.0])
    assert not res.reachable and res.solutions == [] and res.selected is None
    assert "reach" in res.unreachable or "elbow" in res.unreachable


def test_bad_kinematics_input_raises_robot_error():
    good = [0.0] * 6
    for args in [
        ("ur5", good),
        ("ur3", good[:5]),
        ("ur3", good + [0.0]),
        ("ur3", [float("nan")] + good[1:]),
        ("ur3", [float("inf")] + good[1:]),
        ("ur3", ["a"] + good[1:]),
        ("ur3", [True] + good[1:]),
        ("ur3", "000000"),
        ("ur3", 7),
    ]:
        with pytest.raises(ps.RobotError):
            ps.robot.fk(*args)
    with pytest.raises(ps.RobotError):
        ps.robot.ik("ur3", good, seed=[float("nan")] * 6)
    with pytest.raises(ps.RobotError):
        ps.robot.ik("ur3", {"position": [0, 0]})
    with pytest.raises(ps.RobotError):
        ps.robot.ik("ur3", {"position": [0, 0, 0], "rotation_vector": [0, 0, float("nan")]})
    with pytest.raises(ps.RobotError):
        ps.robot.fk("ur3", good, tcp=[0, 0, 0.1])
