//! Reading the tool's input files (scenarios, weights) within a size limit.

use std::io::Read;
use std::path::Path;

/// The largest input file read (scenario, weights), 4 MiB: far above any real scenario, and a
/// bound on the memory a wrong path (a log, a device) can take.
pub const MAX_INPUT_BYTES: u64 = 4 * 1024 * 1024;

/// Reads a text input file of at most [`MAX_INPUT_BYTES`]. Anything but a regular file (a
/// directory, a FIFO, a device such as /dev/zero) is refused before it is opened, so that a
/// FIFO without a writer cannot block and a device cannot be read without end.
pub fn read_input(path: &Path) -> Result<String, InputError> {
    if !std::fs::metadata(path)?.is_file() {
        return Err(InputError::NotRegular);
    }
    let file = open_nonblocking(path)?;
    // The path may have been replaced between the two looks.
    if !file.metadata()?.is_file() {
        return Err(InputError::NotRegular);
    }
    read_capped(file)
}

/// Reads standard input as text, with the limit of [`read_input`].
pub fn read_stdin() -> Result<String, InputError> {
    read_capped(std::io::stdin().lock())
}

/// Why an input file was not read; the message does not repeat the path.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    #[error("not a regular file (a directory, FIFO or device)")]
    NotRegular,
    #[error("larger than {} MiB, the limit for input files", MAX_INPUT_BYTES / (1024 * 1024))]
    TooLarge,
    #[error("cannot read: stream did not contain valid UTF-8")]
    NotText,
}

fn read_capped(r: impl Read) -> Result<String, InputError> {
    let mut bytes = Vec::new();
    r.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(InputError::TooLarge);
    }
    String::from_utf8(bytes).map_err(|_| InputError::NotText)
}

#[cfg(unix)]
fn open_nonblocking(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    // O_NONBLOCK only matters for a FIFO swapped in after the metadata check; on a regular file
    // it changes nothing.
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

#[cfg(not(unix))]
fn open_nonblocking(path: &Path) -> std::io::Result<std::fs::File> {
    std::fs::File::open(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn input_at_the_limit_is_read_and_one_byte_more_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.toml");
        std::fs::write(&p, vec![b' '; MAX_INPUT_BYTES as usize]).unwrap();
        assert_eq!(read_input(&p).unwrap().len() as u64, MAX_INPUT_BYTES);
        std::fs::write(&p, vec![b' '; MAX_INPUT_BYTES as usize + 1]).unwrap();
        let e = read_input(&p).unwrap_err().to_string();
        assert!(e.contains("4 MiB"), "{e}");
    }

    #[test]
    fn a_directory_is_not_read() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_input(dir.path()).unwrap_err();
        assert!(matches!(e, InputError::NotRegular), "{e}");
    }
}
