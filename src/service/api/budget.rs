//! The memory budget that concurrent terrain decodes share (`--max-decode-bytes`).
//!
//! A semaphore counted in KiB: an upload reserves its declared body size before
//! the body is received, then tops the reservation up to its estimated decode
//! footprint (the body plus [`crate::terrain::formats::decode_footprint`]) before
//! it is parsed, and holds it until the terrain is stored. A reservation that
//! cannot be had within [`WAIT`] is a 503 `decode_budget_full` with `Retry-After`;
//! one larger than the whole budget is refused by name. Before any of that,
//! [`check_decode_ratio`] bounds the decompression ratio (`--max-decode-ratio`): a
//! small body whose header declares a huge decoded grid is refused outright.

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use crate::service::api::error::{ApiError, Code};

/// How long a reservation waits for budget held by other decodes.
pub const WAIT: Duration = Duration::from_secs(1);

/// Seconds a client is told to wait before retrying.
const RETRY_AFTER_S: u64 = 2;

/// The budget.
#[derive(Debug)]
pub struct DecodeBudget {
    semaphore: Arc<Semaphore>,
    max_bytes: u64,
    total_kib: u64,
}

/// What one request holds; released when dropped.
#[derive(Debug, Default)]
pub struct DecodeReservation {
    permit: Option<OwnedSemaphorePermit>,
}

impl DecodeReservation {
    /// KiB held.
    fn kib(&self) -> u64 {
        self.permit.as_ref().map_or(0, |p| p.num_permits() as u64)
    }
}

fn kib_of(bytes: u64) -> u64 {
    bytes.div_ceil(1024)
}

impl DecodeBudget {
    /// A budget of `max_bytes` (at least 1 KiB).
    pub fn new(max_bytes: u64) -> DecodeBudget {
        let total_kib = kib_of(max_bytes).clamp(1, u64::from(u32::MAX).min(Semaphore::MAX_PERMITS as u64));
        DecodeBudget { semaphore: Arc::new(Semaphore::new(total_kib as usize)), max_bytes, total_kib }
    }

    /// Bytes not reserved by anyone now.
    pub fn available_bytes(&self) -> u64 {
        self.semaphore.available_permits() as u64 * 1024
    }

    /// Grows `held` to cover `bytes` in all, waiting up to [`WAIT`] for budget that
    /// others hold. `too_large` is the code when `bytes` exceeds the whole budget.
    ///
    /// # Errors
    /// `too_large` naming `max_decode_bytes` when `bytes` exceeds the budget;
    /// [`Code::DecodeBudgetFull`] (503, `Retry-After`) when it is not free in time.
    pub async fn reserve(&self, held: &mut DecodeReservation, bytes: u64, too_large: Code) -> Result<(), ApiError> {
        let need = kib_of(bytes);
        if need > self.total_kib {
            return Err(ApiError::new(
                too_large,
                format!(
                    "decoding this terrain needs about {bytes} bytes of memory, more than max_decode_bytes ({})",
                    self.max_bytes
                ),
            )
            .limit("max_decode_bytes"));
        }
        let more = need.saturating_sub(held.kib());
        if more == 0 {
            return Ok(());
        }
        let more = u32::try_from(more).unwrap_or(u32::MAX);
        let acquired = tokio::time::timeout(WAIT, self.semaphore.clone().acquire_many_owned(more)).await;
        let permit = match acquired {
            Ok(Ok(p)) => p,
            Ok(Err(_)) | Err(_) => return Err(self.busy()),
        };
        match &mut held.permit {
            Some(p) => p.merge(permit),
            None => held.permit = Some(permit),
        }
        Ok(())
    }

    fn busy(&self) -> ApiError {
        ApiError::new(
            Code::DecodeBudgetFull,
            format!(
                "terrain decodes in progress hold the memory budget (max_decode_bytes = {}); retry later",
                self.max_bytes
            ),
        )
        .limit("max_decode_bytes")
        .retry_after(RETRY_AFTER_S)
    }
}

/// Refuses an upload whose decoded buffers (`decoded` bytes, estimated from its
/// header before anything is decompressed) would exceed `max_ratio` times its body
/// of `body` bytes: a 467 KB deflate GeoTIFF declaring 120 M cells would cost 1.9 GB.
/// A `max_ratio` of 0 turns the check off.
///
/// # Errors
/// [`Code::LimitExceeded`] naming `max_decode_ratio`, with both numbers.
pub fn check_decode_ratio(decoded: u64, body: u64, max_ratio: u64) -> Result<(), ApiError> {
    let allowed = body.saturating_mul(max_ratio);
    if max_ratio == 0 || decoded <= allowed {
        return Ok(());
    }
    let ratio = decoded as f64 / body.max(1) as f64;
    Err(ApiError::new(
        Code::LimitExceeded,
        format!(
            "the file's header declares a grid whose decoded buffers need about {decoded} bytes, {ratio:.0} times \
             its {body}-byte body: more than max_decode_ratio = {max_ratio} times the body ({allowed} bytes). \
             A DEM that compresses so far is mostly one value: crop it, or raise --max-decode-ratio"
        ),
    )
    .limit("max_decode_ratio"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_decode_ratio_bounds_decoded_bytes_per_body_byte() {
        assert!(check_decode_ratio(100 * 1000, 1000, 100).is_ok());
        assert!(check_decode_ratio(0, 0, 100).is_ok());
        let e = check_decode_ratio(100 * 1000 + 1, 1000, 100).unwrap_err();
        assert_eq!((e.failure.code, e.failure.limit.as_deref()), (Code::LimitExceeded, Some("max_decode_ratio")));
        assert!(e.failure.detail.contains("100001 bytes") && e.failure.detail.contains("1000-byte body"), "{e:?}");
        assert!(e.failure.detail.contains("max_decode_ratio = 100 times the body (100000 bytes)"), "{e:?}");
        // 120 M cells of 16 bytes from a 467 KB body: refused at the default, allowed when off.
        assert!(check_decode_ratio(1_920_000_000, 467_000, 100).is_err());
        assert!(check_decode_ratio(1_920_000_000, 467_000, 0).is_ok());
        assert!(check_decode_ratio(u64::MAX, u64::MAX, u64::MAX).is_ok());
    }

    #[tokio::test]
    async fn reservations_share_the_budget_and_release_on_drop() {
        let budget = DecodeBudget::new(10 * 1024);
        let mut a = DecodeReservation::default();
        budget.reserve(&mut a, 4 * 1024, Code::PayloadTooLarge).await.unwrap();
        budget.reserve(&mut a, 6 * 1024, Code::LimitExceeded).await.unwrap();
        assert_eq!(budget.available_bytes(), 4 * 1024);
        let mut b = DecodeReservation::default();
        let e = budget.reserve(&mut b, 5 * 1024, Code::LimitExceeded).await.unwrap_err();
        assert_eq!(
            (e.failure.code, e.retry_after, e.failure.limit.as_deref()),
            (Code::DecodeBudgetFull, Some(2), Some("max_decode_bytes"))
        );
        drop(a);
        budget.reserve(&mut b, 5 * 1024, Code::LimitExceeded).await.unwrap();
        let e = budget.reserve(&mut b, 11 * 1024, Code::LimitExceeded).await.unwrap_err();
        assert_eq!((e.failure.code, e.failure.limit.as_deref()), (Code::LimitExceeded, Some("max_decode_bytes")));
    }
}
