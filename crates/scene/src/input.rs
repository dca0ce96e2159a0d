//! Reading an input file safely: only a regular file, only up to a size limit, and checked
//! before it is opened (opening a FIFO blocks until someone writes to it; `/dev/zero` never
//! ends).

use std::io::Read;
use std::path::Path;

/// The largest input file read, in bytes (1 GiB): above the largest mesh files whitted is
/// measured on, far below what would exhaust memory while parsing.
pub const MAX_INPUT_BYTES: u64 = 1 << 30;

/// Why an input file cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// Not a regular file (a directory, a FIFO, a device).
    #[error("not a regular file")]
    NotRegular,
    /// Larger than [`MAX_INPUT_BYTES`].
    #[error("{bytes} bytes is larger than the {MAX_INPUT_BYTES}-byte limit")]
    TooLarge {
        /// The file's size.
        bytes: u64,
    },
    /// The operating system's error.
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// Checks that `path` names a regular file of at most [`MAX_INPUT_BYTES`], without opening it.
pub fn check_input(path: &Path) -> Result<u64, InputError> {
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(InputError::NotRegular);
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(InputError::TooLarge { bytes: meta.len() });
    }
    Ok(meta.len())
}

/// Reads `path` whole after [`check_input`]; a file that grows past the limit while it is
/// read is [`InputError::TooLarge`] too.
pub fn read_input(path: &Path) -> Result<Vec<u8>, InputError> {
    let len = check_input(path)?;
    let mut bytes = Vec::with_capacity(len as usize);
    std::fs::File::open(path)?
        .take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(InputError::TooLarge {
            bytes: bytes.len() as u64,
        });
    }
    Ok(bytes)
}

/// [`read_input`] as UTF-8 text, a leading byte-order mark dropped (in place: a large mesh
/// file is not copied).
pub fn read_input_text(path: &Path) -> Result<String, InputError> {
    let mut bytes = read_input(path)?;
    if bytes.starts_with("\u{feff}".as_bytes()) {
        bytes.drain(..3);
    }
    String::from_utf8(bytes).map_err(|_| {
        InputError::Io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        ))
    })
}
