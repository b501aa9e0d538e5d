#!/usr/bin/env python3
"""The declared MSRV must be true of the locked dependency graph.

Reads `cargo metadata` of the Cargo workspace in the current directory
(the lock file as it is: `--locked`) and fails when the workspace's
members declare different `rust-version`s, or when a package the lock
resolves to declares a higher `rust-version` than the members (a build
with the declared toolchain would then fail). Prints every offender.

Usage: .ci/msrv.py [DIR ...]   (each DIR is a workspace root; default .)
"""

import json
import subprocess
import sys


def version(text):
    parts = [int(p) for p in text.split(".")]
    return tuple(parts + [0] * (3 - len(parts)))


def check(root):
    meta = json.loads(
        subprocess.run(
            ["cargo", "metadata", "--format-version", "1", "--locked"],
            cwd=root,
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    )
    members = set(meta["workspace_members"])
    packages = {p["id"]: p for p in meta["packages"]}
    declared = {packages[m]["rust_version"] for m in members}
    if len(declared) != 1 or None in declared:
        print(f"{root}: members declare rust-version {sorted(map(str, declared))}; want one")
        return False
    msrv = declared.pop()
    resolved = {n["id"] for n in meta["resolve"]["nodes"]}
    bad = sorted(
        (p["name"], p["version"], p["rust_version"])
        for i, p in packages.items()
        if i in resolved
        and i not in members
        and p["rust_version"]
        and version(p["rust_version"]) > version(msrv)
    )
    for name, ver, rv in bad:
        print(f"{root}: {name} {ver} needs Rust {rv}, above the declared MSRV {msrv}")
    if not bad:
        print(f"{root}: MSRV {msrv} covers all {len(resolved)} locked packages")
    return not bad


roots = sys.argv[1:] or ["."]
ok = all([check(r) for r in roots])
sys.exit(0 if ok else 1)
