//! `TestApp`: the service's router without a socket ([`Service`]) on a temp data
//! dir, each request sent with `tower::ServiceExt::oneshot` (axum's way of testing
//! a router). For what the handlers and middleware decide (validation, refusals,
//! keys); what the server itself does (streams, connections, limits of a socket,
//! shutdown) stays on [`super::TestServer`].

use std::path::PathBuf;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use axum::response::Response;
use serde_json::Value;
use tower::ServiceExt;
use uav_planner::service::Service;
use uav_planner::service::config::ServeArgs;

use super::test_args;

/// The application in process, with its workers (a valid mission runs).
pub struct TestApp {
    pub dir: PathBuf,
    service: Option<Service>,
    router: axum::Router,
    _tmp: tempfile::TempDir,
}

impl TestApp {
    /// Opens on a fresh temp dir with [`test_args`] tuned by `tune`.
    pub async fn start(tune: impl FnOnce(&mut ServeArgs)) -> TestApp {
        let tmp = tempfile::tempdir().unwrap();
        let mut args = test_args(tmp.path());
        tune(&mut args);
        let service = Service::open(args, Some(666)).await.expect("service opens");
        let router = service.router();
        TestApp { dir: tmp.path().to_path_buf(), service: Some(service), router, _tmp: tmp }
    }

    /// Stops the workers.
    pub async fn stop(mut self) {
        if let Some(s) = self.service.take() {
            s.shutdown().await;
        }
    }

    /// The router's answer to `req`.
    pub async fn send(&self, req: Request<Body>) -> Response {
        self.router.clone().oneshot(req).await.unwrap()
    }

    /// The router's answer to `req`: status and JSON body (`Null` when not JSON).
    pub async fn call(&self, req: Request<Body>) -> (StatusCode, Value) {
        json_of(self.send(req).await).await
    }

    pub async fn get(&self, path: &str) -> (StatusCode, Value) {
        self.call(Request::get(path).body(Body::empty()).unwrap()).await
    }

    pub async fn post_json(&self, path: &str, body: &Value) -> (StatusCode, Value) {
        self.post_raw(path, "application/json", body.to_string()).await
    }

    /// `POST path` with `body` as `content_type`.
    pub async fn post_raw(&self, path: &str, content_type: &str, body: impl Into<Body>) -> (StatusCode, Value) {
        let req = Request::post(path).header(header::CONTENT_TYPE, content_type).body(body.into()).unwrap();
        self.call(req).await
    }

    /// Registers a small flat synthetic terrain; returns its id.
    pub async fn small_terrain(&self) -> String {
        let (code, body) = self.post_json("/v1/terrains", &super::small_terrain_spec()).await;
        assert_eq!(code, StatusCode::CREATED, "{body}");
        body["id"].as_str().unwrap().to_string()
    }
}

/// A response's status and JSON body (`Null` when it is not JSON).
pub async fn json_of(r: Response) -> (StatusCode, Value) {
    let status = r.status();
    let bytes = axum::body::to_bytes(r.into_body(), usize::MAX).await.unwrap();
    (status, serde_json::from_slice(&bytes).unwrap_or(Value::Null))
}
