//! The format versions of the files a run writes and reads back: `result.json`
//! ([`RESULT`]) and the checkpoint ([`CHECKPOINT`]). Each file says its format; this build
//! reads every format from 1 to the one it writes, and refuses a newer one, saying which it
//! reads.
//!
//! `result.json` format 1 is the file of the release before formats (no `format` field,
//! `study.objectives = "itae-effort"`); format 2 adds the field and writes the objectives
//! as a list of names. The checkpoint said its format from the start; format 2 writes the
//! objectives as a list.

/// A file format: what the file is, and the newest format this build reads (and writes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FileFormat {
    /// What the file is called in messages (`result.json`).
    pub what: &'static str,
    /// The format this build writes, and the newest it reads.
    pub current: u32,
}

/// `result.json`. Format 3 added the constraint violation of every evaluation and point,
/// `feasible`, and the tool, joint-error, peak-torque and chatter measures (a file of
/// format 1 or 2 reads them as not measured).
pub const RESULT: FileFormat = FileFormat {
    what: "result.json",
    current: 3,
};

/// The checkpoint (`checkpoint/run.json` and `checkpoint/state.json`). Format 3 added the
/// constraint violations (an earlier checkpoint's points are feasible).
pub const CHECKPOINT: FileFormat = FileFormat {
    what: "the checkpoint",
    current: 3,
};

impl FileFormat {
    /// `found` if this build reads it (1 to [`Self::current`]), or why not, in words.
    pub fn check(&self, found: u32) -> Result<u32, String> {
        if (1..=self.current).contains(&found) {
            return Ok(found);
        }
        Err(format!(
            "{} has format {found}, and this build of cosim ({}) reads formats 1 to {}{}",
            self.what,
            env!("CARGO_PKG_VERSION"),
            self.current,
            if found > self.current {
                ": it was written by a newer cosim; read it with that version"
            } else {
                ""
            }
        ))
    }

    /// The format of a file read as JSON: its `format` field, 1 if it has none (the
    /// release before formats), checked by [`Self::check`].
    pub fn of_json(&self, file: &serde_json::Value) -> Result<u32, String> {
        match file.get("format") {
            None => Ok(1),
            Some(v) => match v.as_u64().and_then(|n| u32::try_from(n).ok()) {
                Some(n) => self.check(n),
                None => Err(format!(
                    "{}: `format` is {v}, not a format number; this build reads formats 1 to {}",
                    self.what, self.current
                )),
            },
        }
    }
}

/// serde's `default` of a `result.json` without a `format` field: format 1.
pub(crate) fn first() -> u32 {
    1
}

/// serde's `deserialize_with` of `result.json`'s `format`: a format this build reads.
pub(crate) fn result_format<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let found = <u32 as serde::Deserialize>::deserialize(d)?;
    RESULT.check(found).map_err(serde::de::Error::custom)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn formats_from_one_to_the_current_read_newer_ones_are_refused_in_words() {
        assert_eq!(RESULT.check(1), Ok(1));
        assert_eq!(RESULT.check(RESULT.current), Ok(RESULT.current));
        let err = RESULT.check(RESULT.current + 1).unwrap_err();
        let (newer, current) = (RESULT.current + 1, RESULT.current);
        assert!(
            err.contains(&format!("result.json has format {newer}")),
            "{err}"
        );
        assert!(
            err.contains(&format!("reads formats 1 to {current}")),
            "{err}"
        );
        assert!(err.contains("newer cosim"), "{err}");
        assert_eq!(RESULT.of_json(&serde_json::json!({"best": {}})), Ok(1));
        assert_eq!(RESULT.of_json(&serde_json::json!({"format": 2})), Ok(2));
        assert!(RESULT.of_json(&serde_json::json!({"format": "x"})).is_err());
        assert!(CHECKPOINT.check(0).is_err());
    }
}
