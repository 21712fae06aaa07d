//! Hostile terrain uploads over HTTP: degenerate cell geometry, decompression
//! bombs and the shared decode budget, and temporary files left by a crash.

use crate::support;

use std::time::Duration;

use reqwest::StatusCode;
use serde_json::{Value, json};
use support::TestServer;

/// The problem of a response, with its status and `Retry-After`.
async fn answer(r: reqwest::Response) -> (StatusCode, Option<String>, Value) {
    let status = r.status();
    let retry = r.headers().get("retry-after").map(|v| v.to_str().unwrap().to_string());
    (status, retry, r.json().await.unwrap_or(Value::Null))
}

async fn upload(s: &TestServer, body: Vec<u8>) -> (StatusCode, Option<String>, Value) {
    answer(s.client.post(s.url("/v1/terrains")).body(body).send().await.unwrap()).await
}

fn assert_refused(body: &Value, code: &str, limit: &str) {
    assert_eq!(body["code"], code, "{body}");
    assert_eq!(body["limit"], limit, "{body}");
    assert!(body["detail"].as_str().unwrap().contains(limit), "the detail names the bound: {body}");
}

/// A float32 TIFF of `w` x `h` zeros, deflate-compressed in strips,
/// georeferenced by pixel scale (`scale`, in the file's units) and tiepoint; with
/// `geographic`, its GeoKeys say WGS 84 degrees.
fn tiff(w: u32, h: u32, scale: f64, geographic: bool) -> Vec<u8> {
    use tiff::encoder::{Compression, DeflateLevel, TiffEncoder, colortype::Gray32Float};
    use tiff::tags::Tag;
    let mut out = std::io::Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut out).unwrap().with_compression(Compression::Deflate(DeflateLevel::Best));
    let mut img = enc.new_image::<Gray32Float>(w, h).unwrap();
    let (x, y) = if geographic { (10.0, 45.0) } else { (0.0, 100_000.0) };
    img.encoder().write_tag(Tag::ModelPixelScaleTag, &[scale, scale, 0.0][..]).unwrap();
    img.encoder().write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, x, y, 0.0][..]).unwrap();
    let keys: Vec<u16> = if geographic { vec![1, 1, 0, 2, 1024, 0, 1, 2, 2048, 0, 1, 4326] } else { vec![1, 1, 0, 0] };
    img.encoder().write_tag(Tag::GeoKeyDirectoryTag, &keys[..]).unwrap();
    img.write_data(&vec![0.0f32; w as usize * h as usize]).unwrap();
    out.into_inner()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn degenerate_cell_geometry_is_refused_at_upload_naming_the_bound() {
    let s = TestServer::start(|_| {}).await;
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("thin DSAA cells", b"DSAA\n3 3\n0 1000\n0 0.000000001\n0 10\n1 2 3\n4 5 6\n7 8 9\n".to_vec(), "min_cell_m"),
        ("1e300 m DSAA cells", b"DSAA\n3 3\n0 2e300\n0 2e300\n0 10\n1 2 3\n4 5 6\n7 8 9\n".to_vec(), "max_cell_m"),
        (
            "1e300 m ESRI cells",
            b"ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1e300\n1 2\n3 4\n".to_vec(),
            "max_cell_m",
        ),
        (
            "cells 1 m by 101 m",
            b"ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ndx 1\ndy 101\n1 2\n3 4\n".to_vec(),
            "max_cell_aspect",
        ),
        (
            "an extent of 12 000 km",
            b"ncols 200\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 60000\n"
                .iter()
                .chain(&[b'1', b' '].repeat(200))
                .copied()
                .collect(),
            "max_extent_m",
        ),
        ("a geographic GeoTIFF of 1e-9 degree cells", tiff(4, 4, 1e-9, true), "min_cell_m"),
    ];
    for (what, body, bound) in cases {
        let (status, _, body) = upload(&s, body).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{what}: {body}");
        assert_refused(&body, "invalid_terrain", bound);
    }
    // degrees are checked after projection: 0.001 degree cells are about 80 x 111 m
    let (status, _, body) = upload(&s, tiff(4, 4, 0.001, true)).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    // a synthetic spec's cell size has its own documented range (inside the bounds),
    // refused as the field it is
    for cell_m in [1e300, 0.001] {
        let spec = json!({"synthetic": {"cols": 10, "rows": 10, "cell_m": cell_m,
            "base": {"kind": "flat", "height_m": 0}}});
        let (status, body) = s.post_json("/v1/terrains", &spec).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "synthetic {cell_m}: {body}");
        assert_eq!(body["code"], "invalid_field", "{body}");
        assert_eq!(body["field"], "synthetic.cell_m", "{body}");
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_decompression_bomb_over_the_decode_budget_is_refused_by_name() {
    // (the ratio bound, which refuses such a file first, is off: this is the budget's test)
    let s = TestServer::start(|a| {
        a.limits.max_decode_bytes = 8 << 20;
        a.limits.max_decode_ratio = 0;
    })
    .await;
    // 1000 x 1000 cells decode to 16 MB of buffers from a few kB of deflate
    let bomb = tiff(1000, 1000, 30.0, false);
    assert!(bomb.len() < 100_000, "{} bytes", bomb.len());
    let (status, _, body) = upload(&s, bomb.clone()).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
    assert_refused(&body, "limit_exceeded", "max_decode_bytes");
    s.stop().await;
    // the same file fits a larger budget (and no bound on the ratio)
    let s = TestServer::start(|a| {
        a.limits.max_decode_bytes = 64 << 20;
        a.limits.max_decode_ratio = 0;
    })
    .await;
    let (status, _, body) = upload(&s, bomb).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    assert_eq!((body["cols"].as_u64(), body["rows"].as_u64()), (Some(1000), Some(1000)), "{body}");
    s.stop().await;
    // a body larger than the whole budget is refused before it is received
    let s = TestServer::start(|a| a.limits.max_decode_bytes = 16 << 10).await;
    let (status, _, body) = upload(&s, vec![b' '; 20_000]).await;
    assert_eq!(status, StatusCode::PAYLOAD_TOO_LARGE, "{body}");
    assert_refused(&body, "payload_too_large", "max_decode_bytes");
    s.stop().await;
}

