//! The chunked reader against the whole-image decode it replaced (the `tiff`
//! crate's `read_image`, flipped), bit for bit, on every GeoTIFF fixture and on
//! stripped and tiled files with partial last strips and edge tiles, compressed
//! and predicted; and the GeoKeys.

use std::io::Cursor;

use tiff::decoder::DecodingResult;
use tiff::encoder::{Compression, DeflateLevel, TiffEncoder, colortype};
use tiff::tags::{Predictor, Tag};

use super::*;

/// The old path: `read_image` into one buffer, flipped and widened to `f64`.
fn south_first(image: DecodingResult, width: usize, nodata: Option<f64>, float32: bool) -> Vec<f64> {
    fn rows_of<T: Copy>(v: &[T], width: usize, nodata: Option<f64>, f: impl Fn(T) -> f64) -> Vec<f64> {
        let mut out = Vec::with_capacity(v.len());
        for north in v.chunks(width.max(1)).rev() {
            out.extend(north.iter().map(|&x| f(x)).map(|h| if Some(h) == nodata { f64::NAN } else { h }));
        }
        out
    }
    let nodata = nodata.map(|v| if float32 { f64::from(v as f32) } else { v });
    match image {
        DecodingResult::U8(v) => rows_of(&v, width, nodata, f64::from),
        DecodingResult::U16(v) => rows_of(&v, width, nodata, f64::from),
        DecodingResult::U32(v) => rows_of(&v, width, nodata, f64::from),
        DecodingResult::U64(v) => rows_of(&v, width, nodata, |x| x as f64),
        DecodingResult::I8(v) => rows_of(&v, width, nodata, f64::from),
        DecodingResult::I16(v) => rows_of(&v, width, nodata, f64::from),
        DecodingResult::I32(v) => rows_of(&v, width, nodata, f64::from),
        DecodingResult::I64(v) => rows_of(&v, width, nodata, |x| x as f64),
        DecodingResult::F16(v) => rows_of(&v, width, nodata, |x| x.to_f64()),
        DecodingResult::F32(v) => rows_of(&v, width, nodata, f64::from),
        DecodingResult::F64(v) => rows_of(&v, width, nodata, |x| x),
    }
}

fn sample_count(r: &DecodingResult) -> usize {
    match r {
        DecodingResult::U8(v) => v.len(),
        DecodingResult::U16(v) => v.len(),
        DecodingResult::U32(v) => v.len(),
        DecodingResult::U64(v) => v.len(),
        DecodingResult::I8(v) => v.len(),
        DecodingResult::I16(v) => v.len(),
        DecodingResult::I32(v) => v.len(),
        DecodingResult::I64(v) => v.len(),
        DecodingResult::F16(v) => v.len(),
        DecodingResult::F32(v) => v.len(),
        DecodingResult::F64(v) => v.len(),
    }
}

