//! Browsers against a service without API keys: DNS rebinding and cross-site
//! requests (CSRF).
//!
//! Without keys nothing but the network guards the service, and a browser on the
//! same machine is on that network: a page of another site can send it requests
//! (CSRF) or, through a name that resolves to 127.0.0.1 (DNS rebinding), read its
//! answers. [`check_origin`] therefore, when no API key is configured:
//!
//! - answers only requests whose `Host` names this service ([`HostRule`]): the
//!   localhost names and the listen IP, any host when listening on an unspecified
//!   address (a container behind its port mapping), or `--allowed-hosts`;
//!   otherwise `421 unknown_host`;
//! - refuses a state-changing request (POST, PUT, PATCH, DELETE) whose `Origin` is
//!   not the request's own (the `Host` it was sent to) nor in `--allowed-origins`
//!   (`403 forbidden_origin`): every browser sends `Origin` on such requests;
//! - refuses a state-changing request whose body is of a type a page may send to
//!   another site without asking first (`text/plain`, a form):
//!   `415 unsupported_media_type`, naming what is accepted (JSON, or the file's
//!   bytes as `application/octet-stream` or its own type such as `image/tiff`).
//!
//! With API keys, a browser cannot send them ambiently, so the key alone judges a
//! request; only an explicit `--allowed-hosts` is still enforced. The probes
//! (`/livez`, `/readyz`) are not behind this check.

pub use crate::service::authority::{normalise_origin, parse_allowed_host, parse_allowed_origin, split_host};
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::{HeaderMap, Method, Uri, header};
use axum::middleware::Next;
use axum::response::Response;

use crate::service::api::error::{ApiError, Code};
use crate::service::config::ServeArgs;

/// Which `Host` values are served.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum HostRule {
    /// Every host (listening on an unspecified address, without `--allowed-hosts`).
    Any,
    /// These `(name, port)` pairs; a pattern without a port matches every port.
    Listed(Vec<(String, Option<u16>)>),
}

/// What [`check_origin`] enforces, built once from the configuration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OriginPolicy {
    /// Whether the `Origin` and body type checks apply (no API key configured).
    pub guard_browsers: bool,
    /// Which hosts are served; `None` when no host is checked (keys, no list).
    pub hosts: Option<HostRule>,
    /// Origins other than the request's own allowed to change state, normalised.
    pub origins: Vec<String>,
}

/// The body types a page may send to another site without a CORS preflight.
const SIMPLE_BODY_TYPES: [&str; 3] = ["text/plain", "application/x-www-form-urlencoded", "multipart/form-data"];

/// The host names served by default when listening on `listen`.
fn default_hosts(listen: SocketAddr) -> HostRule {
    if listen.ip().is_unspecified() {
        return HostRule::Any;
    }
    let ip = match listen.ip() {
        IpAddr::V4(v4) => v4.to_string(),
        IpAddr::V6(v6) => format!("[{v6}]"),
    };
    let mut names = vec!["localhost".to_string(), "127.0.0.1".to_string(), "[::1]".to_string()];
    if !names.contains(&ip) {
        names.push(ip);
    }
    HostRule::Listed(names.into_iter().map(|n| (n, None)).collect())
}

impl OriginPolicy {
    /// The policy of a configuration: see the module's documentation.
    pub fn of(cfg: &ServeArgs) -> OriginPolicy {
        let listed = (!cfg.allowed_hosts.is_empty())
            .then(|| HostRule::Listed(cfg.allowed_hosts.iter().filter_map(|h| split_host(h)).collect()));
        let guard_browsers = cfg.api_keys.is_empty();
        let hosts = match listed {
            Some(rule) => Some(rule),
            None if guard_browsers => Some(default_hosts(cfg.listen)),
            None => None,
        };
        let origins = cfg.allowed_origins.iter().filter_map(|o| normalise_origin(o)).collect();
        OriginPolicy { guard_browsers, hosts, origins }
    }

    /// Whether `host` (a `Host` header or the URI's authority) is served.
    fn serves(&self, host: Option<&str>) -> bool {
        let rule = match &self.hosts {
            None | Some(HostRule::Any) => return true,
            Some(HostRule::Listed(rule)) => rule,
        };
        // A request without a host comes from no browser (they always send one).
        let Some(host) = host else { return true };
        let Some((name, port)) = split_host(host) else { return false };
        rule.iter().any(|(n, p)| *n == name && p.is_none_or(|p| Some(p) == port))
    }