/// A few kB of deflate declaring millions of cells is refused from its header by
/// `max_decode_ratio`, before anything is decompressed, within the decode budget;
/// real DEMs (the ridge fixtures, 8 to 14 decoded bytes per body byte) pass.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_upload_decoding_to_more_than_max_decode_ratio_times_its_body_is_refused() {
    let s = TestServer::start(|_| {}).await;
    let bomb = tiff(2000, 2000, 30.0, false);
    let decoded = 2000 * 2000 * 16u64;
    assert!(bomb.len() < 40_000 && decoded < s.state().cfg.limits.max_decode_bytes, "{} bytes", bomb.len());
    let before = s.state().decode_budget.available_bytes();
    let (status, _, body) = upload(&s, bomb.clone()).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
    assert_refused(&body, "limit_exceeded", "max_decode_ratio");
    let detail = body["detail"].as_str().unwrap();
    assert!(detail.contains(&format!("{decoded} bytes")), "the decoded size: {detail}");
    assert!(detail.contains(&format!("{}-byte body", bomb.len())), "the body size: {detail}");
    assert!(detail.contains("max_decode_ratio = 100 times"), "the default: {detail}");
    assert_eq!(s.state().decode_budget.available_bytes(), before, "nothing is held");
    let (_, list) = s.get("/v1/terrains").await;
    assert!(list["terrains"].as_array().unwrap().iter().all(|t| t["cols"] != 2000), "not stored: {list}");
    for fixture in ["ridge-utm.tif", "ridge-utm-int16.tif", "ridge-utm.asc"] {
        let bytes = std::fs::read(support::root().join("tests/fixtures/dem").join(fixture)).unwrap();
        let (status, _, body) = upload(&s, bytes).await;
        assert_eq!(status, StatusCode::CREATED, "{fixture}: {body}");
    }
    s.stop().await;
    // a server allowing a larger ratio takes the same file
    let s = TestServer::start(|a| a.limits.max_decode_ratio = 1_000_000).await;
    let (status, _, body) = upload(&s, bomb).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn uploads_beyond_the_shared_decode_budget_get_503_with_retry_after() {
    let s = TestServer::start(|a| a.limits.max_decode_bytes = 1 << 20).await;
    // upload A declares 700 kB and sends its body slowly: it holds that much budget
    let (tx, rx) = tokio::sync::mpsc::channel::<Vec<u8>>(4);
    let stream = futures_util::stream::unfold(rx, |mut rx| async move {
        rx.recv().await.map(|chunk| (Ok::<_, std::io::Error>(chunk), rx))
    });
    let held = s
        .client
        .post(s.url("/v1/terrains"))
        .header("content-length", "700000")
        .body(reqwest::Body::wrap_stream(stream))
        .send();
    let held = tokio::spawn(held);
    tx.send(b"ncols 1000\n".to_vec()).await.unwrap();
    // B needs 400 kB while A holds 700 kB of 1 MiB: refused once A's handler has started
    let mut refused = None;
    for _ in 0..50 {
        let (status, retry, body) = upload(&s, vec![b' '; 400_000]).await;
        if status == StatusCode::SERVICE_UNAVAILABLE {
            refused = Some((retry, body));
            break;
        }
        assert_eq!(status, StatusCode::UNSUPPORTED_MEDIA_TYPE, "{body}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let (retry, body) = refused.expect("B was never refused while A held the budget");
    assert_eq!(retry.as_deref(), Some("2"), "{body}");
    assert_refused(&body, "decode_budget_full", "max_decode_bytes");
    assert_eq!(body["status"], 503, "{body}");
    // A breaks off: its reservation is released and B goes through to the parser
    drop(tx);
    let _ = held.await;
    let (status, _, body) = upload(&s, vec![b' '; 400_000]).await;
    assert_eq!(status, StatusCode::UNSUPPORTED_MEDIA_TYPE, "{body}");
    s.stop().await;
}

fn temp_files(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".part"))
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn temporary_files_left_by_a_crash_are_removed_at_start_up() {
    let tmp = tempfile::tempdir().unwrap();
    let terrains = tmp.path().join("terrains");
    std::fs::create_dir_all(&terrains).unwrap();
    std::fs::write(terrains.join(".0123456789abcdef.part"), vec![7u8; 4096]).unwrap();
    std::fs::write(terrains.join("notes.txt"), b"not a temporary file").unwrap();
    let s = TestServer::start_in(tmp.path(), |_| {}).await;
    assert_eq!(temp_files(&terrains), Vec::<String>::new());
    assert!(terrains.join("notes.txt").exists(), "only temporary files are swept");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_upload_leaves_only_its_final_file() {
    let s = TestServer::start(|_| {}).await;
    let terrains = s.dir.join("terrains");
    let asc = b"ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 30\n1 2\n3 4\n".to_vec();
    let (status, _, body) = upload(&s, asc.clone()).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    // The bytes are kept under their SHA-256 (the terrain-bytes port's name).
    let digest = body["sha256"].as_str().unwrap();
    assert_eq!(std::fs::read(terrains.join(digest)).unwrap(), asc);
    let (status, _, body) = upload(&s, b"DSAA\n3 3\n0 1000\n0 0.000000001\n0 10\n1 2 3\n4 5 6\n7 8 9\n".to_vec()).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
    let spec = json!({"synthetic": {"cols": 10, "rows": 10, "cell_m": 30.0, "base": {"kind": "flat", "height_m": 0}}});
    let (status, body) = s.post_json("/v1/terrains", &spec).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    assert_eq!(temp_files(&terrains), Vec::<String>::new());
    assert_eq!(std::fs::read_dir(&terrains).unwrap().count(), 3, "demo, the upload and the synthetic one");
    s.stop().await;
}
