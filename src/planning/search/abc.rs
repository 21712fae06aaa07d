//! Artificial Bee Colony (Karaboga 2005) over a box-bounded objective.
//!
//! Food sources are candidate solutions; employed bees try `v = x + phi (x - x_k)`
//! in one random dimension with greedy selection, onlookers pick sources by roulette
//! on fitness `1 / (1 + J)`, and a scout replaces the source that failed most once
//! it has failed more than `limit` times. The best-so-far cost is memorised before
//! the scout phase, so the convergence curve never rises.

use rand::{Rng, RngExt};

use crate::planning::model::control::{Canceled, RunControl};

/// Colony settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AbcParams {
    /// Food sources (`population / 2`); at least 2.
    pub food_sources: usize,
    /// Iterations (each: employed, onlooker and scout phase).
    pub iterations: usize,
    /// Failed trials before a source is abandoned.
    pub limit: usize,
}

/// The outcome of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct AbcRun {
    /// The best solution found.
    pub best: Vec<f64>,
    /// Its objective value.
    pub cost: f64,
    /// Best-so-far cost after each iteration (`iterations` entries).
    pub convergence: Vec<f64>,
    /// Objective evaluations made.
    pub evaluations: usize,
}

/// Why a run has no result.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum AbcError {
    /// The caller's cancel flag was set.
    #[error("canceled")]
    Canceled,
    /// A dimension's bounds are not a finite interval `lo <= hi` of finite width
    /// (nothing could be drawn from it).
    #[error("the bounds ({lo}, {hi}) of dimension {dimension} are not a finite interval")]
    BadBounds {
        /// The dimension, 0-based.
        dimension: usize,
        /// Its lower bound.
        lo: f64,
        /// Its upper bound.
        hi: f64,
    },
}

impl From<Canceled> for AbcError {
    fn from(_: Canceled) -> Self {
        AbcError::Canceled
    }
}

/// The first dimension whose bounds cannot be sampled or clamped to, if any.
fn check_bounds(bounds: &[(f64, f64)]) -> Result<(), AbcError> {
    match bounds.iter().position(|&(lo, hi)| !(lo.is_finite() && hi.is_finite() && lo <= hi && (hi - lo).is_finite())) {
        Some(dimension) => {
            let (lo, hi) = bounds[dimension];
            Err(AbcError::BadBounds { dimension, lo, hi })
        }
        None => Ok(()),
    }
}

/// What ABC minimises. `State` caches whatever lets a one-dimension move be
/// re-evaluated cheaply; [`Objective::update`] must return exactly what
/// [`Objective::evaluate`] would for the moved solution.
pub trait Objective {
    /// Per-solution cache.
    type State: Clone;
    /// Cost of `x` and its cache.
    fn evaluate(&self, x: &[f64]) -> (f64, Self::State);
    /// Cost of `x`, equal to `previous` but in dimension `changed`.
    fn update(&self, x: &[f64], _previous: &Self::State, _changed: usize) -> (f64, Self::State) {
        self.evaluate(x)
    }
}

/// A plain function as an [`Objective`] (every move re-evaluates everything).
#[derive(Debug, Clone, Copy)]
pub struct FnObjective<F>(pub F);

impl<F: Fn(&[f64]) -> f64> Objective for FnObjective<F> {
    type State = ();
    fn evaluate(&self, x: &[f64]) -> (f64, ()) {
        ((self.0)(x), ())
    }
}

struct Colony<'o, O: Objective> {
    bounds: &'o [(f64, f64)],
    objective: &'o O,
    sources: Vec<Vec<f64>>,
    states: Vec<O::State>,
    costs: Vec<f64>,
    trials: Vec<usize>,
    evaluations: usize,
}

fn fitness(cost: f64) -> f64 {
    if cost >= 0.0 { 1.0 / (1.0 + cost) } else { 1.0 + cost.abs() }
}

impl<O: Objective> Colony<'_, O> {
    fn random_source<R: Rng>(&self, rng: &mut R) -> Vec<f64> {
        self.bounds.iter().map(|&(lo, hi)| if hi > lo { rng.random_range(lo..=hi) } else { lo }).collect()
    }

    fn evaluate(&mut self, x: &[f64]) -> (f64, O::State) {
        self.evaluations += 1;
        self.objective.evaluate(x)
    }

    /// One bee's move on source `i`: perturb one dimension towards/away from a
    /// random other source, keep the result if it is better.
    fn try_neighbour<R: Rng>(&mut self, i: usize, rng: &mut R) {
        let n = self.sources.len();
        let mut k = rng.random_range(0..n - 1);
        if k >= i {
            k += 1;
        }
        let j = rng.random_range(0..self.bounds.len());
        let phi: f64 = rng.random_range(-1.0..=1.0);
        let mut v = self.sources[i].clone();
        let (lo, hi) = self.bounds[j];
        v[j] = (v[j] + phi * (v[j] - self.sources[k][j])).clamp(lo, hi);
        self.evaluations += 1;
        let (cost, state) = self.objective.update(&v, &self.states[i], j);
        if fitness(cost) > fitness(self.costs[i]) {
            self.sources[i] = v;
            self.states[i] = state;
            self.costs[i] = cost;
            self.trials[i] = 0;
        } else {
            self.trials[i] += 1;
        }
    }

    fn roulette<R: Rng>(&self, rng: &mut R) -> usize {
        let total: f64 = self.costs.iter().map(|&c| fitness(c)).sum();
        let mut r = rng.random_range(0.0..1.0) * total;
        for (i, &c) in self.costs.iter().enumerate() {
            r -= fitness(c);
            if r < 0.0 {
                return i;
            }
        }
        self.costs.len() - 1
    }

    fn best(&self) -> usize {
        (0..self.costs.len()).min_by(|&a, &b| self.costs[a].total_cmp(&self.costs[b])).unwrap_or(0)
    }
}

