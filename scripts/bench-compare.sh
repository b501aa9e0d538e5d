#!/usr/bin/env bash
# Side-by-side criterion figures: an older commit and the working tree, the
# same benches with the same settings, back to back in one run on this
# machine, and the ratio of their medians.
#
# usage: scripts/bench-compare.sh OLD_REV BENCH=REGEX [BENCH=REGEX ...]
#   BENCH is a [[bench]] target of the root package (ltl, shield, fsm,
#   robot, bench), REGEX criterion's filter.
#   e.g. scripts/bench-compare.sh 7e7c40c \
#          'ltl=ltl/(rule_base_50_rules_x_50_states|one_rule_step_warm)$' \
#          'shield=shield/(verify|check_run)_50_steps_vfd$'
#
# The old commit is checked out in a temporary worktree and built in its
# own target directory (PANELSHIELD_COMPARE_DIR, default
# target/bench-compare, kept between runs so a second comparison against
# the same commit does not rebuild it). For each BENCH=REGEX the old
# binary runs first, then the new one. Prints one Markdown table row per
# benchmark: old median, new median, new / old; writes the same table to
# $PANELSHIELD_COMPARE_DIR/compare.md with the machine and both revisions.
set -euo pipefail

if [ $# -lt 2 ]; then
    sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
fi
old_rev=$1
shift
root=$(git rev-parse --show-toplevel)
old_sha=$(git -C "$root" rev-parse --verify "$old_rev^{commit}")
new_desc="$(git -C "$root" rev-parse --short HEAD)$(git -C "$root" diff --quiet HEAD -- || echo '+changes')"
dir=${PANELSHIELD_COMPARE_DIR:-$root/target/bench-compare}
mkdir -p "$dir"
tree="$dir/old-$old_sha"
if [ ! -d "$tree" ]; then
    git -C "$root" worktree add --detach "$tree" "$old_sha" >/dev/null
fi
new_target=${CARGO_TARGET_DIR:-$root/target}
# Baselines named for this run, so the table holds only what it measured.
run_id=$(date +%Y%m%d%H%M%S)

run() { # DIR TARGET_DIR BENCH REGEX BASELINE
    (cd "$1" && CARGO_TARGET_DIR="$2" cargo bench --quiet --bench "$3" -- "$4" \
        --save-baseline "$5" --noplot >&2)
}

for spec in "$@"; do
    bench=${spec%%=*}
    regex=${spec#*=}
    echo "== $bench: $regex (old $old_rev)" >&2
    run "$tree" "$dir/target" "$bench" "$regex" "old-$run_id"
    echo "== $bench: $regex (new $new_desc)" >&2
    run "$root" "$new_target" "$bench" "$regex" "new-$run_id"
done

python3 - "$dir/target/criterion" "$new_target/criterion" "$old_rev" "$new_desc" "$dir/compare.md" "$run_id" <<'PY'
import json, pathlib, platform, subprocess, sys
old_dir, new_dir, old_rev, new_desc, out, run_id = sys.argv[1:]

def medians(d, baseline):
    found = {}
    for b in pathlib.Path(d).rglob(f"{baseline}/benchmark.json"):
        full = json.loads(b.read_text())["full_id"]
        est = json.loads((b.parent / "estimates.json").read_text())
        found[full] = est["median"]["point_estimate"]
    return found

def fmt(ns):
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"

old, new = medians(old_dir, f"old-{run_id}"), medians(new_dir, f"new-{run_id}")
cpu = "unknown CPU"
try:
    for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            cpu = line.split(":", 1)[1].strip()
            break
except OSError:
    pass
cores = subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip()
lines = [
    f"Criterion medians, {old_rev} against {new_desc}, run back to back on "
    f"{platform.node()} ({cpu}, {cores} cores):",
    "",
    f"| bench | {old_rev} | {new_desc} | new / old |",
    "|---|---:|---:|---:|",
]
for k in sorted(set(old) & set(new)):
    lines.append(f"| `{k}` | {fmt(old[k])} | {fmt(new[k])} | {new[k] / old[k]:.2f} |")
for k in sorted(set(old) ^ set(new)):
    lines.append(f"| `{k}` | {fmt(old[k]) if k in old else '—'} | {fmt(new[k]) if k in new else '—'} | |")
text = "\n".join(lines) + "\n"
pathlib.Path(out).write_text(text)
print(text, end="")
PY
