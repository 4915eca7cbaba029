//! Where standard output goes, for output written as it is made (the CSV listing).
//!
//! A refused program writes nothing. Output written as it is made keeps that rule only
//! where what was written can be taken back or is not kept at all: a regular file
//! (`> listing.csv`) is cut back to where it ended when the command started, and
//! `/dev/null` keeps nothing. A pipe or a terminal cannot take bytes back, so there the
//! output is made whole in memory first and written only when the program has no error.

use std::fs::File;

/// Standard output, as far as writing as the output is made goes.
pub enum Stdout {
    /// A regular file whose end is where writing starts (at `start` bytes): what is
    /// written can be cut off again.
    File { file: File, start: u64 },
    /// `/dev/null`: nothing written is kept.
    Null(File),
    /// A pipe, a terminal, or a file written elsewhere than at its end: the output is
    /// held whole and written at the end.
    Held,
}

impl Stdout {
    /// What standard output is now.
    pub fn now() -> Stdout {
        #[cfg(unix)]
        {
            use std::io::Seek;
            use std::os::fd::AsFd;
            use std::os::unix::fs::{FileTypeExt, MetadataExt};
            let Ok(fd) = std::io::stdout().as_fd().try_clone_to_owned() else {
                return Stdout::Held;
            };
            let mut file = File::from(fd);
            let Ok(meta) = file.metadata() else {
                return Stdout::Held;
            };
            if meta.is_file() {
                // Opened to append (`>>`: every write goes to the end, wherever the offset
                // is) or at the end (`>`): cutting back to the end restores the file.
                // Written from anywhere else (`1<>file`), bytes after it would be
                // overwritten.
                let end = meta.len();
                return match (appends(), file.stream_position()) {
                    (true, _) => Stdout::File { file, start: end },
                    (false, Ok(at)) if at == end => Stdout::File { file, start: at },
                    _ => Stdout::Held,
                };
            }
            let null = std::fs::metadata("/dev/null");
            if meta.file_type().is_char_device()
                && null.is_ok_and(|n| n.file_type().is_char_device() && n.rdev() == meta.rdev())
            {
                return Stdout::Null(file);
            }
            Stdout::Held
        }
        #[cfg(not(unix))]
        Stdout::Held
    }
}

/// Whether standard output was opened to append (`O_APPEND`), as Linux states it in
/// `/proc/self/fdinfo/1` (`flags:` in octal); false where that cannot be read.
fn appends() -> bool {
    #[cfg(target_os = "linux")]
    {
        let Ok(info) = std::fs::read_to_string("/proc/self/fdinfo/1") else {
            return false;
        };
        info.lines()
            .find_map(|l| l.strip_prefix("flags:"))
            .and_then(|f| i64::from_str_radix(f.trim(), 8).ok())
            .is_some_and(|f| f & i64::from(libc::O_APPEND) != 0)
    }
    #[cfg(not(target_os = "linux"))]
    false
}

/// Cuts a regular file back to `start` bytes and places its offset there: what a
/// refused command wrote is gone, and a later writer to the same descriptor starts
/// where the file ended.
pub fn cut_back(file: &mut File, start: u64) -> std::io::Result<()> {
    use std::io::Seek;
    file.set_len(start)?;
    file.seek(std::io::SeekFrom::Start(start)).map(|_| ())
}