/// Minimises `objective` over the box `bounds` (one `(lo, hi)` per dimension).
///
/// Every random draw comes from `rng`, so the same generator state gives the same
/// run. The cancel flag is polled before every objective evaluation; `on_iteration(k)` is called
/// after iteration `k` (1-based) for progress.
///
/// # Errors
/// [`AbcError::BadBounds`] when a dimension's bounds are not a finite interval
/// (checked first: drawing from them would panic), [`AbcError::Canceled`] when the
/// flag is set.
///
/// Complexity: `food_sources * (2 * iterations + 1)` objective evaluations.
pub fn run_abc<R: Rng, O: Objective>(
    bounds: &[(f64, f64)],
    objective: &O,
    params: &AbcParams,
    rng: &mut R,
    ctl: &RunControl,
    mut on_iteration: impl FnMut(usize),
) -> Result<AbcRun, AbcError> {
    check_bounds(bounds)?;
    let sn = params.food_sources.max(2);
    let mut colony = Colony {
        bounds,
        objective,
        sources: Vec::new(),
        states: Vec::new(),
        costs: Vec::new(),
        trials: vec![0; sn],
        evaluations: 0,
    };
    for _ in 0..sn {
        ctl.checkpoint()?;
        let x = colony.random_source(rng);
        let (c, state) = colony.evaluate(&x);
        colony.sources.push(x);
        colony.states.push(state);
        colony.costs.push(c);
    }
    let b = colony.best();
    let (mut best, mut best_cost) = (colony.sources[b].clone(), colony.costs[b]);
    let mut convergence = Vec::with_capacity(params.iterations);
    for iteration in 1..=params.iterations {
        // Polled before every move: one evaluation can cost a segment profile
        // across the whole grid, and a colony makes thousands per iteration.
        for i in 0..sn {
            ctl.checkpoint()?;
            colony.try_neighbour(i, rng);
        }
        for _ in 0..sn {
            ctl.checkpoint()?;
            let i = colony.roulette(rng);
            colony.try_neighbour(i, rng);
        }
        let b = colony.best();
        if colony.costs[b] < best_cost {
            best_cost = colony.costs[b];
            best = colony.sources[b].clone();
        }
        let tired = (0..sn).max_by_key(|&i| (colony.trials[i], std::cmp::Reverse(i))).unwrap_or(0);
        if colony.trials[tired] > params.limit {
            let x = colony.random_source(rng);
            let (c, state) = colony.evaluate(&x);
            colony.costs[tired] = c;
            colony.states[tired] = state;
            colony.sources[tired] = x;
            colony.trials[tired] = 0;
        }
        convergence.push(best_cost);
        on_iteration(iteration);
    }
    Ok(AbcRun { best, cost: best_cost, convergence, evaluations: colony.evaluations })
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| (v - 1.5) * (v - 1.5)).sum()
    }

    #[test]
    fn minimises_a_sphere_and_never_gets_worse() {
        let bounds = vec![(-10.0, 10.0); 4];
        let p = AbcParams { food_sources: 20, iterations: 300, limit: 40 };
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let run = run_abc(&bounds, &FnObjective(sphere), &p, &mut rng, &RunControl::unattended(), |_| {}).unwrap();
        assert!(run.cost < 1e-3, "cost {}", run.cost);
        assert!(run.convergence.windows(2).all(|w| w[1] <= w[0]));
        assert_eq!(run.convergence.len(), 300);
        assert!(run.best.iter().all(|v| (-10.0..=10.0).contains(v)));
        assert!((sphere(&run.best) - run.cost).abs() < 1e-12);
    }

    #[test]
    fn same_seed_same_run() {
        let bounds = vec![(-5.0, 5.0); 3];
        let p = AbcParams { food_sources: 10, iterations: 50, limit: 10 };
        let run = |s| {
            let mut rng = ChaCha8Rng::seed_from_u64(s);
            run_abc(&bounds, &FnObjective(sphere), &p, &mut rng, &RunControl::unattended(), |_| {}).unwrap()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3).best, run(4).best);
    }

    #[test]
    fn unsampleable_bounds_are_an_error_not_a_panic() {
        let p = AbcParams { food_sources: 4, iterations: 3, limit: 2 };
        for bad in [(-1e308, 1e308), (0.0, f64::INFINITY), (f64::NAN, 1.0), (2.0, 1.0)] {
            let bounds = vec![(0.0, 1.0), bad];
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let r = run_abc(&bounds, &FnObjective(sphere), &p, &mut rng, &RunControl::unattended(), |_| {});
            assert!(matches!(r, Err(AbcError::BadBounds { dimension: 1, .. })), "{bad:?}: {r:?}");
        }
    }
}
