//! [`BlobStore`] in the `terrain_chunks` table: a file is stored as rows
//! `(sha256, chunk, bytes)` of [`CHUNK_BYTES`] each, written in one transaction
//! (so a digest is there whole or not at all) and read back chunk by chunk: a file
//! is never held in memory whole.

use std::io::{Read, Write};
use std::path::Path;

use sha2::{Digest, Sha256};

use super::{OffRuntime, PgPool};
use crate::service::store::StoreError;
use crate::service::store::blobs::{BlobStore, digest_mismatch, is_digest};

/// The size of a chunk (the last one of a file may be shorter).
pub const CHUNK_BYTES: usize = 4 << 20;

/// Terrain bytes in PostgreSQL.
pub struct PgBlobs {
    pool: OffRuntime<PgPool>,
    chunk_bytes: usize,
}

impl PgBlobs {
    /// Blobs in the database of `pool` (whose schema has `terrain_chunks`).
    pub fn new(pool: PgPool) -> PgBlobs {
        PgBlobs::with_chunk_bytes(pool, CHUNK_BYTES)
    }

    /// With another chunk size (tests use a small one).
    pub fn with_chunk_bytes(pool: PgPool, chunk_bytes: usize) -> PgBlobs {
        PgBlobs { pool: OffRuntime::new(pool), chunk_bytes: chunk_bytes.max(1) }
    }
}

fn not_a_digest(digest: &str) -> StoreError {
    StoreError::Io(std::io::Error::new(std::io::ErrorKind::InvalidInput, format!("not a digest: {digest:?}")))
}

/// Reads up to `buf.len()` bytes, fewer only at the end of the file.
fn read_full(src: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match src.read(&mut buf[filled..])? {
            0 => break,
            n => filled += n,
        }
    }
    Ok(filled)
}

impl BlobStore for PgBlobs {
    fn put(&self, digest: &str, src: &Path) -> Result<(), StoreError> {
        if !is_digest(digest) {
            return Err(not_a_digest(digest));
        }
        let mut conn = self.pool.get()?;
        let present = conn.query_opt("SELECT 1 FROM terrain_chunks WHERE sha256 = $1 AND chunk = 0", &[&digest])?;
        if present.is_some() {
            return Ok(());
        }
        let mut file = std::fs::File::open(src)?;
        let mut buf = vec![0u8; self.chunk_bytes];
        let mut tx = conn.transaction()?;
        let insert =
            tx.prepare("INSERT INTO terrain_chunks (sha256, chunk, bytes) VALUES ($1, $2, $3) ON CONFLICT DO NOTHING")?;
        let mut chunk: i32 = 0;
        loop {
            let n = read_full(&mut file, &mut buf)?;
            // Chunk 0 always exists (an empty file is one empty chunk).
            if n > 0 || chunk == 0 {
                tx.execute(&insert, &[&digest, &chunk, &&buf[..n]])?;
            }
            if n < buf.len() {
                break;
            }
            chunk += 1;
        }
        tx.commit()?;
        Ok(())
    }

    fn fetch(&self, digest: &str, dest: &Path) -> Result<(), StoreError> {
        if !is_digest(digest) {
            return Err(not_a_digest(digest));
        }
        let mut conn = self.pool.get()?;
        let mut out = std::io::BufWriter::new(std::fs::File::create(dest)?);
        let mut hasher = Sha256::new();
        let mut chunk: i32 = 0;
        while let Some(row) =
            conn.query_opt("SELECT bytes FROM terrain_chunks WHERE sha256 = $1 AND chunk = $2", &[&digest, &chunk])?
        {
            let bytes: &[u8] = row.get(0);
            hasher.update(bytes);
            out.write_all(bytes)?;
            chunk += 1;
        }
        out.flush()?;
        drop(out);
        if chunk == 0 {
            let _ = std::fs::remove_file(dest);
            return Err(std::io::Error::new(std::io::ErrorKind::NotFound, format!("no blob {digest}")).into());
        }
        let got = hex::encode(hasher.finalize());
        if got != digest {
            let _ = std::fs::remove_file(dest);
            return Err(digest_mismatch(digest, &got));
        }
        Ok(())
    }

    fn delete(&self, digest: &str) -> Result<(), StoreError> {
        self.pool.get()?.execute("DELETE FROM terrain_chunks WHERE sha256 = $1", &[&digest])?;
        Ok(())
    }
}
