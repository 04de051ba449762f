//! Records the git commit tilth is built from (`TILTH_GIT_COMMIT`, for the provenance in each
//! run's summary.json), when the build happens in a git work tree with `git` on the PATH. A
//! `TILTH_GIT_COMMIT` set in the build's environment is kept as it is.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let o = Command::new("git").args(args).output().ok()?;
    let s = String::from_utf8_lossy(&o.stdout).trim().to_string();
    (o.status.success() && !s.is_empty()).then_some(s)
}

fn main() {
    println!("cargo:rerun-if-env-changed=TILTH_GIT_COMMIT");
    if std::env::var_os("TILTH_GIT_COMMIT").is_some() {
        return;
    }
    let Some(commit) = git(&["rev-parse", "HEAD"]) else {
        return;
    };
    println!("cargo:rustc-env=TILTH_GIT_COMMIT={commit}");
    // Rebuild when HEAD moves: HEAD itself, the branch it names, the packed refs.
    let mut watched = vec!["HEAD".to_string(), "packed-refs".to_string()];
    if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
        watched.push(r);
    }
    for w in watched {
        // (a missing file would count as changed at every build)
        if let Some(p) =
            git(&["rev-parse", "--git-path", &w]).filter(|p| std::path::Path::new(p).exists())
        {
            println!("cargo:rerun-if-changed={p}");
        }
    }
}