    /// Whether a state-changing request from `origin` sent to `host` may proceed.
    fn allows_origin(&self, origin: &str, host: Option<&str>) -> bool {
        let Some(origin) = normalise_origin(origin) else { return false };
        if self.origins.contains(&origin) {
            return true;
        }
        let Some((scheme, authority)) = origin.split_once("://") else { return false };
        let default = if scheme == "https" { 443 } else { 80 };
        match (host.and_then(split_host), split_host(authority)) {
            // The request's own scheme is not known behind a proxy: a Host without
            // a port means the default port of the origin's scheme.
            (Some((name, port)), Some((origin_name, origin_port))) => {
                name == origin_name && port.unwrap_or(default) == origin_port.unwrap_or(default)
            }
            _ => false,
        }
    }

    /// The refusal of a request, if any.
    ///
    /// # Errors
    /// `421 unknown_host`, `403 forbidden_origin` or `415 unsupported_media_type`.
    pub fn judge(&self, method: &Method, uri: &Uri, headers: &HeaderMap) -> Result<(), ApiError> {
        let text = |name| headers.get(name).map(|v| v.to_str().unwrap_or("\u{fffd}"));
        let host = text(header::HOST).or_else(|| uri.authority().map(|a| a.as_str()));
        if !self.serves(host) {
            return Err(unknown_host(host.unwrap_or("")));
        }
        let changes_state = matches!(*method, Method::POST | Method::PUT | Method::PATCH | Method::DELETE);
        if !self.guard_browsers || !changes_state {
            return Ok(());
        }
        if let Some(origin) = text(header::ORIGIN)
            && !self.allows_origin(origin, host)
        {
            return Err(ApiError::new(
                Code::ForbiddenOrigin,
                format!(
                    "a request from the page of {origin:?} may not change this service: without an API key only \
                     pages it serves itself (or --allowed-origins) may"
                ),
            ));
        }
        match text(header::CONTENT_TYPE) {
            Some(ct) if is_simple_body_type(ct) => Err(ApiError::new(
                Code::UnsupportedMediaType,
                format!(
                    "a {ct:?} body is refused (any web page could send one here); send JSON as \
                     application/json, or a terrain file as application/octet-stream or its own type (image/tiff)"
                ),
            )),
            _ => Ok(()),
        }
    }
}

/// Whether a content type is one a page may send to another site without a
/// preflight (its essence, whatever its parameters and case).
fn is_simple_body_type(content_type: &str) -> bool {
    let essence = content_type.split(';').next().unwrap_or("").trim().to_ascii_lowercase();
    SIMPLE_BODY_TYPES.contains(&essence.as_str())
}

fn unknown_host(host: &str) -> ApiError {
    ApiError::new(
        Code::UnknownHost,
        format!(
            "this service does not answer for host {host:?}; list it in --allowed-hosts (UAV_ALLOWED_HOSTS) to serve it"
        ),
    )
}

/// The middleware: [`OriginPolicy::judge`] before the request goes on.
///
/// # Errors
/// The policy's refusal.
pub async fn check_origin(
    State(policy): State<Arc<OriginPolicy>>,
    req: Request,
    next: Next,
) -> Result<Response, ApiError> {
    policy.judge(req.method(), req.uri(), req.headers())?;
    Ok(next.run(req).await)
}

/// The refusals of [`check_origin`] in the OpenAPI document: `421` on every
/// operation it guards, `403` and `415` on the state-changing ones (existing
/// entries kept).
pub struct OriginResponses;

impl utoipa::Modify for OriginResponses {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        use utoipa::openapi::{ContentBuilder, Ref, ResponseBuilder};
        let problem = |description: &str| {
            let content = ContentBuilder::new().schema(Some(Ref::from_schema_name("Problem"))).build();
            ResponseBuilder::new().description(description).content("application/problem+json", content).build()
        };
        for (path, item) in openapi.paths.paths.iter_mut() {
            if path == "/livez" || path == "/readyz" {
                continue;
            }
            let ops = [(&mut item.get, false), (&mut item.post, true), (&mut item.delete, true)];
            for (op, changes_state) in ops {
                let Some(op) = op else { continue };
                let mut add = |status: &str, description: &str| {
                    op.responses.responses.entry(status.to_string()).or_insert_with(|| problem(description).into());
                };
                add("421", "Without API keys: a Host this service does not answer for (unknown_host)");
                if changes_state {
                    add("403", "Without API keys: sent by a page of another origin (forbidden_origin)");
                    add("415", "Without API keys: a text/plain or form body (unsupported_media_type)");
                }
            }
        }
    }
}

#[cfg(test)]
#[path = "origin_tests.rs"]
mod tests;
