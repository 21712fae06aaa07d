//! The pooled surfaces kept with a surface: the pooling's bits, computed once, and
//! never stale.

use std::sync::atomic::AtomicBool;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::*;
use crate::planning::model::mission::{NoFlyZone, Xy};
use crate::planning::space::surface::SurfaceParams;
use crate::terrain::grid::Point2;

/// 50 x 37 cells of 30 x 20 m (no side a multiple of 3, 4 or 7), heights 0..300 m,
/// 2 % no-data.
fn surface() -> Surface {
    let mut rng = ChaCha8Rng::seed_from_u64(30);
    let heights =
        (0..50 * 37).map(|_| if rng.random_bool(0.02) { f64::NAN } else { rng.random_range(0.0..300.0) }).collect();
    let grid = Grid::new(50, 37, 30.0, 20.0, Point2::new(-100.0, 50.0), heights).unwrap();
    let params = SurfaceParams { clearance: 40.0, max_climb: 0.6, smoothing_cells: 1, max_altitude: None };
    Surface::build(grid, &params, &[])
}

/// Everything a pooled surface is: its grid, heights, fused terrain and mask.
type Parts = ((usize, usize, u64, u64), Vec<u64>, Vec<u64>, Vec<bool>);

fn parts(s: &Surface) -> Parts {
    let g = &s.fused;
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    (
        (g.cols(), g.rows(), g.dx().to_bits(), g.dy().to_bits()),
        bits(s.values()),
        bits(g.heights()),
        s.passable().to_vec(),
    )
}

fn pooled_now(s: &Surface, factor: usize, blocks: Blocks) -> Surface {
    let ctl = RunControl::unattended();
    match blocks {
        Blocks::All => s.max_pooled(factor, &ctl),
        Blocks::Whole => s.max_pooled_whole(factor, &ctl),
    }
    .unwrap()
    .unwrap()
}

fn once(s: &Surface, factor: usize, blocks: Blocks) -> Arc<Surface> {
    s.pooled_once(factor, blocks, &RunControl::unattended()).unwrap().unwrap()
}

#[test]
fn a_pooled_surface_is_the_poolings_bit_for_bit_and_computed_once() {
    let s = surface();
    let mut cells = 0;
    for factor in [1, 3, 4, 7] {
        for blocks in [Blocks::All, Blocks::Whole] {
            let first = once(&s, factor, blocks);
            assert_eq!(parts(&first), parts(&pooled_now(&s, factor, blocks)), "factor {factor}, {blocks:?}");
            assert!(Arc::ptr_eq(&first, &once(&s, factor, blocks)), "factor {factor}, {blocks:?} pooled again");
            cells += first.values().len();
        }
    }
    // Partial blocks and whole blocks are two surfaces: 50 x 37 cells by 3 are 17 x 13
    // blocks, of which 16 x 12 are whole.
    assert_eq!((once(&s, 3, Blocks::All).cols(), once(&s, 3, Blocks::Whole).cols()), (17, 16));
    assert_eq!(s.pooled_bytes(), cells * 17, "8 + 8 + 1 bytes a cell");
    assert_eq!(s.bytes(), s.values().len() * 17 + cells * 17, "its own cells and the pooled ones");
    assert!(s.pooled_once(0, Blocks::All, &RunControl::unattended()).unwrap().is_err());
    assert!(s.pooled_once(51, Blocks::Whole, &RunControl::unattended()).unwrap().is_err());
    assert_eq!(s.pooled_bytes(), cells * 17, "nothing kept for an invalid factor");
}

#[test]
fn a_copy_or_a_changed_mask_pools_again() {
    let mut s = surface();
    let ctl = RunControl::unattended();
    let first = once(&s, 4, Blocks::All);
    let copy = s.clone();
    assert_eq!(copy.pooled_bytes(), 0, "a copy keeps no pooled surface");
    let of_copy = once(&copy, 4, Blocks::All);
    assert!(!Arc::ptr_eq(&first, &of_copy));
    assert_eq!(parts(&first), parts(&of_copy));

    let zone = NoFlyZone::circle(Xy { x: 500.0, y: 400.0 }, 150.0);
    let blocked = s.block(&[zone], &ctl).unwrap();
    assert_eq!(s.pooled_bytes(), 0, "blocking forgets the pooled surfaces");
    let after = once(&s, 4, Blocks::All);
    assert_eq!(parts(&after), parts(&pooled_now(&s, 4, Blocks::All)));
    assert_ne!(after.passable(), first.passable(), "the pooled mask has the zone");
    s.unblock(blocked);
    assert_eq!(s.pooled_bytes(), 0, "unblocking forgets them too");
    let back = once(&s, 4, Blocks::All);
    assert!(!Arc::ptr_eq(&back, &after));
    assert_eq!(parts(&back), parts(&first));
}

#[test]
fn a_canceled_pooling_keeps_nothing() {
    let s = surface();
    let cancel = AtomicBool::new(true);
    let canceled = RunControl::new(&cancel, &|_| {});
    assert!(s.pooled_once(2, Blocks::All, &canceled).is_err());
    assert_eq!(s.pooled_bytes(), 0);
    let kept = once(&s, 2, Blocks::All);
    assert_eq!(parts(&kept), parts(&pooled_now(&s, 2, Blocks::All)));
    // Once kept, a call does not pool again: not even a canceled one fails.
    let again = s.pooled_once(2, Blocks::All, &canceled).unwrap().unwrap();
    assert!(Arc::ptr_eq(&kept, &again));
}

#[test]
fn callers_at_the_same_time_share_one_pooling() {
    let s = surface();
    let got: Vec<Arc<Surface>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..4).map(|_| scope.spawn(|| once(&s, 3, Blocks::Whole))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(got.iter().all(|p| Arc::ptr_eq(p, &got[0])));
    assert_eq!(s.pooled_bytes(), got[0].values().len() * 17);
}

/// Plans call it from rayon's tasks, and the pooling runs on rayon too: callers in
/// many tasks on a small pool all finish, and get the one surface kept.
#[test]
fn callers_in_rayon_tasks_finish_and_share_the_first_kept() {
    let s = surface();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let got: Vec<Arc<Surface>> = pool.install(|| (0..64).into_par_iter().map(|_| once(&s, 3, Blocks::All)).collect());
    assert!(got.iter().all(|p| Arc::ptr_eq(p, &got[0])));
    assert_eq!(parts(&got[0]), parts(&pooled_now(&s, 3, Blocks::All)));
    assert_eq!(s.pooled_bytes(), got[0].values().len() * 17, "one kept");
}
