//! Provenance records: what produced an output folder (biodyn version and commit,
//! pipeline and its hash, input hashes, parameters, wall time per stage).

use std::path::Path;

use sha2::{Digest, Sha256};

use super::error::Stage;

/// SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in d.iter() {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

/// SHA-256 and size of a file.
pub fn file_hash(path: &Path) -> std::io::Result<(String, u64)> {
    let bytes = std::fs::read(path)?;
    Ok((sha256_hex(&bytes), bytes.len() as u64))
}

/// The git commit biodyn was built from, when the build could tell.
pub fn git_commit() -> Option<&'static str> {
    option_env!("BIODYN_GIT_COMMIT").filter(|s| !s.is_empty())
}

/// Wall time per stage of one trial.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StageTimes(pub Vec<(Stage, f64)>);

impl StageTimes {
    /// Add `seconds` to `stage`.
    pub fn add(&mut self, stage: Stage, seconds: f64) {
        match self.0.iter_mut().find(|(s, _)| *s == stage) {
            Some((_, t)) => *t += seconds,
            None => self.0.push((stage, seconds)),
        }
    }

    /// Time `f` as `stage`.
    pub fn time<T>(&mut self, stage: Stage, f: impl FnOnce() -> T) -> T {
        let t0 = std::time::Instant::now();
        let r = f();
        self.add(stage, t0.elapsed().as_secs_f64());
        r
    }

    /// As a JSON object `{stage: seconds}`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::Value::Object(
            self.0
                .iter()
                .map(|(s, t)| (s.name().to_string(), serde_json::json!(t)))
                .collect(),
        )
    }
}
