"""Verifying the 50-step VFD plan from Python, next to a pure-Python LTLf
check of the same 23 rules on the same trace, in one run.

    python bindings/python/bench/bench_verify.py [--rounds N]

* ``panelshield``: ``Shield(vfd, reach=None).verify(steps, "ready_local")``
  with the plan as a fresh list of step dicts every call — the conversion
  from dicts, Abs, the simulated run, the labeling, the 23 LTL rules and
  the safety automaton.
* the same with a ``Plan`` and ``Snapshot`` built once (no conversion);
* ``pure Python (linear)``: ``ltlf_pure.holds_dp`` on the labeled run,
  every subformula once per position.
* ``pure Python (flloat-style)``: ``ltlf_pure.holds_recursive``, the
  ``truth(trace, i)`` recursion flloat's formulas use, no memoisation.

The pure-Python checks get the labeled trace for free (from
``Shield.trace``, outside the timed region): they do not simulate the plan,
label states, or run the automaton, and the formulas are parsed once
beforehand. Prints a Markdown table of medians and the ratios.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import ltlf_pure  # noqa: E402
import panelshield as ps  # noqa: E402
from plans import fifty_step_plan  # noqa: E402


def interleaved(cases, rounds: int):
    """For each (fn, calls): the median over `rounds` of the mean time of one
    call (seconds). The cases are timed in turn within every round, so a
    change of machine load affects them alike."""
    samples = [[] for _ in cases]
    for _ in range(rounds):
        for k, (fn, calls) in enumerate(cases):
            t0 = time.perf_counter()
            for _ in range(calls):
                fn()
            samples[k].append((time.perf_counter() - t0) / calls)
    return [statistics.median(s) for s in samples]


def fmt(t: float) -> str:
    if t < 1e-3:
        return f"{t * 1e6:.1f} µs"
    return f"{t * 1e3:.2f} ms"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15)
    args = ap.parse_args()

    vfd = ps.Panel.builtin("vfd")
    shield = ps.Shield(vfd, reach=None)
    steps = fifty_step_plan()
    assert len(steps) == 50

    report = shield.verify(steps, "ready_local")
    assert report.safe, report.to_json(indent=2)
    trace = shield.trace(steps, "ready_local")
    rules = [(r["id"], ltlf_pure.parse(r["formula"])) for r in vfd.rules]
    for rid, f in rules:
        assert ltlf_pure.holds_dp(f, trace) is True, rid
        assert ltlf_pure.holds_recursive(f, trace) is True, rid

    fresh = [copy.deepcopy(steps) for _ in range(64)]
    k = [0]

    def rust():
        k[0] = (k[0] + 1) % len(fresh)
        return shield.verify(fresh[k[0]], "ready_local").safe

    plan_obj = ps.Plan(steps)
    snap = vfd.snapshot("ready_local")

    def rust_prebuilt():
        return shield.verify(plan_obj, snap).safe

    def dp():
        return all(ltlf_pure.holds_dp(f, trace) for _, f in rules)

    def rec():
        return all(ltlf_pure.holds_recursive(f, trace) for _, f in rules)

    t_rust, t_pre, t_dp, t_rec = interleaved(
        [(rust, 500), (rust_prebuilt, 500), (dp, 10), (rec, 1)], args.rounds
    )

    print(f"50-step VFD plan, 23 LTL rules, {len(trace)} states; Python {sys.version.split()[0]}; "
          f"medians of {args.rounds} interleaved rounds")
    print()
    print("| check | median per plan | vs panelshield |")
    print("|---|---|---|")
    print(f"| panelshield from Python (dict conversion, run, 23 rules, automaton) | {fmt(t_rust)} | 1× |")
    print(f"| panelshield from Python, plan and snapshot objects built once | {fmt(t_pre)} | {t_pre / t_rust:.2f}× |")
    print(f"| pure Python LTLf, linear-time evaluation (rules only) | {fmt(t_dp)} | {t_dp / t_rust:.0f}× slower |")
    print(f"| pure Python LTLf, flloat-style recursion (rules only) | {fmt(t_rec)} | {t_rec / t_rust:.0f}× slower |")


if __name__ == "__main__":
    main()
