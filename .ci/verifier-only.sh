#!/usr/bin/env bash
# A fresh Cargo project depending on `panelshield` with
# `default-features = false`: it must build and run the shield, and its
# dependency tree must hold none of the CLI's, the benchmark's, the HTTP
# client's or the kinematics' packages. Prints the package count.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir/src"
cat > "$dir/Cargo.toml" <<TOML
[package]
name = "verifier-only"
version = "0.0.0"
edition = "2024"
publish = false

[dependencies]
panelshield = { path = "$root", default-features = false }
TOML
cat > "$dir/src/main.rs" <<'RS'
use panelshield::prelude::*;

fn main() {
    let panel = Panel::builtin("vfd").expect("built-in panel");
    let snapshot = panel.snapshot("running_fwd").expect("snapshot").clone();
    let mut shield = Shield::new(panel).expect("rules compile");
    let coasting = Plan::new(vec![
        Step::selector("direction_selector", "OFF"),
        Step::mode_switch("main_switch", "OFF"),
    ]);
    let checked = shield.check(&coasting, &snapshot).expect("checks");
    assert!(!checked.is_safe(), "a coasting power-off must be rejected");
    println!("verifier-only: the coasting power-off is rejected");
}
RS
# Share the checkout's lock file so the versions are the tested ones.
cp "$root/Cargo.lock" "$dir/Cargo.lock"
(cd "$dir" && CARGO_TARGET_DIR="$root/target" cargo run -q)
tree="$(cd "$dir" && cargo tree -e normal --prefix none | sed 's/ (\*)//' | sort -u)"
count="$(printf '%s\n' "$tree" | grep -c .)"
for bad in clap ureq rustls ring nalgebra urdf-rs schemars panelshield-bench panelshield-robot panelshield-runtime; do
  if printf '%s\n' "$tree" | grep -q "^$bad v"; then
    echo "verifier-only build pulls in $bad" >&2
    exit 1
  fi
done
echo "verifier-only: $count packages (the facade with default-features = false)"
