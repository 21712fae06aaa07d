//! TLS to PostgreSQL, as libpq reads `sslmode` and `sslrootcert` from the URL.
//!
//! The `postgres` crate knows `sslmode=disable|prefer|require` only, encrypts but
//! verifies nothing, and refuses `sslrootcert`; [`target`] takes both out of the
//! URL (or `key=value` string) and builds the connector (OpenSSL through
//! `native-tls`) that gives each mode libpq's meaning:
//!
//! | `sslmode` | TLS | the server's certificate |
//! |---|---|---|
//! | `disable` | never | - |
//! | `prefer` (the default) | when the server offers it | not checked |
//! | `require` | always | not checked; with `sslrootcert`, signed by it (libpq's `verify-ca`) |
//! | `verify-ca` | always | signed by `sslrootcert` (else the system's roots) |
//! | `verify-full` | always | as `verify-ca`, and naming the host connected to |

use std::path::{Path, PathBuf};

use native_tls::{Certificate, TlsConnector};
use postgres_native_tls::MakeTlsConnector;

use crate::service::store::StoreError;

/// The connector every PostgreSQL connection of the service is made with.
pub type PgTls = MakeTlsConnector;

/// How a connection is secured (libpq's `sslmode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SslMode {
    /// Plain TCP.
    Disable,
    /// TLS when the server offers it, nothing verified.
    Prefer,
    /// TLS always; verified only against a given `sslrootcert`.
    Require,
    /// TLS, the certificate signed by a trusted root.
    VerifyCa,
    /// TLS, the certificate signed by a trusted root and naming the host.
    VerifyFull,
}

impl SslMode {
    /// Parses libpq's names.
    ///
    /// # Errors
    /// A message naming the supported modes.
    pub fn parse(s: &str) -> Result<SslMode, StoreError> {
        Ok(match s {
            "disable" => SslMode::Disable,
            "prefer" => SslMode::Prefer,
            "require" => SslMode::Require,
            "verify-ca" => SslMode::VerifyCa,
            "verify-full" => SslMode::VerifyFull,
            other => {
                return Err(StoreError::Backend(
                    format!("sslmode={other} is not supported: use disable, prefer, require, verify-ca or verify-full")
                        .into(),
                ));
            }
        })
    }

    /// The mode the `postgres` crate is told (it knows no verification).
    fn for_driver(self) -> &'static str {
        match self {
            SslMode::Disable => "disable",
            SslMode::Prefer => "prefer",
            SslMode::Require | SslMode::VerifyCa | SslMode::VerifyFull => "require",
        }
    }
}

/// A connection string's TLS settings, and the string without them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsSettings {
    /// `sslmode` (libpq's default: `prefer`).
    pub mode: SslMode,
    /// `sslrootcert`: the PEM file of the trusted root certificates.
    pub root_cert: Option<PathBuf>,
    /// The connection string the `postgres` crate parses (`sslmode` in its terms,
    /// no `sslrootcert`).
    pub driver_url: String,
}

