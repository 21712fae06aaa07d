//! Host names and origins as the service compares them (no HTTP machinery): what
//! `--allowed-hosts` and `--allowed-origins` accept at start-up, and what the
//! request guard of `api::origin` matches `Host` and `Origin` against.

/// `(name, port)` of `host[:port]`: the name lowercased without a trailing dot,
/// an IPv6 address in brackets; `None` when the port is no number.
pub fn split_host(authority: &str) -> Option<(String, Option<u16>)> {
    let a = authority.trim().to_ascii_lowercase();
    let (name, port) = match a.rfind(':') {
        Some(i) if !a[i..].contains(']') && (a.starts_with('[') || a[..i].find(':').is_none()) => {
            (&a[..i], Some(a[i + 1..].parse::<u16>().ok()?))
        }
        _ => (a.as_str(), None),
    };
    let name = name.strip_suffix('.').unwrap_or(name);
    (!name.is_empty()).then(|| (name.to_string(), port))
}

/// `scheme://host[:port]` lowercased, the scheme's default port dropped; `None`
/// for what is no such origin (`null`, a path, no scheme).
pub fn normalise_origin(origin: &str) -> Option<String> {
    let (scheme, rest) = origin.trim().split_once("://")?;
    let scheme = scheme.to_ascii_lowercase();
    let rest = rest.strip_suffix('/').unwrap_or(rest);
    if rest.contains('/') || !scheme.chars().all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c)) {
        return None;
    }
    let (name, port) = split_host(rest)?;
    let default = match scheme.as_str() {
        "http" => Some(80),
        "https" => Some(443),
        _ => None,
    };
    Some(match port.filter(|p| Some(*p) != default) {
        Some(p) => format!("{scheme}://{name}:{p}"),
        None => format!("{scheme}://{name}"),
    })
}

/// An `--allowed-hosts` entry checked at start-up (`name` or `name:port`), so that
/// a typo is not silently dropped.
///
/// # Errors
/// A message for the flag's error.
pub fn parse_allowed_host(entry: &str) -> Result<String, String> {
    let valid = split_host(entry).is_some_and(|(name, _)| !name.contains(['/', '@', ' ']));
    valid.then(|| entry.trim().to_string()).ok_or_else(|| format!("{entry:?} is not a host name or name:port"))
}

/// An `--allowed-origins` entry checked at start-up (`scheme://host[:port]`).
///
/// # Errors
/// A message for the flag's error.
pub fn parse_allowed_origin(entry: &str) -> Result<String, String> {
    normalise_origin(entry).ok_or_else(|| format!("{entry:?} is not an origin such as https://planner.example"))
}
