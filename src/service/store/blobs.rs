//! The terrain-bytes port: files stored by their SHA-256 digest where every
//! replica can read them. [`FsBlobs`] keeps them in one directory (the embedded
//! default, today's terrain directory); `postgres::blobs::PgBlobs` keeps them in
//! the shared database. Every operation is blocking and idempotent.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use super::StoreError;

/// How the name of a file being written into the terrain directory ends: such a
/// file is renamed to its final name once complete and synced, so one left over
/// is from a crash and is removed at start-up.
pub const TEMP_SUFFIX: &str = ".part";

/// Content-addressed bytes.
pub trait BlobStore: Send + Sync {
    /// Stores the file at `src` under `digest` (its SHA-256, lowercase hex); a
    /// digest stored already is left as it is.
    ///
    /// # Errors
    /// When `src` cannot be read or the store fails.
    fn put(&self, digest: &str, src: &Path) -> Result<(), StoreError>;
    /// Writes the bytes of `digest` to `dest` (replacing it), checked against the digest.
    ///
    /// # Errors
    /// `StoreError::Io` of kind `NotFound` when nothing is stored under `digest`;
    /// a digest mismatch; the store failing.
    fn fetch(&self, digest: &str, dest: &Path) -> Result<(), StoreError>;
    /// Deletes the bytes of `digest` (nothing stored is fine).
    ///
    /// # Errors
    /// When the store fails.
    fn delete(&self, digest: &str) -> Result<(), StoreError>;
}

/// Whether `digest` looks like a SHA-256 in lowercase hex (so it is safe as a file name).
pub fn is_digest(digest: &str) -> bool {
    digest.len() == 64 && digest.bytes().all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

fn check_digest(digest: &str) -> Result<(), StoreError> {
    if is_digest(digest) {
        Ok(())
    } else {
        Err(StoreError::Io(std::io::Error::new(std::io::ErrorKind::InvalidInput, format!("not a digest: {digest:?}"))))
    }
}

/// The SHA-256 of a file, streamed.
///
/// # Errors
/// When the file cannot be read.
pub fn file_digest(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut file = std::fs::File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        match file.read(&mut buf)? {
            0 => return Ok(hex::encode(hasher.finalize())),
            n => hasher.update(&buf[..n]),
        }
    }
}

/// The error of bytes that do not match their digest.
pub fn digest_mismatch(digest: &str, got: &str) -> StoreError {
    StoreError::Io(std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!("stored bytes of {digest} have digest {got}"),
    ))
}

/// Blobs as files named by their digest in one directory.
#[derive(Debug, Clone)]
pub struct FsBlobs {
    dir: PathBuf,
}

impl FsBlobs {
    /// Blobs in `dir` (which must exist).
    pub fn new(dir: &Path) -> FsBlobs {
        FsBlobs { dir: dir.to_path_buf() }
    }

    /// Where the bytes of `digest` are.
    pub fn path_of(&self, digest: &str) -> PathBuf {
        self.dir.join(digest)
    }
}

impl BlobStore for FsBlobs {
    fn put(&self, digest: &str, src: &Path) -> Result<(), StoreError> {
        check_digest(digest)?;
        let path = self.path_of(digest);
        if path.is_file() || same_file(src, &path) {
            return Ok(());
        }
        let temp = self.dir.join(format!(".{}{}", uuid::Uuid::new_v4().simple(), TEMP_SUFFIX));
        let copied = std::fs::copy(src, &temp).map_err(StoreError::from).and_then(|_| place_durably(&temp, &path));
        if copied.is_err() {
            let _ = std::fs::remove_file(&temp);
        }
        copied
    }

    fn fetch(&self, digest: &str, dest: &Path) -> Result<(), StoreError> {
        check_digest(digest)?;
        let path = self.path_of(digest);
        if same_file(&path, dest) {
            return if path.is_file() {
                Ok(())
            } else {
                Err(std::io::Error::from(std::io::ErrorKind::NotFound).into())
            };
        }
        std::fs::copy(&path, dest)?;
        Ok(())
    }

    fn delete(&self, digest: &str) -> Result<(), StoreError> {
        check_digest(digest)?;
        match std::fs::remove_file(self.path_of(digest)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e.into()),
            _ => Ok(()),
        }
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    a == b || matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// Syncs a complete temporary file, renames it to `path` and syncs the directory,
/// so that after a crash `path` is either absent or whole.
///
/// # Errors
/// When a step fails.
pub fn place_durably(temp: &Path, path: &Path) -> Result<(), StoreError> {
    std::fs::File::open(temp)?.sync_all()?;
    std::fs::rename(temp, path)?;
    if let Some(dir) = path.parent() {
        std::fs::File::open(dir)?.sync_all()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file_with(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, bytes).expect("write");
        p
    }

    #[test]
    fn a_file_round_trips_and_put_and_delete_are_idempotent() {
        let store_dir = tempfile::tempdir().expect("dir");
        let work = tempfile::tempdir().expect("dir");
        let blobs = FsBlobs::new(store_dir.path());
        let bytes: Vec<u8> = (0..100_000u32).map(|i| (i % 251) as u8).collect();
        let src = file_with(work.path(), "src", &bytes);
        let digest = file_digest(&src).expect("digest");
        blobs.put(&digest, &src).expect("put");
        blobs.put(&digest, &src).expect("put again");
        let dest = work.path().join("dest");
        blobs.fetch(&digest, &dest).expect("fetch");
        assert_eq!(std::fs::read(&dest).expect("read"), bytes);
        blobs.delete(&digest).expect("delete");
        blobs.delete(&digest).expect("delete again");
        let gone = blobs.fetch(&digest, &dest).expect_err("deleted");
        assert!(matches!(gone, StoreError::Io(ref e) if e.kind() == std::io::ErrorKind::NotFound), "{gone}");
    }

    #[test]
    fn a_file_already_in_place_is_its_own_blob() {
        let dir = tempfile::tempdir().expect("dir");
        let blobs = FsBlobs::new(dir.path());
        let digest = hex::encode(Sha256::digest(b"abc"));
        let placed = file_with(dir.path(), &digest, b"abc");
        blobs.put(&digest, &placed).expect("put in place");
        blobs.fetch(&digest, &placed).expect("fetch in place");
        assert_eq!(std::fs::read(&placed).expect("read"), b"abc");
    }

    #[test]
    fn names_that_are_not_digests_are_refused() {
        let dir = tempfile::tempdir().expect("dir");
        let blobs = FsBlobs::new(dir.path());
        for bad in ["../etc/passwd", "ABC", ""] {
            assert!(blobs.delete(bad).is_err(), "{bad:?}");
        }
    }
}
