//! A GeoTIFF's samples decoded chunk by chunk (strip by strip or tile by tile)
//! straight into the grid's `f64` heights, south row first: no whole-image buffer
//! of the file's samples is ever held (only one decoded chunk per thread).
//!
//! The image is cut into bands of `chunk height` TIFF rows (one strip, or one row
//! of tiles); a band's rows are a contiguous run of the south-first heights, so
//! the bands are decoded on rayon's threads, each with its own decoder over the
//! same bytes, into disjoint parts of the heights. Every chunk goes through the
//! `tiff` crate's own `read_chunk` (its compressions, predictors, byte orders and
//! limits), so the heights are bit for bit those of `read_image` flipped.

use std::io::Cursor;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use tiff::TiffError;
use tiff::decoder::{Decoder, DecodingResult, DecodingSampleType, Limits};

/// The decoder of a GeoTIFF over its bytes (the first image).
pub(super) type TiffDecoder<'a> = Decoder<Cursor<&'a [u8]>>;

/// What the chunked decode found wrong besides the decoder's own errors.
#[derive(Debug)]
pub(super) enum ChunkError {
    /// The decoder failed.
    Tiff(TiffError),
    /// The whole image would decode to `samples` samples, not `width * height`.
    SampleCount(usize),
    /// A thread could not open the decoder the reader had opened (never for the
    /// same bytes; the decoder's message).
    Reopen(String),
}

impl From<TiffError> for ChunkError {
    fn from(e: TiffError) -> ChunkError {
        ChunkError::Tiff(e)
    }
}

/// Bytes of one decoded sample.
fn sample_bytes(t: DecodingSampleType) -> usize {
    match t {
        DecodingSampleType::U8 | DecodingSampleType::I8 => 1,
        DecodingSampleType::U16 | DecodingSampleType::I16 | DecodingSampleType::F16 => 2,
        DecodingSampleType::U32 | DecodingSampleType::I32 | DecodingSampleType::F32 => 4,
        DecodingSampleType::U64 | DecodingSampleType::I64 | DecodingSampleType::F64 => 8,
    }
}

/// The checks `read_image` makes on the whole image before it decodes: its layout
/// (e.g. tiles misaligned at sub-byte depths are refused), its buffer within the
/// decoding limit, and (as the reader then checked) `width * height` samples.
fn check_whole_image(d: &mut TiffDecoder<'_>, lim: &Limits, cells: usize) -> Result<(), ChunkError> {
    let layout = d.image_buffer_layout()?;
    if layout.len > lim.decoding_buffer_size {
        return Err(TiffError::LimitsExceeded.into());
    }
    if let Some(t) = layout.sample_type {
        let samples = layout.len / sample_bytes(t);
        if samples != cells {
            return Err(ChunkError::SampleCount(samples));
        }
    }
    Ok(())
}

/// Writes a decoded chunk (`cw` x `ch` samples, TIFF rows north first) into its
/// band of heights (`width` wide, south row first, the band's northmost row last),
/// at column `col`; `NaN` where a height equals `nodata` (compared as the samples'
/// type holds it: `f32` no-data is rounded to `f32`).
fn put(chunk: &DecodingResult, band: &mut [f64], width: usize, col: usize, cw: usize, nodata: Option<f64>) {
    fn rows<T: Copy>(
        v: &[T],
        band: &mut [f64],
        width: usize,
        col: usize,
        cw: usize,
        nd: Option<f64>,
        f: impl Fn(T) -> f64,
    ) {
        let rows = band.len() / width;
        for (j, line) in v.chunks_exact(cw).take(rows).enumerate() {
            let at = (rows - 1 - j) * width + col;
            for (z, &x) in band[at..at + cw].iter_mut().zip(line) {
                let h = f(x);
                *z = if Some(h) == nd { f64::NAN } else { h };
            }
        }
    }
    let (b, w, c, n) = (band, width, col, cw);
    match chunk {
        DecodingResult::U8(v) => rows(v, b, w, c, n, nodata, f64::from),
        DecodingResult::U16(v) => rows(v, b, w, c, n, nodata, f64::from),
        DecodingResult::U32(v) => rows(v, b, w, c, n, nodata, f64::from),
        DecodingResult::U64(v) => rows(v, b, w, c, n, nodata, |x| x as f64),
        DecodingResult::I8(v) => rows(v, b, w, c, n, nodata, f64::from),
        DecodingResult::I16(v) => rows(v, b, w, c, n, nodata, f64::from),
        DecodingResult::I32(v) => rows(v, b, w, c, n, nodata, f64::from),
        DecodingResult::I64(v) => rows(v, b, w, c, n, nodata, |x| x as f64),
        DecodingResult::F16(v) => rows(v, b, w, c, n, nodata, |x| x.to_f64()),
        DecodingResult::F32(v) => rows(v, b, w, c, n, nodata.map(|v| f64::from(v as f32)), f64::from),
        DecodingResult::F64(v) => rows(v, b, w, c, n, nodata, |x| x),
    }
}