/// The reader as it was before the chunked decode (the same checks in the same
/// order, the whole image through `read_image`).
fn reference_read(bytes: &[u8], limits: &ReadLimits) -> Result<(Grid, Option<TerrainCrs>), FormatError> {
    if let Some((w, h)) = prescan_dimensions(bytes) {
        Grid::check_size(w, h, limits.max_cells)?;
    }
    let decode = || -> Result<(Raw, Option<String>), FormatError> {
        let mut lim = Limits::default();
        let budget = usize::try_from(limits.max_cells.saturating_mul(8)).unwrap_or(usize::MAX);
        lim.decoding_buffer_size = budget.max(1 << 16);
        lim.intermediate_buffer_size = budget.max(1 << 16);
        let mut d = Decoder::new(Cursor::new(bytes)).map_err(tiff_error)?.with_limits(lim);
        let (w, h) = d.dimensions().map_err(tiff_error)?;
        Grid::check_size(u64::from(w), u64::from(h), limits.max_cells)?;
        match d.colortype().map_err(tiff_error)? {
            ColorType::Gray(_) | ColorType::Multiband { num_samples: 1, .. } => {}
            ColorType::Multiband { num_samples, .. } => {
                return Err(unsupported(format!("the image has {num_samples} bands; a height raster has exactly one")));
            }
            other => return Err(unsupported(format!("the image is {other:?}; a height raster is a single grey band"))),
        }
        let pixel_scale = f64_tag(&mut d, Tag::ModelPixelScaleTag)?;
        let tiepoint = f64_tag(&mut d, Tag::ModelTiepointTag)?;
        let transform = f64_tag(&mut d, Tag::ModelTransformationTag)?;
        let geokeys = match d.find_tag(Tag::GeoKeyDirectoryTag).map_err(tiff_error)? {
            Some(v) => v.into_u16_vec().map_err(tiff_error)?,
            None => Vec::new(),
        };
        let nodata = match d.find_tag(Tag::GdalNodata).map_err(tiff_error)? {
            Some(v) => Some(v.into_string().map_err(tiff_error)?),
            None => None,
        };
        let image = d.read_image().map_err(tiff_error)?;
        let float32 = matches!(image, DecodingResult::F32(_));
        let (width, height) = (w as usize, h as usize);
        if sample_count(&image) != width * height {
            return Err(FormatError::Malformed {
                format: FORMAT,
                message: format!("decoded {} samples for a {width} x {height} image", sample_count(&image)),
            });
        }
        let nd = parse_nodata(nodata.as_deref()).ok().flatten();
        let heights = south_first(image, width, nd, float32);
        let raw = Raw { width, height, heights, pixel_scale, tiepoint, transform, geokeys, bad_nodata: None };
        Ok((raw, nodata))
    };
    let (raw, nodata) = catch_unwind(AssertUnwindSafe(decode)).map_err(|_| FormatError::Malformed {
        format: FORMAT,
        message: "the TIFF decoder could not make sense of the file".into(),
    })??;
    let (sx, sy, ulx, uly) = placement(&raw)?;
    let crs = file_crs(&raw.geokeys)?;
    parse_nodata(nodata.as_deref())?;
    let lower_left = Point2::new(ulx, uly - raw.height as f64 * sy);
    Ok((Grid::new(raw.width, raw.height, sx, sy, lower_left, raw.heights)?, crs))
}

/// `read` and [`reference_read`] agree: the same grid, height for height bit for
/// bit (no-data `NaN` included), or the same error.
fn agrees(bytes: &[u8], limits: &ReadLimits, what: &str) -> bool {
    match (read(bytes, limits), reference_read(bytes, limits)) {
        (Ok((a, ca)), Ok((b, cb))) => {
            assert_eq!(
                (a.cols(), a.rows(), a.dx(), a.dy(), a.origin()),
                (b.cols(), b.rows(), b.dx(), b.dy(), b.origin()),
                "{what}"
            );
            assert_eq!(ca, cb, "{what}: crs");
            let bits = |g: &Grid| g.heights().iter().map(|h| h.to_bits()).collect::<Vec<_>>();
            assert!(bits(&a) == bits(&b), "{what}: the heights differ");
            true
        }
        (Err(a), Err(b)) => {
            assert_eq!(a, b, "{what}: not the same refusal");
            false
        }
        (a, b) => panic!("{what}: chunked {:?} but whole-image {:?}", a.map(|_| ()), b.map(|_| ())),
    }
}

/// Every GeoTIFF of tests/fixtures/dem (the core reads no files: compiled in).
fn fixtures() -> Vec<(&'static str, &'static [u8])> {
    macro_rules! fixture {
        ($name:literal) => {
            ($name, &include_bytes!(concat!("../../../../tests/fixtures/dem/", $name))[..])
        };
    }
    vec![
        fixture!("ridge-ncspcs-ftus.tif"),
        fixture!("ridge-utm-int16.tif"),
        fixture!("ridge-utm.tif"),
        fixture!("ridge-utm33s.tif"),
        fixture!("ridge-wgs84.tif"),
    ]
}

