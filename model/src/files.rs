//! Reading a text file that came from elsewhere (a model, a config, a result, a FIS file, a
//! parameter file) without trusting it: a regular file of at most a stated size, checked
//! on the open file before anything is read, and read no further than that size even if it
//! grows meanwhile. `/dev/zero`, a FIFO or a huge file is refused in words, not read
//! without end.

use std::io::Read;
use std::path::Path;

/// The most a text file of settings may hold: a config, a model (TOML or URDF), a FIS
/// file, a parameter file (16 MiB; the largest URDF of an industrial arm is ~100 kB).
pub const MAX_TEXT_BYTES: u64 = 16 << 20;

/// The most a `result.json` or a checkpoint may hold (2 GiB; a paper-scale run's, with
/// 20 200 evaluations of 239 parameters, is 135 MB).
pub const MAX_RESULT_BYTES: u64 = 2 << 30;

/// The text of the regular file `path`, at most `limit` bytes. `what` names what the
/// file should be ("a model file") and `give` what to give instead ("give a model file
/// (TOML, or URDF ending in .urdf)"), for the error.
pub fn read_text(path: &Path, limit: u64, what: &str, give: &str) -> std::io::Result<String> {
    let refuse = |reason: String| std::io::Error::new(std::io::ErrorKind::InvalidInput, reason);
    let check = |meta: std::fs::Metadata| {
        if !meta.is_file() {
            return Err(refuse(format!("not a regular file: {give}")));
        }
        if meta.len() > limit {
            return Err(refuse(format!(
                "{} bytes, more than {what} may have ({limit}): is it {what}?",
                meta.len()
            )));
        }
        Ok(())
    };
    // Checked by name first: opening a FIFO would wait for a writer.
    check(std::fs::metadata(path)?)?;
    let file = std::fs::File::open(path)?;
    // And the file opened (it may have been replaced in between).
    check(file.metadata()?)?;
    let mut text = String::new();
    file.take(limit + 1).read_to_string(&mut text)?;
    if text.len() as u64 > limit {
        return Err(refuse(format!(
            "it grew past {limit} bytes, more than {what} may have, while it was read"
        )));
    }
    Ok(text)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn special_huge_and_growing_files_are_refused_in_words() {
        let e = read_text(
            Path::new("/dev/zero"),
            100,
            "a model file",
            "give a model file",
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("not a regular file: give a model file"),
            "{e}"
        );
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("big.toml");
        std::fs::write(&big, vec![b'#'; 101]).unwrap();
        let e = read_text(&big, 100, "a config", "give a config").unwrap_err();
        assert!(
            e.to_string()
                .contains("101 bytes, more than a config may have (100)"),
            "{e}"
        );
        assert_eq!(
            read_text(&big, 101, "a config", "give a config")
                .unwrap()
                .len(),
            101
        );
        let e = read_text(&dir.path().join("none"), 100, "a config", "give a config").unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::NotFound);
        // A FIFO is refused without waiting for a writer.
        let fifo = dir.path().join("fifo");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo(3) on a NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let e = read_text(&fifo, 100, "a config", "give a config").unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
    }
}
