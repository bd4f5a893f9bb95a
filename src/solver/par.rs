//! Deterministic data parallelism for the time step.
//!
//! Work is cut into fixed chunks whatever the thread count, and sums are
//! added chunk by chunk in order, so 1 and 2 threads give the same bits.
//! Small loops run the same chunks inline: waking another thread costs more
//! than it saves.

use rayon::prelude::*;
use std::ops::Range;

/// Items per chunk: large enough that a chunk outweighs rayon's dispatch.
pub const CHUNK: usize = 1024;

/// Items below which a loop runs inline, on the calling thread.
pub const PARALLEL_MIN: usize = 4 * CHUNK;

/// Run `f` over `0..n` in chunks, in parallel when there is more than one.
#[inline]
pub fn for_chunks(n: usize, f: impl Fn(Range<usize>) + Sync) {
    if n <= CHUNK {
        f(0..n);
    } else if n < PARALLEL_MIN {
        for k in 0..n.div_ceil(CHUNK) {
            f(k * CHUNK..((k + 1) * CHUNK).min(n));
        }
    } else {
        (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .for_each(|k| f(k * CHUNK..((k + 1) * CHUNK).min(n)));
    }
}

/// The least number of chunks a parallel job takes, for a loop over `n`
/// particles written as rayon's `par_chunks_mut(CHUNK)`: every chunk its own
/// job from [`PARALLEL_MIN`] items, one job run inline below it. Each chunk
/// writes its own particles, so the split changes no result.
#[inline]
pub fn min_chunks(n: usize) -> usize {
    if n < PARALLEL_MIN { usize::MAX } else { 1 }
}

/// Like [`for_chunks`], summing `f`'s `N` values per chunk into `partials`
/// (kept between calls: no allocation per step) and then in chunk order.
#[inline]
pub fn sum_chunks<const N: usize>(
    n: usize,
    partials: &mut Vec<[f64; N]>,
    f: impl Fn(Range<usize>) -> [f64; N] + Sync,
) -> [f64; N] {
    if n <= CHUNK {
        return f(0..n);
    }
    let chunks = n.div_ceil(CHUNK);
    partials.resize(chunks, [0.0; N]);
    let one = |(k, out): (usize, &mut [f64; N])| *out = f(k * CHUNK..((k + 1) * CHUNK).min(n));
    if n < PARALLEL_MIN {
        partials[..chunks].iter_mut().enumerate().for_each(one);
    } else {
        partials[..chunks].par_iter_mut().enumerate().for_each(one);
    }
    let mut total = [0.0; N];
    for p in &partials[..chunks] {
        for d in 0..N {
            total[d] += p[d];
        }
    }
    total
}

/// Run `f` on this pool's thread while the pool's other threads poll for
/// work instead of sleeping. A time step is a string of short parallel loops
/// with serial work between them; a worker that falls asleep in a gap costs
/// a wake-up at the next loop, which on a small case is most of the loop.
/// The pollers run whatever the loops put up, so results do not change.
pub fn with_awake_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    use std::sync::atomic::{AtomicBool, Ordering};
    struct Done<'a>(&'a AtomicBool);
    impl Drop for Done<'_> {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Release);
        }
    }
    let others = rayon::current_num_threads().saturating_sub(1);
    if others == 0 || rayon::current_thread_index().is_none() {
        return f();
    }
    let done = AtomicBool::new(false);
    let me = rayon::current_thread_index();
    let mut out = None;
    rayon::scope(|s| {
        for _ in 0..others {
            s.spawn(|_| {
                // this thread may pick a poller up while f waits on a loop:
                // polling here would never return to f
                if rayon::current_thread_index() == me {
                    return;
                }
                while !done.load(Ordering::Acquire) {
                    if rayon::yield_now() != Some(rayon::Yield::Executed) {
                        std::hint::spin_loop();
                    }
                }
            });
        }
        // even if f panics, the pollers stop and the scope can end
        let _done = Done(&done);
        out = Some(f());
    });
    out.expect("f ran")
}

/// A slice that chunks of a parallel loop write to at indices no other chunk
/// touches: the nodes of blocks of one colour, or each chunk's own nodes.
/// It holds the slice's mutable borrow for `'a`, so nothing else can read
/// or write the slice while it lives.
#[derive(Clone, Copy)]
pub struct Shared<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: `Shared` is only used where the callers guarantee that no two
// threads touch one index (see `get`), so sending the pointer is sound.
unsafe impl<T: Send> Send for Shared<'_, T> {}
unsafe impl<T: Send> Sync for Shared<'_, T> {}

impl<'a, T> Shared<'a, T> {
    pub fn new(s: &'a mut [T]) -> Self {
        Shared {
            ptr: s.as_mut_ptr(),
            len: s.len(),
            _borrow: std::marker::PhantomData,
        }
    }

    /// # Safety
    /// No two threads may access index `i` at once, by this or any copy.
    #[inline]
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn get(&self, i: usize) -> &'a mut T {
        assert!(i < self.len);
        // SAFETY: in bounds (checked), exclusive by the caller's contract.
        unsafe { &mut *self.ptr.add(i) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_awake_pool_runs_the_loops_and_ends_even_on_a_panic() {
        let v: Vec<f64> = (0..50_000).map(|i| (i as f64).cos()).collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let mut partials = Vec::new();
        let inline = sum_chunks::<1>(v.len(), &mut partials, |r| [v[r].iter().sum()]);
        let awake = pool.install(|| {
            with_awake_pool(|| {
                let mut partials = Vec::new();
                (0..100)
                    .map(|_| sum_chunks::<1>(v.len(), &mut partials, |r| [v[r].iter().sum()])[0])
                    .collect::<Vec<f64>>()
            })
        });
        assert!(awake.iter().all(|s| s.to_bits() == inline[0].to_bits()));
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            pool.install(|| with_awake_pool(|| panic!("in the solve")))
        }));
        assert!(r.is_err(), "the panic comes back, the pollers stop");
    }

    #[test]
    fn chunked_sums_do_not_depend_on_the_pool() {
        let v: Vec<f64> = (0..50_000).map(|i| (i as f64).sin() * 1e3).collect();
        let sum = |pool: &rayon::ThreadPool| {
            let mut partials = Vec::new();
            pool.install(|| sum_chunks::<1>(v.len(), &mut partials, |r| [v[r].iter().sum()]))
        };
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        assert_eq!(sum(&one)[0].to_bits(), sum(&two)[0].to_bits());
    }
}
