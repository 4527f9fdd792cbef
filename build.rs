//! Build script of the `spp` crate: exposes the short git commit of the
//! source tree as `SPP_GIT_COMMIT` (written into every result file), or
//! `unknown` outside a git checkout or without git. Never fails.

use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    let text = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (out.status.success() && !text.is_empty()).then_some(text)
}

fn main() {
    // sqlx embeds migrations/ at compile time.
    println!("cargo:rerun-if-changed=migrations");
    let commit = git(&["rev-parse", "--short", "HEAD"]).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=SPP_GIT_COMMIT={commit}");
    if commit == "unknown" {
        return;
    }
    // Rerun when HEAD moves: HEAD itself (checkout; in a worktree `.git` is
    // a file, so ask git where HEAD lives), the branch ref (commit), and
    // packed-refs (gc). Only paths that exist, or cargo reruns every build.
    let mut watched = vec![git(&["rev-parse", "--git-path", "HEAD"])];
    if let Some(branch) = git(&["symbolic-ref", "-q", "HEAD"]) {
        watched.push(git(&["rev-parse", "--git-path", &branch]));
    }
    watched.push(git(&["rev-parse", "--git-path", "packed-refs"]));
    for path in watched.into_iter().flatten() {
        if Path::new(&path).exists() {
            println!("cargo:rerun-if-changed={path}");
        }
    }
}
