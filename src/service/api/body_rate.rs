//! A request body that must keep an average rate: after a grace period, a body
//! that has sent fewer bytes than `rate` per second since it began is cut. The
//! gap timeout (`--body-timeout`) alone lets a client that sends a byte every few
//! seconds hold an upload slot for ever; this bounds the whole body.
//!
//! The bound is a deadline that each byte moves: a body that has sent `n` bytes
//! must send the next one by `start + grace + n / rate`. While no frame comes the
//! body sleeps until that deadline, so a cut needs no polling.

use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::task::{Context, Poll};
use std::time::Duration;

use axum::body::{Body, Bytes, HttpBody};
use bytes::Buf;
use http_body::Frame;
use tokio::time::{Instant, Sleep};

/// The error a cut body ends with.
#[derive(Debug, thiserror::Error)]
#[error("the request body arrived slower than {rate} bytes per second")]
pub struct TooSlow {
    /// The rate it had to keep.
    pub rate: f64,
}

/// The least a body must keep: `rate` bytes per second on average after `grace`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinRate {
    /// Bytes per second; 0 turns the bound off.
    pub rate: f64,
    /// The time a body gets before its average counts.
    pub grace: Duration,
}

impl MinRate {
    /// When a body begun at `start` that has sent `received` bytes must send more;
    /// `None` when the bound is off.
    pub fn deadline(&self, start: Instant, received: u64) -> Option<Instant> {
        if !(self.rate.is_finite() && self.rate > 0.0) {
            return None;
        }
        let credit = Duration::try_from_secs_f64(received as f64 / self.rate).unwrap_or(Duration::MAX);
        start.checked_add(self.grace)?.checked_add(credit)
    }
}

/// `inner` under a [`MinRate`]; `cut` is set when it is cut.
pub struct MinRateBody {
    inner: Body,
    bound: MinRate,
    start: Instant,
    received: u64,
    sleep: Option<Pin<Box<Sleep>>>,
    cut: Arc<AtomicBool>,
}

impl MinRateBody {
    /// Starts the clock now.
    pub fn new(inner: Body, bound: MinRate, cut: Arc<AtomicBool>) -> MinRateBody {
        let start = Instant::now();
        let sleep = bound.deadline(start, 0).map(|d| Box::pin(tokio::time::sleep_until(d)));
        MinRateBody { inner, bound, start, received: 0, sleep, cut }
    }
}

impl HttpBody for MinRateBody {
    type Data = Bytes;
    type Error = axum::Error;

    fn poll_frame(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<Result<Frame<Bytes>, axum::Error>>> {
        let this = &mut *self;
        match Pin::new(&mut this.inner).poll_frame(cx) {
            Poll::Ready(Some(Ok(frame))) => {
                if let Some(data) = frame.data_ref() {
                    this.received = this.received.saturating_add(data.remaining() as u64);
                    if let (Some(sleep), Some(d)) =
                        (this.sleep.as_mut(), this.bound.deadline(this.start, this.received))
                    {
                        sleep.as_mut().reset(d);
                    }
                }
                Poll::Ready(Some(Ok(frame)))
            }
            Poll::Ready(other) => Poll::Ready(other),
            Poll::Pending => match this.sleep.as_mut().map(|s| s.as_mut().poll(cx)) {
                Some(Poll::Ready(())) => {
                    this.cut.store(true, Ordering::SeqCst);
                    this.sleep = None;
                    Poll::Ready(Some(Err(axum::Error::new(TooSlow { rate: this.bound.rate }))))
                }
                _ => Poll::Pending,
            },
        }
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        self.inner.size_hint()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use http_body_util::BodyExt;

    #[test]
    fn each_byte_buys_one_over_rate_seconds_after_the_grace() {
        let start = Instant::now();
        let bound = MinRate { rate: 1000.0, grace: Duration::from_secs(10) };
        assert_eq!(bound.deadline(start, 0), Some(start + Duration::from_secs(10)));
        assert_eq!(bound.deadline(start, 2500), Some(start + Duration::from_millis(12_500)));
        assert_eq!(MinRate { rate: 0.0, ..bound }.deadline(start, 0), None, "0 turns it off");
        assert_eq!(MinRate { rate: f64::NAN, ..bound }.deadline(start, 0), None);
        let far = bound.deadline(start, u64::MAX);
        assert!(far.is_none_or(|d| d > start + Duration::from_secs(1 << 40)), "no overflow, never cut: {far:?}");
    }

    /// A body of `chunks`, each sent after its delay.
    fn paced(chunks: Vec<(Duration, &'static [u8])>) -> Body {
        let stream = futures_util::stream::unfold(chunks.into_iter(), |mut rest| async move {
            let (delay, bytes) = rest.next()?;
            tokio::time::sleep(delay).await;
            Some((Ok::<_, std::io::Error>(Bytes::from_static(bytes)), rest))
        });
        Body::from_stream(stream)
    }

    #[tokio::test(start_paused = true)]
    async fn a_trickle_is_cut_at_its_deadline_and_a_steady_body_is_not() {
        let bound = MinRate { rate: 10.0, grace: Duration::from_secs(5) };
        let steady = paced(vec![(Duration::from_secs(4), b"0123456789"), (Duration::from_secs(2), b"0123456789")]);
        let cut = Arc::new(AtomicBool::new(false));
        let bytes = MinRateBody::new(steady, bound, cut.clone()).collect().await.expect("kept the rate").to_bytes();
        assert_eq!((bytes.len(), cut.load(Ordering::SeqCst)), (20, false));

        // 1 byte each 4 s: the deadline is 5 s + 0.1 s per byte sent.
        let trickle = paced(vec![(Duration::from_secs(4), b"x"); 10]);
        let t0 = Instant::now();
        let cut = Arc::new(AtomicBool::new(false));
        let err = MinRateBody::new(trickle, bound, cut.clone()).collect().await.expect_err("cut");
        assert!(err.to_string().contains("slower than 10 bytes per second"), "{err}");
        assert!(cut.load(Ordering::SeqCst));
        assert_eq!(t0.elapsed(), Duration::from_millis(5100), "cut at 5 s + 1 byte / 10 B/s");
    }
}