/// Georeference tags for a generated file: 10 m cells, upper-left at (1000, 2000).
fn georef(dir: &mut tiff::encoder::DirectoryEncoder<'_, &mut Cursor<Vec<u8>>, tiff::encoder::TiffKindStandard>) {
    dir.write_tag(Tag::ModelPixelScaleTag, &[10.0, 10.0, 0.0][..]).unwrap();
    dir.write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, 1000.0, 2000.0, 0.0][..]).unwrap();
    dir.write_tag(Tag::GdalNodata, "7").unwrap();
}

/// A stripped file written by the `tiff` encoder: `rows_per_strip` rows a strip.
fn stripped<C: colortype::ColorType>(
    w: u32,
    h: u32,
    rps: u32,
    data: &[C::Inner],
    comp: Compression,
    pred: Predictor,
) -> Vec<u8>
where
    [C::Inner]: tiff::encoder::TiffValue,
{
    let mut out = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut out).unwrap().with_compression(comp).with_predictor(pred);
    let mut img = enc.new_image::<C>(w, h).unwrap();
    img.rows_per_strip(rps).unwrap();
    georef(img.encoder());
    img.write_data(data).unwrap();
    out.into_inner()
}

/// One IFD entry: tag, type, count and the value's little-endian bytes.
type Entry = (u16, u16, u32, Vec<u8>);

/// A classic little-endian TIFF of `chunks` (already encoded) and `entries`
/// (sorted by tag), `offsets_tag`/`counts_tag` filled in with the chunks'.
fn assemble(chunks: &[Vec<u8>], mut entries: Vec<Entry>, offsets_tag: u16, counts_tag: u16) -> Vec<u8> {
    let mut out = b"II*\0\0\0\0\0".to_vec();
    let (mut offsets, mut counts) = (Vec::new(), Vec::new());
    for c in chunks {
        offsets.extend((out.len() as u32).to_le_bytes());
        counts.extend((c.len() as u32).to_le_bytes());
        out.extend(c);
    }
    let n = chunks.len() as u32;
    entries.push((offsets_tag, 4, n, offsets));
    entries.push((counts_tag, 4, n, counts));
    entries.sort_by_key(|e| e.0);
    if out.len() % 2 == 1 {
        out.push(0);
    }
    let ifd = out.len();
    out[4..8].copy_from_slice(&(ifd as u32).to_le_bytes());
    let mut extra = ifd + 2 + 12 * entries.len() + 4;
    let mut tail: Vec<u8> = Vec::new();
    out.extend((entries.len() as u16).to_le_bytes());
    for (tag, ty, count, bytes) in &entries {
        out.extend(tag.to_le_bytes());
        out.extend(ty.to_le_bytes());
        out.extend(count.to_le_bytes());
        if bytes.len() <= 4 {
            let mut v = bytes.clone();
            v.resize(4, 0);
            out.extend(v);
        } else {
            out.extend((extra as u32).to_le_bytes());
            tail.extend(bytes);
            extra += bytes.len();
        }
    }
    out.extend(0u32.to_le_bytes());
    out.extend(tail);
    out
}

/// How a hand-made file stores its samples.
#[derive(Clone, Copy)]
struct Coding {
    bits: u16,
    /// `SampleFormat`: 1 unsigned, 2 signed, 3 float.
    format: u16,
    deflate: bool,
    /// Horizontal differencing (16-bit samples only).
    predictor: bool,
}

