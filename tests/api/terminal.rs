//! `spp simulate` on a terminal shows a progress bar (u, the increment and
//! an ETA), and keeps its line per increment when stderr is a pipe. The
//! terminal is a pseudo-terminal from util-linux `script`.

use std::process::Command;

const ARGS: &str = "simulate --mesh-size 1 --u-max 0.5";

#[test]
fn simulate_draws_a_bar_on_a_terminal_and_lines_in_a_pipe() {
    let spp = env!("CARGO_BIN_EXE_spp");
    let tty = Command::new("script")
        .args(["-qec", &format!("{spp} {ARGS}"), "/dev/null"])
        .output()
        .expect("util-linux script");
    assert!(tty.status.success(), "{tty:?}");
    let shown = String::from_utf8_lossy(&tty.stdout);
    assert!(shown.contains("ETA"), "{shown}");
    assert!(shown.contains("500/500 um"), "{shown}");
    assert!(shown.contains("inc 4 u 0.5000 mm"), "{shown}");
    assert!(shown.contains("peak shear force"), "{shown}");
    assert!(!shown.contains("inc    1  u"), "{shown}");

    let piped = Command::new(spp).args(ARGS.split(' ')).output().unwrap();
    assert!(piped.status.success());
    let log = String::from_utf8_lossy(&piped.stderr);
    assert!(log.contains("inc    1  u  0.1000 mm"), "{log}");
    assert!(log.contains("inc    4  u  0.5000 mm"), "{log}");
    assert!(!log.contains("ETA"), "{log}");
}
