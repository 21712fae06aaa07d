//! Feedback on the command line's long work: a progress bar on stderr, hidden when
//! stderr is not a terminal (indicatif's stderr target draws nothing then), and
//! Ctrl-C, which sets the planner's cancel flag ([`RunControl`], as the service's
//! cancel does) so that a command stops at the planner's next checkpoint.

use std::sync::Once;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::planning::{Phase, Progress};

/// Set by the first Ctrl-C (SIGINT).
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// The exit code of a command stopped by Ctrl-C (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

/// A command stopped by Ctrl-C; the message says how far it got.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Interrupted(pub String);

/// Installs the Ctrl-C handler (once) and returns the flag it sets: the first
/// Ctrl-C asks the work to stop, a second one exits at once with
/// [`EXIT_INTERRUPTED`].
pub fn ctrl_c_flag() -> &'static AtomicBool {
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        let handler = || {
            if INTERRUPTED.swap(true, Ordering::SeqCst) {
                eprintln!("interrupted again: exiting now");
                std::process::exit(EXIT_INTERRUPTED.into());
            }
        };
        if let Err(e) = ctrlc::set_handler(handler) {
            eprintln!("warning: Ctrl-C will not cancel cleanly: {e}");
        }
    });
    &INTERRUPTED
}

/// Positions of a plan's bar: its fraction in thousandths.
const SCALE: u64 = 1000;

fn bar(len: u64, template: &str) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// The bar of one plan: its phase and fraction done.
pub struct PlanBar {
    bar: ProgressBar,
    /// Highest position drawn (planner threads report at once, in any order).
    pos: AtomicU64,
    /// The phase shown, as its index in [`Phase::ALL`] plus one (0: none yet).
    phase: AtomicUsize,
}

impl PlanBar {
    /// A bar on stderr, hidden when stderr is not a terminal.
    pub fn new() -> PlanBar {
        let bar = bar(SCALE, "{msg:>12} [{bar:40}] {percent:>3}% {elapsed_precise}");
        PlanBar { bar, pos: AtomicU64::new(0), phase: AtomicUsize::new(0) }
    }

    /// The planner's progress callback: moves the bar forward only.
    pub fn report(&self, p: Progress) {
        let rank = Phase::ALL.iter().position(|x| *x == p.phase).unwrap_or(0) + 1;
        if self.phase.fetch_max(rank, Ordering::Relaxed) < rank {
            self.bar.set_message(p.phase.name());
        }
        let pos = (p.fraction.clamp(0.0, 1.0) * SCALE as f64) as u64;
        if self.pos.fetch_max(pos, Ordering::Relaxed) < pos {
            self.bar.set_position(pos);
        }
    }

    /// Removes the bar (before the command prints its outcome).
    pub fn clear(&self) {
        self.bar.finish_and_clear();
    }
}

impl Default for PlanBar {
    fn default() -> PlanBar {
        PlanBar::new()
    }
}

/// The bar of `reproduce`: plans done of `total`.
pub fn count_bar(total: usize) -> ProgressBar {
    let bar = bar(total as u64, "reproduce [{bar:40}] {pos}/{len} plans {elapsed_precise}");
    bar.enable_steady_tick(std::time::Duration::from_millis(250));
    bar
}
