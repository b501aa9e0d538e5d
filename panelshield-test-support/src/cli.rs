//! Running a command-line binary as a user would: arguments, optional
//! standard input, an optional working directory; the whole output
//! captured.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// What the child gets on standard input.
#[derive(Clone, Copy, Debug)]
pub enum Stdin<'a> {
    /// Nothing: standard input is closed at once.
    Closed,
    /// This text, which the child must read: a write that fails (the child
    /// exited without reading) fails the test.
    Text(&'a str),
    /// This text, offered: the child may exit without reading it (a
    /// command that rejects its arguments first), so a closed pipe is not
    /// an error.
    Offered(&'a str),
}

/// Run `bin` with `args` (in `dir` when given) and wait for it.
///
/// # Panics
///
/// When the binary cannot be started, or the child's standard input cannot
/// be written for any reason other than [`Stdin::Offered`]'s closed pipe.
pub fn run(bin: &str, dir: Option<&Path>, args: &[&str], stdin: Stdin<'_>) -> Output {
    let mut cmd = Command::new(bin);
    if let Some(d) = dir {
        cmd.current_dir(d);
    }
    let mut child = cmd
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("spawn {bin}: {e}"));
    let mut input = child.stdin.take().expect("a piped standard input");
    match stdin {
        Stdin::Closed => {}
        Stdin::Text(s) => input
            .write_all(s.as_bytes())
            .unwrap_or_else(|e| panic!("write the standard input of {bin}: {e}")),
        Stdin::Offered(s) => {
            if let Err(e) = input.write_all(s.as_bytes()) {
                assert_eq!(
                    e.kind(),
                    std::io::ErrorKind::BrokenPipe,
                    "write the standard input of {bin}: {e}"
                );
            }
        }
    }
    drop(input);
    child
        .wait_with_output()
        .unwrap_or_else(|e| panic!("wait for {bin}: {e}"))
}
