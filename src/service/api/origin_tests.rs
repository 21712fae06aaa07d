use axum::http::{HeaderValue, StatusCode};

use super::*;

fn args(listen: &str, tune: impl FnOnce(&mut ServeArgs)) -> OriginPolicy {
    let mut cfg = ServeArgs::new(listen.parse().unwrap(), "/nonexistent".into());
    tune(&mut cfg);
    OriginPolicy::of(&cfg)
}

/// The status a request gets: 200 when it may proceed.
fn status(policy: &OriginPolicy, method: Method, headers: &[(header::HeaderName, &str)]) -> u16 {
    let mut map = HeaderMap::new();
    for (name, value) in headers {
        map.insert(name.clone(), HeaderValue::from_str(value).unwrap());
    }
    let uri: Uri = "/v1/terrains".parse().unwrap();
    match policy.judge(&method, &uri, &map) {
        Ok(()) => 200,
        Err(e) => StatusCode::from_u16(e.failure.code.status()).unwrap().as_u16(),
    }
}

fn host(h: &str) -> (header::HeaderName, &str) {
    (header::HOST, h)
}

#[test]
fn hosts_and_origins_are_read_as_browsers_write_them() {
    assert_eq!(split_host("LocalHost:8080"), Some(("localhost".into(), Some(8080))));
    assert_eq!(split_host("example.com."), Some(("example.com".into(), None)));
    assert_eq!(split_host("[::1]:80"), Some(("[::1]".into(), Some(80))));
    assert_eq!(split_host("[::1]"), Some(("[::1]".into(), None)));
    assert_eq!(split_host("host:port"), None);
    assert_eq!(split_host(""), None);
    assert_eq!(normalise_origin("HTTP://Example.com:80"), Some("http://example.com".into()));
    assert_eq!(normalise_origin("https://example.com:443/"), Some("https://example.com".into()));
    assert_eq!(normalise_origin("http://127.0.0.1:8080"), Some("http://127.0.0.1:8080".into()));
    assert_eq!(normalise_origin("null"), None);
    assert_eq!(normalise_origin("http://example.com/path"), None);
}

#[test]
fn flag_entries_that_are_no_host_or_origin_are_refused_at_start_up() {
    assert_eq!(parse_allowed_host(" planner.example:8443"), Ok("planner.example:8443".into()));
    assert_eq!(parse_allowed_host("[::1]"), Ok("[::1]".into()));
    for bad in ["planner.example:http", "", "http://planner.example", "a b"] {
        assert!(parse_allowed_host(bad).is_err(), "{bad:?}");
    }
    assert_eq!(parse_allowed_origin("HTTPS://Planner.Example:443"), Ok("https://planner.example".into()));
    for bad in ["planner.example", "null", "https://planner.example/app"] {
        assert!(parse_allowed_origin(bad).is_err(), "{bad:?}");
    }
    use clap::Parser;
    #[derive(Parser)]
    struct Flags {
        #[command(flatten)]
        serve: ServeArgs,
    }
    let flags = Flags::try_parse_from(["x", "--allowed-hosts", "a.example,b.example:81"]).unwrap();
    assert_eq!(flags.serve.allowed_hosts, ["a.example", "b.example:81"]);
    assert!(Flags::try_parse_from(["x", "--allowed-hosts", "a.example:port"]).is_err());
    assert!(Flags::try_parse_from(["x", "--allowed-origins", "a.example"]).is_err());
}

#[test]
fn on_a_loopback_address_only_the_local_names_are_served() {
    let p = args("127.0.0.1:8080", |_| {});
    for served in ["127.0.0.1:8080", "localhost:8080", "localhost", "[::1]:8080", "LOCALHOST.:9"] {
        assert_eq!(status(&p, Method::GET, &[host(served)]), 200, "{served}");
    }
    for foreign in ["evil.example:8080", "evil.example", "127.0.0.2:8080", "localhost.evil.example", "x:y"] {
        assert_eq!(status(&p, Method::GET, &[host(foreign)]), 421, "{foreign}");
    }
    // No Host (HTTP/1.0, or a client that is no browser): served.
    assert_eq!(status(&p, Method::GET, &[]), 200);
    let p = args("10.1.2.3:8080", |_| {});
    assert_eq!(status(&p, Method::GET, &[host("10.1.2.3:8080")]), 200);
    assert_eq!(status(&p, Method::GET, &[host("10.1.2.4:8080")]), 421);
    let p = args("[::1]:8080", |_| {});
    assert_eq!(status(&p, Method::GET, &[host("[::1]:8080")]), 200);
}