/// `%XX` escapes of a URL query value decoded (invalid ones kept as they are).
fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes.get(i + 1..i + 3).and_then(|h| u8::from_str_radix(std::str::from_utf8(h).ok()?, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(decoded)) => {
                out.push(decoded);
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Reads `sslmode` and `sslrootcert` from a `postgres://` URL's query or a
/// `key=value` string, and gives the string the driver understands.
///
/// # Errors
/// An unsupported `sslmode`.
pub fn settings(url: &str) -> Result<TlsSettings, StoreError> {
    let is_url = url.starts_with("postgres://") || url.starts_with("postgresql://");
    let (head, params, sep): (&str, Vec<&str>, &str) = if is_url {
        match url.split_once('?') {
            Some((head, query)) => (head, query.split('&').collect(), "&"),
            None => (url, Vec::new(), "&"),
        }
    } else {
        ("", url.split_whitespace().collect(), " ")
    };
    let (mut mode, mut root_cert) = (SslMode::Prefer, None);
    let mut kept = Vec::new();
    for param in params {
        match param.split_once('=') {
            Some(("sslmode", v)) => mode = SslMode::parse(&percent_decode(v))?,
            Some(("sslrootcert", v)) => root_cert = Some(PathBuf::from(percent_decode(v))),
            _ if param.is_empty() => {}
            _ => kept.push(param.to_string()),
        }
    }
    kept.push(format!("sslmode={}", mode.for_driver()));
    let driver_url = if is_url { format!("{head}?{}", kept.join(sep)) } else { kept.join(sep) };
    Ok(TlsSettings { mode, root_cert, driver_url })
}

/// The certificates of a PEM file (a bundle of one or more).
fn read_roots(path: &Path) -> Result<Vec<Certificate>, StoreError> {
    let fail = |what: String| StoreError::Backend(format!("sslrootcert {}: {what}", path.display()).into());
    let pem = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
    const END: &str = "-----END CERTIFICATE-----";
    let blocks: Vec<&str> = pem.split_inclusive(END).filter(|b| b.contains("-----BEGIN CERTIFICATE-----")).collect();
    if blocks.is_empty() {
        return Err(fail("holds no PEM certificate".into()));
    }
    blocks.iter().map(|b| Certificate::from_pem(b.trim().as_bytes()).map_err(|e| fail(e.to_string()))).collect()
}

/// The connector of a mode.
///
/// # Errors
/// An unreadable `sslrootcert`, or OpenSSL failing to set up.
pub fn connector(mode: SslMode, root_cert: Option<&Path>) -> Result<PgTls, StoreError> {
    let mut builder = TlsConnector::builder();
    let verify_chain = match mode {
        SslMode::Disable | SslMode::Prefer => false,
        SslMode::Require => root_cert.is_some(),
        SslMode::VerifyCa | SslMode::VerifyFull => true,
    };
    builder.danger_accept_invalid_certs(!verify_chain);
    builder.danger_accept_invalid_hostnames(mode != SslMode::VerifyFull);
    if let Some(path) = root_cert.filter(|_| verify_chain) {
        builder.disable_built_in_roots(true);
        for cert in read_roots(path)? {
            builder.add_root_certificate(cert);
        }
    }
    let tls = builder.build().map_err(|e| StoreError::Backend(format!("TLS setup: {e}").into()))?;
    Ok(MakeTlsConnector::new(tls))
}

/// The driver's configuration and the connector for a connection string.
///
/// # Errors
/// An unsupported `sslmode`, a URL that does not parse, an unreadable `sslrootcert`.
pub fn target(url: &str) -> Result<(postgres::Config, PgTls), StoreError> {
    let s = settings(url)?;
    let config: postgres::Config = s.driver_url.parse()?;
    Ok((config, connector(s.mode, s.root_cert.as_deref())?))
}

/// An error with every cause after it (`a: b: c`): the driver's own says only
/// "error performing TLS handshake", OpenSSL's reason is its source.
pub fn with_causes(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let more = s.to_string();
        if !text.contains(&more) {
            text = format!("{text}: {more}");
        }
        source = s.source();
    }
    text
}

/// Why a pool could not be opened: r2d2 keeps only the driver's words, so one
/// connection is tried again directly to tell the whole reason (a certificate that
/// does not verify, a refused password), or the pool's error when that one works.
pub fn explain_pool_error(e: r2d2::Error, config: &postgres::Config, tls: &PgTls) -> StoreError {
    match config.connect(tls.clone()) {
        Err(direct) => StoreError::Backend(format!("connecting to PostgreSQL: {}", with_causes(&direct)).into()),
        Ok(_) => StoreError::from(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sslmode_and_sslrootcert_are_taken_out_of_a_url() {
        let s = settings("postgres://u:p@db:5432/x?sslmode=verify-full&sslrootcert=%2Fetc%2Fca.pem&connect_timeout=3")
            .unwrap();
        assert_eq!((s.mode, s.root_cert.as_deref()), (SslMode::VerifyFull, Some(Path::new("/etc/ca.pem"))));
        assert_eq!(s.driver_url, "postgres://u:p@db:5432/x?connect_timeout=3&sslmode=require");
        assert!(s.driver_url.parse::<postgres::Config>().is_ok());
        let s = settings("postgresql://db/x").unwrap();
        assert_eq!(
            (s.mode, s.root_cert, s.driver_url.as_str()),
            (SslMode::Prefer, None, "postgresql://db/x?sslmode=prefer")
        );
        let s = settings("postgres://db/x?sslmode=disable").unwrap();
        assert_eq!((s.mode, s.driver_url.as_str()), (SslMode::Disable, "postgres://db/x?sslmode=disable"));
    }

    #[test]
    fn sslmode_and_sslrootcert_are_taken_out_of_key_value_strings() {
        let s = settings("host=db user=u sslmode=verify-ca sslrootcert=/ca.pem dbname=x").unwrap();
        assert_eq!((s.mode, s.root_cert.as_deref()), (SslMode::VerifyCa, Some(Path::new("/ca.pem"))));
        assert_eq!(s.driver_url, "host=db user=u dbname=x sslmode=require");
        assert!(s.driver_url.parse::<postgres::Config>().is_ok());
    }

    #[test]
    fn an_errors_causes_are_told_after_it() {
        #[derive(Debug)]
        struct Handshake(std::io::Error);
        impl std::fmt::Display for Handshake {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("error performing TLS handshake")
            }
        }
        impl std::error::Error for Handshake {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.0)
            }
        }
        let e = Handshake(std::io::Error::other("certificate verify failed"));
        assert_eq!(with_causes(&e), "error performing TLS handshake: certificate verify failed");
        assert_eq!(with_causes(&std::io::Error::other("alone")), "alone");
    }

    #[test]
    fn unknown_modes_and_missing_roots_are_named() {
        let e = settings("postgres://db/x?sslmode=allow").unwrap_err().to_string();
        assert!(e.contains("sslmode=allow") && e.contains("verify-full"), "{e}");
        let e = connector(SslMode::VerifyFull, Some(Path::new("/nonexistent/ca.pem"))).err().unwrap().to_string();
        assert!(e.contains("sslrootcert /nonexistent/ca.pem"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let empty = dir.path().join("empty.pem");
        std::fs::write(&empty, "no certificate here").unwrap();
        let e = connector(SslMode::VerifyCa, Some(&empty)).err().unwrap().to_string();
        assert!(e.contains("holds no PEM certificate"), "{e}");
        // Without verification the root file is not read (libpq reads it only to verify).
        assert!(connector(SslMode::Prefer, Some(Path::new("/nonexistent/ca.pem"))).is_ok());
        assert!(connector(SslMode::Require, None).is_ok());
    }
}