/// A tiled file (the encoder writes strips only): `tile` x `tile` tiles, those on
/// the east and south edges padded past the image (with `sample`'s values there:
/// junk the reader must drop). `sample(col, row)` gives a sample's bytes, row 0
/// north.
fn tiled(w: usize, h: usize, tile: usize, c: Coding, sample: impl Fn(usize, usize) -> Vec<u8>) -> Vec<u8> {
    let mut chunks = Vec::new();
    for ty in 0..h.div_ceil(tile) {
        for tx in 0..w.div_ceil(tile) {
            let mut raw = Vec::new();
            for j in 0..tile {
                let row: Vec<u8> = (0..tile).flat_map(|i| sample(tx * tile + i, ty * tile + j)).collect();
                if c.predictor {
                    let v: Vec<u16> = row.chunks(2).map(|b| u16::from_le_bytes([b[0], b[1]])).collect();
                    raw.extend(
                        (0..v.len())
                            .flat_map(|i| if i == 0 { v[0] } else { v[i].wrapping_sub(v[i - 1]) }.to_le_bytes()),
                    );
                } else {
                    raw.extend(row);
                }
            }
            if c.deflate {
                use std::io::Write;
                let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
                z.write_all(&raw).unwrap();
                raw = z.finish().unwrap();
            }
            chunks.push(raw);
        }
    }
    let short = |tag: u16, v: u16| (tag, 3u16, 1u32, v.to_le_bytes().to_vec());
    let long = |tag: u16, v: u32| (tag, 4u16, 1u32, v.to_le_bytes().to_vec());
    let doubles = |tag: u16, v: &[f64]| (tag, 12u16, v.len() as u32, v.iter().flat_map(|x| x.to_le_bytes()).collect());
    let entries = vec![
        long(256, w as u32),
        long(257, h as u32),
        short(258, c.bits),
        short(259, if c.deflate { 8 } else { 1 }),
        short(262, 1),
        short(277, 1),
        short(317, if c.predictor { 2 } else { 1 }),
        long(322, tile as u32),
        long(323, tile as u32),
        short(339, c.format),
        doubles(33550, &[10.0, 10.0, 0.0]),
        doubles(33922, &[0.0, 0.0, 0.0, 1000.0, 2000.0, 0.0]),
        (42113, 2, 2, b"7\0".to_vec()),
    ];
    assemble(&chunks, entries, 324, 325)
}

/// A height at `(col, row)` (row 0 north) with no-data (7) and `NaN` cells.
fn height(col: usize, row: usize) -> f64 {
    match (col * 7 + row * 13) % 23 {
        0 => 7.0,
        1 => f64::NAN,
        k => (col * 31 + row * 17) as f64 * 0.37 - k as f64,
    }
}

fn f32s(w: usize, h: usize) -> Vec<f32> {
    (0..w * h).map(|i| height(i % w, i / w) as f32).collect()
}

fn i16s(w: usize, h: usize) -> Vec<i16> {
    (0..w * h).map(|i| (height(i % w, i / w) * 40.0) as i16).collect()
}

#[test]
fn every_geotiff_fixture_reads_as_the_whole_image_decode_did() {
    let all = fixtures();
    assert!(all.len() >= 5, "{} GeoTIFF fixtures", all.len());
    for (name, bytes) in all {
        assert!(agrees(bytes, &ReadLimits::default(), name), "{name} reads");
    }
}

#[test]
fn partial_last_strips_of_every_sample_type_read_bit_for_bit() {
    let (w, h) = (13, 10);
    let lim = ReadLimits::default();
    let none = (Compression::Uncompressed, Predictor::None);
    let lzw = (Compression::Lzw, Predictor::Horizontal);
    let deflate = (Compression::Deflate(DeflateLevel::default()), Predictor::Horizontal);
    for rps in [1, 3, 4, 7, 10, 64] {
        let what = |t: &str| format!("{t}, {rps} rows a strip");
        let f = f32s(w, h);
        // (the encoder's horizontal predictor is for integers)
        for c in [none.0, lzw.0, deflate.0] {
            assert!(agrees(
                &stripped::<colortype::Gray32Float>(13, 10, rps, &f, c, Predictor::None),
                &lim,
                &what("f32")
            ));
        }
        let f64s: Vec<f64> = f.iter().map(|&v| f64::from(v) * 1.5).collect();
        assert!(agrees(&stripped::<colortype::Gray64Float>(13, 10, rps, &f64s, none.0, none.1), &lim, &what("f64")));
        let i = i16s(w, h);
        for (c, p) in [none, lzw, deflate] {
            assert!(agrees(&stripped::<colortype::GrayI16>(13, 10, rps, &i, c, p), &lim, &what("i16")));
        }
        let u8s: Vec<u8> = i.iter().map(|&v| v as u8).collect();
        assert!(agrees(&stripped::<colortype::Gray8>(13, 10, rps, &u8s, lzw.0, lzw.1), &lim, &what("u8")));
        let u32s: Vec<u32> = i.iter().map(|&v| v as u32).collect();
        assert!(agrees(&stripped::<colortype::Gray32>(13, 10, rps, &u32s, deflate.0, none.1), &lim, &what("u32")));
        let i64s: Vec<i64> = i.iter().map(|&v| i64::from(v) * 1000).collect();
        assert!(agrees(&stripped::<colortype::GrayI64>(13, 10, rps, &i64s, none.0, none.1), &lim, &what("i64")));
    }
}

