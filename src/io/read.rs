//! Reading the inputs from disk: the program, the sidecar with its CSV files and dialect files. The
//! parsers they hand the bytes to ([`Sidecar::from_texts`], [`Dialect::from_toml`]) never
//! touch the file system, so an embedder can give them bytes from anywhere.

use std::path::Path;

use crate::dialect::{Dialect, DialectError};
use crate::sidecar::{Sidecar, SidecarError};

/// Reads a whole program (as `std::fs::read`, into a buffer sized from the file's length
/// and, when large, backed by huge pages: a million-hole program fills it with a few
/// dozen page faults instead of thousands).
pub fn program(path: &Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut file = std::fs::File::open(path)?;
    let len = file.metadata().map_or(0, |m| m.len() as usize);
    let mut bytes = super::large_buffer(len.saturating_add(1));
    file.read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Reads and validates a sidecar file and the CSV files it names (resolved against its
/// folder).
pub fn sidecar(path: &Path) -> Result<Sidecar, SidecarError> {
    let bytes = std::fs::read(path).map_err(|source| SidecarError::Io {
        path: path.display().to_string(),
        source,
    })?;
    Sidecar::from_texts(path, &bytes, |csv| std::fs::read(csv))
}

/// Validates sidecar text already read from `path`, reading the CSV files it names from
/// disk (resolved against `path`'s folder).
pub fn sidecar_text(text: &str, path: &Path) -> Result<Sidecar, SidecarError> {
    Sidecar::from_texts(path, text.as_bytes(), |csv| std::fs::read(csv))
}

/// Loads a user's dialect file.
pub(crate) fn dialect_file(path: &Path) -> Result<Dialect, DialectError> {
    let text = std::fs::read_to_string(path).map_err(|source| DialectError::Read {
        path: path.display().to_string(),
        source,
    })?;
    Dialect::from_toml(&text, &path.display().to_string())
}

/// `--dialect NAME|FILE`: a shipped name, else a dialect file (a name ending in `.toml`
/// or naming a file that exists).
pub fn dialect(spec: &str) -> Result<Dialect, DialectError> {
    if let Some(d) = Dialect::builtin(spec) {
        return Ok(d);
    }
    let path = Path::new(spec);
    if spec.ends_with(".toml") || path.exists() {
        return dialect_file(path);
    }
    Err(DialectError::Unknown(spec.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    const SAMPLE: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/samples/launch-container/launch-container.holecomp.toml"
    );

    /// From disk and from memory, the same sidecar (the CSV resolved beside the TOML).
    #[test]
    fn a_sidecar_from_disk_is_the_one_from_memory() {
        let on_disk = sidecar(Path::new(SAMPLE)).unwrap();
        let refs = Path::new(SAMPLE).with_file_name("launch-container.refs.csv");
        let in_memory = Sidecar::from_texts(
            Path::new(SAMPLE),
            include_bytes!("../../samples/launch-container/launch-container.holecomp.toml"),
            |p: &Path| {
                assert_eq!(p, refs);
                Ok(
                    include_bytes!("../../samples/launch-container/launch-container.refs.csv")
                        .to_vec(),
                )
            },
        )
        .unwrap();
        assert_eq!(on_disk.reference_holes, in_memory.reference_holes);
        assert_eq!(on_disk.inputs, in_memory.inputs);
        assert_eq!(on_disk.bytes, in_memory.bytes);
        let text = std::fs::read_to_string(SAMPLE).unwrap();
        let parsed = sidecar_text(&text, Path::new(SAMPLE)).unwrap();
        assert_eq!(parsed.measurements_sha256(), on_disk.measurements_sha256());
    }

    #[test]
    fn unreadable_sidecar() {
        let e = sidecar(Path::new("/nonexistent/x.holecomp.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("cannot read sidecar /nonexistent/x.holecomp.toml: it does not exist"),
            "{e}"
        );
    }

    /// A relative sidecar path, as a user types it: its CSV is named relative to where
    /// the user is. Resolved through an absolute path (tests run in parallel, the
    /// working directory stays), the message is the same but for the prefix.
    #[test]
    fn csv_shown_relative_to_the_sidecar_as_given() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("job")).unwrap();
        let toml = "units = \"mm\"\n[reference_holes]\ncsv = \"panel.refs.csv\"\n[bilinear]\n";
        let refs = "id,role,x,y,z,mx,my,mz\nC1,corner,0,0,0,nan,0,0\n";
        std::fs::write(dir.path().join("job/panel.refs.csv"), refs).unwrap();
        let rel = PathBuf::from("job/panel.holecomp.toml");
        let e = sidecar_text(toml, &dir.path().join(&rel))
            .unwrap_err()
            .to_string()
            .replace(&format!("{}/", dir.path().display()), "");
        assert!(e.starts_with("job/panel.refs.csv:2:17: column `mx`"), "{e}");
        assert!(e.contains("not a finite number"), "{e}");
        let missing = sidecar_text(&toml.replace("panel.refs", "gone"), &dir.path().join(&rel))
            .unwrap_err()
            .to_string()
            .replace(&format!("{}/", dir.path().display()), "");
        assert!(
            missing.contains("cannot read `job/gone.csv`: no such file"),
            "{missing}"
        );
    }

    #[test]
    fn dialects_by_name_or_file() {
        assert_eq!(dialect("fanuc").unwrap().name, "fanuc");
        assert!(matches!(dialect("fanuk"), Err(DialectError::Unknown(_))));
        assert!(matches!(
            dialect("/nonexistent/my.toml"),
            Err(DialectError::Read { .. })
        ));
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("mine");
        std::fs::write(&p, "not toml [").unwrap();
        let e = dialect(p.to_str().unwrap()).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("dialect file {}:1:", p.display())),
            "{e}"
        );
    }
}
