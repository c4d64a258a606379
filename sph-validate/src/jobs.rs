//! Cases run side by side (`all --jobs N`, `stability --jobs N`): each on
//! its own rayon pool, so that on a machine of many cores the small cases,
//! whose particle loops stop scaling when a core's share of particles is
//! small, fill cores that one of them alone would leave idle.
//!
//! Decision: one case at a time on every core unless asked. On 2 cores
//! side by side gains nothing: cases are few and of similar cost, and the
//! last runs alone on half the machine. Measured on a 2-core AMD EPYC
//! (family 23, 2026-12-23), the quick gate one case at a time on 2
//! threads took 1004 s; two at a time on 1 thread each, in the registry's
//! order, 1056 s (the last case, the Re = 389 step, ran its final 320 s or so
//! alone). Each case on 1 thread beside another ran 1.5 to 2.1 times
//! longer than alone on 2 (the open channel 202 s against 130 s, the
//! cylinder 397 against 199, the Re = 100 step 451 against 266). The
//! results do not depend on the number of threads (`sph_core` gathers its
//! sums in a fixed order): every snapshot of that run matched. The cost a
//! case reports names the threads it ran on, not the case beside it.
//! Smaller cases do gain: the two open channels at 16 across (992
//! particles, `stability coarse-open-channel`) took 30.9 s one at a time
//! and 23.5 s side by side, their reports the same but for the cost.

use std::num::NonZeroUsize;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How many cases run at once, and on how many threads each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Jobs {
    /// Cases at once.
    pub concurrent: usize,
    /// Rayon threads of each case.
    pub threads_each: usize,
}

impl Jobs {
    /// `requested` cases at once (one without a request), at most `cases`
    /// and at least one, the `cores` shared equally among them, at least
    /// one thread each.
    pub fn new(requested: Option<NonZeroUsize>, cases: usize, cores: usize) -> Self {
        let concurrent = requested.map_or(1, NonZeroUsize::get).min(cases).max(1);
        Self {
            concurrent,
            threads_each: (cores / concurrent).max(1),
        }
    }

    /// [`Jobs::new`] with the threads of rayon's global pool as the cores:
    /// those of the machine, or `RAYON_NUM_THREADS` where it is set.
    pub fn for_this_machine(requested: Option<NonZeroUsize>, cases: usize) -> Self {
        Self::new(requested, cases, rayon::current_num_threads())
    }

    /// `run(item)` for every item, [`Jobs::concurrent`] at a time, each
    /// inside a rayon pool of [`Jobs::threads_each`] threads; the items are
    /// taken in their order as workers come free, and the results come back
    /// in the items' order.
    ///
    /// # Errors
    ///
    /// If a thread pool cannot be built.
    pub fn run<T: Sync, R: Send>(
        self,
        items: &[T],
        run: impl Fn(&T) -> R + Sync,
    ) -> Result<Vec<R>, rayon::ThreadPoolBuildError> {
        let next = AtomicUsize::new(0);
        let pools = (0..self.concurrent.min(items.len()))
            .map(|_| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(self.threads_each)
                    .build()
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut finished: Vec<(usize, R)> = std::thread::scope(|scope| {
            let workers: Vec<_> = pools
                .iter()
                .map(|pool| {
                    scope.spawn(|| {
                        let mut done = Vec::new();
                        loop {
                            let k = next.fetch_add(1, Ordering::Relaxed);
                            let Some(item) = items.get(k) else { break done };
                            done.push((k, pool.install(|| run(item))));
                        }
                    })
                })
                .collect();
            workers
                .into_iter()
                .flat_map(|w| w.join().expect("no item panicked"))
                .collect()
        });
        finished.sort_unstable_by_key(|&(k, _)| k);
        Ok(finished.into_iter().map(|(_, r)| r).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cores_are_shared_among_the_cases_at_once() {
        // (requested, cases, cores) → (concurrent, threads_each)
        for ((requested, cases, cores), (concurrent, threads_each)) in [
            ((0, 6, 2), (1, 2)),
            ((2, 6, 2), (2, 1)),
            ((6, 6, 16), (6, 2)),
            ((8, 3, 16), (3, 5)),
            ((2, 6, 1), (2, 1)),
            ((4, 0, 2), (1, 2)),
        ] {
            assert_eq!(
                Jobs::new(NonZeroUsize::new(requested), cases, cores),
                Jobs {
                    concurrent,
                    threads_each
                },
                "{requested} jobs asked (0: none), {cases} cases, {cores} cores"
            );
        }
    }

    #[test]
    fn results_come_back_in_the_items_order_each_on_its_share_of_threads() {
        let items: Vec<u64> = (0..7).collect();
        let jobs = Jobs {
            concurrent: 3,
            threads_each: 2,
        };
        let results = jobs
            .run(&items, |&k| {
                // Later items finish first, so the order is not the finishing order.
                std::thread::sleep(std::time::Duration::from_millis(5 * (7 - k)));
                (k, rayon::current_num_threads())
            })
            .unwrap();
        assert_eq!(results, items.iter().map(|&k| (k, 2)).collect::<Vec<_>>());
    }
}