#[test]
fn edge_tiles_and_tiles_larger_than_the_image_read_bit_for_bit() {
    let lim = ReadLimits::default();
    let float = |c: usize, r: usize| (height(c, r) as f32).to_le_bytes().to_vec();
    let int = |c: usize, r: usize| ((height(c, r) * 40.0) as i16).to_le_bytes().to_vec();
    let f32_plain = Coding { bits: 32, format: 3, deflate: false, predictor: false };
    let f32_deflate = Coding { deflate: true, ..f32_plain };
    let i16_predicted = Coding { bits: 16, format: 2, deflate: true, predictor: true };
    for (w, h, tile) in [(37, 23, 16), (32, 32, 16), (37, 23, 48), (5, 40, 16), (40, 5, 16)] {
        let what = |t: &str| format!("{t}, {w} x {h} in {tile}-cell tiles");
        assert!(agrees(&tiled(w, h, tile, f32_plain, float), &lim, &what("f32")));
        assert!(agrees(&tiled(w, h, tile, f32_deflate, float), &lim, &what("f32 deflate")));
        assert!(agrees(&tiled(w, h, tile, i16_predicted, int), &lim, &what("i16 deflate predicted")));
    }
    // The reader keeps the image's cells and drops the edge tiles' padding.
    let (g, _) = read(&tiled(37, 23, 16, f32_plain, float), &lim).unwrap();
    assert_eq!((g.cols(), g.rows()), (37, 23));
    assert_eq!(g.get(36, 0).map(|z| z as f32), Some(height(36, 22) as f32).filter(|z| *z != 7.0 && !z.is_nan()));
}

#[test]
fn many_bands_on_many_threads_read_bit_for_bit() {
    let (w, h) = (301, 203);
    let lim = ReadLimits::default();
    let f = f32s(w, h);
    for rps in [1, 2, 5] {
        let bytes = stripped::<colortype::Gray32Float>(301, 203, rps, &f, Compression::Uncompressed, Predictor::None);
        assert!(agrees(&bytes, &lim, &format!("{rps} rows a strip")));
    }
    let float = |c: usize, r: usize| (height(c, r) as f32).to_le_bytes().to_vec();
    let coding = Coding { bits: 32, format: 3, deflate: true, predictor: false };
    assert!(agrees(&tiled(w, h, 16, coding, float), &lim, "16-cell tiles"));
}