/// Decodes band `b` (its `across` chunks, west to east) into `band`.
fn decode_band(
    d: &mut TiffDecoder<'_>,
    b: usize,
    across: usize,
    band: &mut [f64],
    width: usize,
    nodata: Option<f64>,
) -> Result<(), ChunkError> {
    let chunk_w = d.chunk_dimensions().0 as usize;
    for x in 0..across {
        let index = u32::try_from(b * across + x).map_err(|_| TiffError::LimitsExceeded)?;
        let chunk = d.read_chunk(index)?;
        let cw = d.chunk_data_dimensions(index).0 as usize;
        put(&chunk, band, width, x * chunk_w, cw, nodata);
    }
    Ok(())
}

/// Decodes the image of `d` (`width` x `height`, already checked against the cell
/// limit) into heights, south row first, `NaN` where a sample equals `nodata`.
/// The bands are decoded on rayon's threads, each thread opening its own decoder
/// over `bytes` with the limits `lim` (those of `d`).
///
/// # Errors
/// The decoder's error for the first failing chunk in the image's order (as
/// `read_image` reports it), [`ChunkError::SampleCount`] when the image does not
/// decode to one sample per cell.
pub(super) fn south_first_heights(
    bytes: &[u8],
    d: &mut TiffDecoder<'_>,
    lim: &Limits,
    (width, height): (usize, usize),
    nodata: Option<f64>,
) -> Result<Vec<f64>, ChunkError> {
    check_whole_image(d, lim, width.saturating_mul(height))?;
    let (chunk_w, chunk_h) = d.chunk_dimensions();
    let across = width.div_ceil((chunk_w as usize).max(1));
    let band_rows = (chunk_h as usize).clamp(1, height.max(1));
    let bands = height.div_ceil(band_rows);
    let mut heights = vec![0.0; width * height];
    // Band b holds TIFF rows b * band_rows.. (north first): the south-first heights
    // hold the last band first.
    let mut parts = Vec::with_capacity(bands);
    let mut rest = &mut heights[..];
    for b in (0..bands).rev() {
        let rows = (height - b * band_rows).min(band_rows);
        let (part, tail) = std::mem::take(&mut rest).split_at_mut(rows * width);
        parts.push((b, part));
        rest = tail;
    }
    // The error reported is the first band's in the image's order, as a decode
    // row by row reports it; the bands after a failed one are skipped.
    let failed = AtomicUsize::new(usize::MAX);
    let open = || Decoder::new(Cursor::new(bytes)).map(|d| d.with_limits(lim.clone())).map_err(|e| e.to_string());
    let first_error = parts
        .into_par_iter()
        .map_init(open, |dec, (b, part)| {
            if b > failed.load(Ordering::Relaxed) {
                return None;
            }
            let r = match dec {
                Ok(d) => decode_band(d, b, across, part, width, nodata),
                Err(e) => Err(ChunkError::Reopen(e.clone())),
            };
            let e = r.err()?;
            failed.fetch_min(b, Ordering::Relaxed);
            Some((b, e))
        })
        .flatten()
        .min_by_key(|(b, _)| *b);
    if let Some((_, e)) = first_error {
        return Err(e);
    }
    Ok(heights)
}
