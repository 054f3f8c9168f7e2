//! The worker threads of every native call: one rayon pool for the
//! process, sized by `texkit.set_threads(n)` (default: rayon's global pool,
//! one thread a core or `RAYON_NUM_THREADS`), and `threads=` on a long call
//! running that call on a pool of that size instead. Every kernel runs
//! through [`detach`], which also releases the GIL.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, PoisonError};

use pyo3::prelude::*;
use rayon::{ThreadPool, ThreadPoolBuilder};

use crate::errors::{err, guard, value_error};

/// The pools made so far by size (a call with `threads=` reuses them), and
/// the size `set_threads` chose (None: rayon's global pool).
struct Pools {
    by_size: BTreeMap<usize, Arc<ThreadPool>>,
    chosen: Option<usize>,
}

static POOLS: Mutex<Pools> = Mutex::new(Pools {
    by_size: BTreeMap::new(),
    chosen: None,
});

/// At most this many pools of distinct sizes stay alive; past it the
/// oldest sizes are dropped (their threads end when no call holds them).
const KEPT_POOLS: usize = 8;

fn pool_of(threads: Option<usize>) -> PyResult<Option<Arc<ThreadPool>>> {
    let mut pools = POOLS.lock().unwrap_or_else(PoisonError::into_inner);
    let Some(n) = threads.or(pools.chosen) else {
        return Ok(None);
    };
    texkit::limits::check_threads(n).map_err(err)?;
    if let Some(p) = pools.by_size.get(&n) {
        return Ok(Some(Arc::clone(p)));
    }
    if pools.by_size.len() >= KEPT_POOLS {
        let keep = pools.chosen;
        pools.by_size.retain(|&k, _| Some(k) == keep);
    }
    let pool = ThreadPoolBuilder::new()
        .num_threads(n)
        .thread_name(|i| format!("texkit-{i}"))
        .build()
        .map_err(|e| value_error(format!("cannot start {n} threads: {e}")))?;
    let pool = Arc::new(pool);
    pools.by_size.insert(n, Arc::clone(&pool));
    Ok(Some(pool))
}

/// Runs `f` with the GIL released on the process's pool, or on a pool of
/// `threads` when given.
pub(crate) fn detach_on<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let pool = pool_of(threads)?;
    Ok(py.detach(move || match pool {
        Some(p) => p.install(f),
        None => f(),
    }))
}

/// [`detach_on`] the process's pool. `set_threads` has built and checked
/// it already, so this cannot fail; if it ever did, rayon's global pool
/// runs `f`.
pub(crate) fn detach<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> T {
    let pool = pool_of(None).ok().flatten();
    py.detach(move || match pool {
        Some(p) => p.install(f),
        None => f(),
    })
}

/// The worker threads native calls use.
pub(crate) fn current_threads() -> PyResult<usize> {
    Ok(pool_of(None)?.map_or_else(rayon::current_num_threads, |p| p.current_num_threads()))
}

/// Sets the worker threads of every later native call (None: back to one
/// per core, or `RAYON_NUM_THREADS`).
#[pyfunction]
#[pyo3(signature = (n))]
pub(crate) fn set_threads(n: Option<usize>) -> PyResult<()> {
    guard(|| {
        if let Some(n) = n {
            texkit::limits::check_threads(n).map_err(err)?;
        }
        // Build the pool now, so a failure shows here rather than later,
        // and only then make it the process's.
        pool_of(n)?;
        POOLS.lock().unwrap_or_else(PoisonError::into_inner).chosen = n;
        Ok(())
    })
}