#[test]
fn damaged_files_are_refused_as_the_whole_image_decode_refused_them() {
    let lim = ReadLimits::default();
    let i = i16s(29, 31);
    let lzw = stripped::<colortype::GrayI16>(29, 31, 3, &i, Compression::Lzw, Predictor::Horizontal);
    let int = |c: usize, r: usize| ((height(c, r) * 40.0) as i16).to_le_bytes().to_vec();
    let tiles = tiled(29, 31, 16, Coding { bits: 16, format: 2, deflate: true, predictor: true }, int);
    let plain =
        stripped::<colortype::Gray32Float>(29, 31, 4, &f32s(29, 31), Compression::Uncompressed, Predictor::None);
    for (name, bytes) in [("lzw strips", &lzw), ("deflate tiles", &tiles), ("plain strips", &plain)] {
        let mut refused = 0;
        for k in 1..40 {
            let cut = bytes.len() * k / 40;
            refused += usize::from(!agrees(&bytes[..cut], &lim, &format!("{name} cut at {cut}")));
            // Garbage in one chunk, then in two (the first in the image's order is reported).
            let mut bad = bytes.clone();
            bad[cut] ^= 0x5a;
            bad[cut / 2] ^= 0xa5;
            agrees(&bad, &lim, &format!("{name} damaged at {cut}"));
        }
        assert!(refused >= 30, "{name}: {refused} cuts refused");
    }
    // A cell limit below the image's is refused before the decode.
    assert!(!agrees(&plain, &ReadLimits { max_cells: 100 }, "over the cell limit"));
}

#[test]
fn a_bad_no_data_is_named_after_the_georeference_as_before() {
    let mut bytes = tiled(3, 2, 16, Coding { bits: 32, format: 3, deflate: false, predictor: false }, |c, r| {
        (height(c, r) as f32).to_le_bytes().to_vec()
    });
    let at = bytes.windows(2).rposition(|w| w == b"7\0").unwrap();
    bytes[at] = b'x';
    let e = read(&bytes, &ReadLimits::default()).unwrap_err();
    assert!(e.to_string().contains("GDAL_NODATA"), "{e}");
    assert!(!agrees(&bytes, &ReadLimits::default(), "bad no-data"));
}

/// A GeoKey directory of short keys.
fn keys(entries: &[(u16, u16)]) -> Vec<u16> {
    let mut k = vec![1, 1, 0, entries.len() as u16];
    for &(id, v) in entries {
        k.extend([id, 0, 1, v]);
    }
    k
}

#[test]
fn the_geokeys_name_the_crs_and_its_units() {
    assert_eq!(file_crs(&keys(&[(1024, 1), (1025, 1)])), Ok(None));
    let utm = file_crs(&keys(&[(1024, 1), (3072, 32616)])).unwrap().unwrap();
    assert_eq!((utm.name(), utm.linear_unit), ("EPSG:32616".to_string(), LengthUnit::Metre));
    let feet = file_crs(&keys(&[(1024, 1), (3072, 32616), (3076, 9002), (4096, 5703), (4099, 9003)]));
    let feet = feet.unwrap().unwrap();
    assert_eq!((feet.linear_unit, feet.height_unit), (LengthUnit::Foot, LengthUnit::UsSurveyFoot));
    assert_eq!(feet.vertical, Some(5703));
    let geo = file_crs(&keys(&[(1024, 2), (2048, 4326)])).unwrap().unwrap();
    assert!(geo.geographic);
}

#[test]
fn user_defined_or_unknown_crs_are_named_never_guessed() {
    let e = file_crs(&keys(&[(1024, 1), (3072, 32767)])).unwrap_err();
    assert!(e.to_string().contains("ProjectedCSTypeGeoKey (3072)"), "{e}");
    assert_eq!(file_crs(&keys(&[(1024, 1), (3072, 9999)])), Err(CrsError::UnknownCode(9999)));
    assert_eq!(file_crs(&keys(&[(1024, 2)])), Err(CrsError::NoGeographicCode));
    let e = file_crs(&keys(&[(1024, 1), (3072, 32616), (3076, 9036)])).unwrap_err();
    assert!(e.to_string().contains("ProjLinearUnitsGeoKey (3076)") && e.to_string().contains("9036"), "{e}");
    assert!(matches!(file_crs(&keys(&[(3072, 32616), (4096, 32767)])), Err(CrsError::UserDefined { .. })));
    assert_eq!(file_crs(&keys(&[(3072, 32616), (4096, 4444)])), Err(CrsError::UnknownVertical(4444)));
}
