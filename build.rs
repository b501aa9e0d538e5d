//! Records the source revision for `panelshield --version`: the git commit
//! at HEAD of the checkout being built (uncommitted changes are not
//! tracked), or `source revision unknown` outside a git checkout (a
//! published package).

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let o = Command::new("git").args(args).output().ok()?;
    o.status
        .success()
        .then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

fn main() {
    let rev = match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(c) if !c.is_empty() => format!("git {c}"),
        _ => "source revision unknown".to_string(),
    };
    println!("cargo:rustc-env=PANELSHIELD_GIT_REV={rev}");
    // A new commit moves the branch ref (a checkout moves HEAD).
    if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
        println!("cargo:rerun-if-changed={dir}/HEAD");
        if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
            println!("cargo:rerun-if-changed={dir}/{r}");
        }
    }
    println!("cargo:rerun-if-changed=build.rs");
}