#[test]
fn on_an_unspecified_address_every_host_unless_listed() {
    let p = args("0.0.0.0:8080", |_| {});
    assert_eq!(p.hosts, Some(HostRule::Any));
    assert_eq!(status(&p, Method::GET, &[host("anything.example")]), 200);
    let p = args("[::]:8080", |a| a.allowed_hosts = vec!["planner.example:8443".into(), "Other.Example".into()]);
    assert_eq!(status(&p, Method::GET, &[host("planner.example:8443")]), 200);
    assert_eq!(status(&p, Method::GET, &[host("planner.example:8080")]), 421);
    assert_eq!(status(&p, Method::GET, &[host("other.example:1")]), 200);
    assert_eq!(status(&p, Method::GET, &[host("localhost:8080")]), 421, "the list replaces the defaults");
}

#[test]
fn a_state_change_from_another_origin_is_refused() {
    let p = args("127.0.0.1:8080", |a| a.allowed_origins = vec!["https://planner.example".into()]);
    let at = host("127.0.0.1:8080");
    let from = |o| (header::ORIGIN, o);
    assert_eq!(status(&p, Method::POST, &[at.clone(), from("http://127.0.0.1:8080")]), 200);
    assert_eq!(status(&p, Method::POST, std::slice::from_ref(&at)), 200, "no Origin: not a browser");
    assert_eq!(status(&p, Method::POST, &[at.clone(), from("https://planner.example:443")]), 200);
    for method in [Method::POST, Method::PUT, Method::PATCH, Method::DELETE] {
        assert_eq!(status(&p, method.clone(), &[at.clone(), from("http://evil.example")]), 403, "{method}");
    }
    for other in ["null", "http://127.0.0.1:8081", "http://localhost:8080", "garbage", "http://127.0.0.1:8080/x"] {
        assert_eq!(status(&p, Method::POST, &[at.clone(), from(other)]), 403, "{other}");
    }
    assert_eq!(status(&p, Method::GET, &[at.clone(), from("http://evil.example")]), 200, "reads are the Host's");
    // Behind a proxy: a Host without a port is the origin's default port.
    let p = args("0.0.0.0:8080", |_| {});
    assert_eq!(status(&p, Method::POST, &[host("planner.example"), from("https://planner.example")]), 200);
    assert_eq!(status(&p, Method::POST, &[host("planner.example"), from("http://planner.example:3000")]), 403);
}

#[test]
fn bodies_a_page_may_send_anywhere_are_refused() {
    let p = args("127.0.0.1:8080", |_| {});
    let at = host("127.0.0.1:8080");
    let typed = |t| (header::CONTENT_TYPE, t);
    for simple in [
        "text/plain",
        "Text/Plain; charset=UTF-8",
        "application/x-www-form-urlencoded",
        "multipart/form-data; boundary=x",
    ] {
        assert_eq!(status(&p, Method::POST, &[at.clone(), typed(simple)]), 415, "{simple}");
    }
    for fine in ["application/json", "application/geo+json", "application/octet-stream", "image/tiff"] {
        assert_eq!(status(&p, Method::POST, &[at.clone(), typed(fine)]), 200, "{fine}");
    }
    assert_eq!(status(&p, Method::GET, &[at.clone(), typed("text/plain")]), 200);
}

#[test]
fn with_an_api_key_the_key_alone_judges_unless_hosts_are_listed() {
    let p = args("127.0.0.1:8080", |a| a.api_keys = vec!["k".into()]);
    assert_eq!(p.hosts, None);
    let cross = [host("evil.example"), (header::ORIGIN, "http://evil.example"), (header::CONTENT_TYPE, "text/plain")];
    assert_eq!(status(&p, Method::POST, &cross), 200);
    let p = args("127.0.0.1:8080", |a| {
        a.api_keys = vec!["k".into()];
        a.allowed_hosts = vec!["planner.example".into()];
    });
    assert_eq!(status(&p, Method::POST, &cross), 421);
    let cross =
        [host("planner.example"), (header::ORIGIN, "http://evil.example"), (header::CONTENT_TYPE, "text/plain")];
    assert_eq!(status(&p, Method::POST, &cross), 200);
}
