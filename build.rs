//! Records the git commit biodyn is built from (for provenance records), when the
//! source is a git checkout with git available; otherwise leaves it unset.

fn main() {
    println!("cargo:rerun-if-changed=.git/HEAD");
    println!("cargo:rerun-if-changed=.git/refs/heads");
    if let Ok(out) = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        && out.status.success()
    {
        let commit = String::from_utf8_lossy(&out.stdout).trim().to_string();
        println!("cargo:rustc-env=BIODYN_GIT_COMMIT={commit}");
    }
}
