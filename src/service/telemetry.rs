//! Logs (tracing) and the Prometheus metrics the service exposes.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::Mutex;

use crate::planning::Phase;
use crate::service::store::JobStatus;

/// The log filter: `RUST_LOG` as a list of `level` and `target=level` (for example
/// `warn,uav_planner=debug`), or `info` when unset, empty or not of that form.
pub fn log_filter(rust_log: Option<&str>) -> tracing_subscriber::filter::Targets {
    let default = || tracing_subscriber::filter::Targets::new().with_default(tracing::Level::INFO);
    rust_log.filter(|s| !s.trim().is_empty()).and_then(|s| s.parse().ok()).unwrap_or_else(default)
}

/// Installs the global tracing subscriber (text or JSON lines), filtered by
/// [`log_filter`] of `RUST_LOG`.
pub fn init_tracing(json: bool) {
    use tracing_subscriber::layer::SubscriberExt as _;
    use tracing_subscriber::util::SubscriberInitExt as _;
    let filter = log_filter(std::env::var("RUST_LOG").ok().as_deref());
    let registry = tracing_subscriber::registry().with(filter);
    let fmt = tracing_subscriber::fmt::layer().with_target(false);
    let _ = if json { registry.with(fmt.json().flatten_event(true)).try_init() } else { registry.with(fmt).try_init() };
}

/// Upper bounds of the duration histograms, seconds.
const BUCKETS: [f64; 12] = [0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 60.0];

#[derive(Debug, Default, Clone)]
struct Histogram {
    counts: [u64; BUCKETS.len()],
    sum: f64,
    count: u64,
}

impl Histogram {
    fn observe(&mut self, secs: f64) {
        for (i, b) in BUCKETS.iter().enumerate() {
            if secs <= *b {
                self.counts[i] += 1;
            }
        }
        self.sum += secs;
        self.count += 1;
    }

    fn render(&self, out: &mut String, name: &str, labels: &str) {
        let sep = if labels.is_empty() { "" } else { "," };
        for (i, b) in BUCKETS.iter().enumerate() {
            let _ = writeln!(out, "{name}_bucket{{{labels}{sep}le=\"{b}\"}} {}", self.counts[i]);
        }
        let _ = writeln!(out, "{name}_bucket{{{labels}{sep}le=\"+Inf\"}} {}", self.count);
        let braces = if labels.is_empty() { String::new() } else { format!("{{{labels}}}") };
        let _ = writeln!(out, "{name}_sum{braces} {}", self.sum);
        let _ = writeln!(out, "{name}_count{braces} {}", self.count);
    }
}

#[derive(Debug, Default)]
struct Inner {
    http: BTreeMap<(String, String, u16), u64>,
    http_duration: Histogram,
    job_duration: BTreeMap<&'static str, Histogram>,
    phase_duration: BTreeMap<String, Histogram>,
}

/// Counters and histograms, rendered as Prometheus text.
#[derive(Debug, Default)]
pub struct Metrics {
    inner: Mutex<Inner>,
}

impl Metrics {
    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Counts one HTTP request.
    pub fn http_request(&self, method: &str, route: &str, status: u16, secs: f64) {
        let mut g = self.lock();
        *g.http.entry((method.to_string(), route.to_string(), status)).or_default() += 1;
        g.http_duration.observe(secs);
    }

    /// Records a finished job.
    pub fn job_finished(&self, status: JobStatus, secs: f64) {
        self.lock().job_duration.entry(status.name()).or_default().observe(secs);
    }

    /// Records a finished phase of a job.
    pub fn phase(&self, phase: Phase, secs: f64) {
        self.lock().phase_duration.entry(phase.name().to_string()).or_default().observe(secs);
    }

    /// The Prometheus text, with the job counts and queue depth read from the store.
    pub fn render(&self, jobs: &[(JobStatus, u64)], running_here: usize, draining: bool) -> String {
        let g = self.lock();
        let mut out = String::new();
        out.push_str("# HELP uav_jobs Jobs in the store by status.\n# TYPE uav_jobs gauge\n");
        for (s, n) in jobs {
            let _ = writeln!(out, "uav_jobs{{status=\"{}\"}} {n}", s.name());
        }
        let queued = jobs.iter().find(|(s, _)| *s == JobStatus::Queued).map_or(0, |x| x.1);
        out.push_str("# HELP uav_queue_depth Jobs waiting for a worker.\n# TYPE uav_queue_depth gauge\n");
        let _ = writeln!(out, "uav_queue_depth {queued}");
        out.push_str("# HELP uav_jobs_running_here Jobs on this process's workers.\n");
        let _ = writeln!(out, "# TYPE uav_jobs_running_here gauge\nuav_jobs_running_here {running_here}");
        let _ = writeln!(out, "# HELP uav_draining 1 while shutting down.\n# TYPE uav_draining gauge");
        let _ = writeln!(out, "uav_draining {}", u8::from(draining));
        out.push_str("# HELP uav_job_duration_seconds Run time of finished jobs.\n");
        out.push_str("# TYPE uav_job_duration_seconds histogram\n");
        for (status, h) in &g.job_duration {
            h.render(&mut out, "uav_job_duration_seconds", &format!("status=\"{status}\""));
        }
        out.push_str("# HELP uav_job_phase_duration_seconds Time jobs spent per planning phase.\n");
        out.push_str("# TYPE uav_job_phase_duration_seconds histogram\n");
        for (phase, h) in &g.phase_duration {
            h.render(&mut out, "uav_job_phase_duration_seconds", &format!("phase=\"{phase}\""));
        }
        out.push_str("# HELP uav_http_requests_total HTTP requests.\n# TYPE uav_http_requests_total counter\n");
        for ((m, r, s), n) in &g.http {
            let _ = writeln!(out, "uav_http_requests_total{{method=\"{m}\",route=\"{r}\",status=\"{s}\"}} {n}");
        }
        out.push_str("# HELP uav_http_request_duration_seconds HTTP request latency.\n");
        out.push_str("# TYPE uav_http_request_duration_seconds histogram\n");
        g.http_duration.render(&mut out, "uav_http_request_duration_seconds", "");
        out
    }
}

#[cfg(test)]
mod tests {
    use tracing::Level;

    use super::log_filter;

    #[test]
    fn rust_log_sets_levels_per_target_and_defaults_to_info() {
        let f = log_filter(Some("warn,uav_planner=debug"));
        assert!(f.would_enable("uav_planner::service", &Level::DEBUG));
        assert!(!f.would_enable("tower_http", &Level::INFO) && f.would_enable("tower_http", &Level::WARN));
        for unset in [None, Some(""), Some(" ")] {
            let f = log_filter(unset);
            assert!(f.would_enable("tower_http", &Level::INFO) && !f.would_enable("uav_planner", &Level::DEBUG));
        }
    }
}
