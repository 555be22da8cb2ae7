//! The simulator's threads: a fork-join team whose workers wait by spinning (ForkUnion), so
//! that the many short parallel passes of a step each cost a few microseconds to start.
//!
//! A step makes ten or so parallel passes of 50–300 µs each at a few thousand particles. On a
//! rayon pool the worker that should take half of a pass has gone to sleep during the serial
//! work between passes, and waking it cost 35–40 µs here, twice per pass (a `join` of two 50 µs
//! halves with 100 µs of serial work between calls took 229 µs instead of 150; ForkUnion's
//! dispatch took 155.5 µs, 2 µs for its worker to start, on this 2-core VM). The price: the
//! workers spin while the team lives, so a run on n threads keeps n cores busy, as an MPI or
//! OpenMP code with an active wait policy does.
//!
//! The team is installed for the calling thread ([`install`]), as rayon's pool is: the
//! simulator's passes ask [`threads`] how many they may use, and split their work by
//! [`map`] or [`for_each_part`]. Called inside a dispatched closure (on any thread) these run
//! serially, so a pass never waits on itself. Every split is into contiguous, ordered parts and
//! every result comes back in task order, so what a pass computes does not depend on the thread
//! count (`integrate.rs` keeps the bits).

use std::cell::RefCell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::Mutex;

thread_local! {
    /// The team of the calling thread, taken out while one of its dispatches runs.
    static TEAM: RefCell<Option<forkunion::ThreadPool>> = const { RefCell::new(None) };
    /// The calling thread's team size (1 without one, and while one of its dispatches runs).
    static THREADS: std::cell::Cell<usize> = const { std::cell::Cell::new(1) };
}

/// What the team may use of ForkUnion's capabilities: all but placing threads (and memory) on
/// cores. A pinned worker could not move off a core that another process (or another test of
/// `cargo test`) was using, and waited there a whole time slice at a time: with the other core
/// busy, `dry-3d` on two pinned threads ran 3× slower than on one. Pinning also stayed with the
/// calling thread after the team was gone.
const UNPINNED: forkunion::Capabilities = forkunion::Capabilities(
    forkunion::Capabilities::ALL.0
        & !(forkunion::Capabilities::PLACE_THREADS_BY_AFFINITY.0
            | forkunion::Capabilities::PLACE_THREADS_BY_CORE_CLASS.0
            | forkunion::Capabilities::RESCHEDULE_THREADS_BY_CLASS.0
            | forkunion::Capabilities::PLACE_MEMORY_ON_DOMAIN.0
            | forkunion::Capabilities::PLACE_HUGE_PAGES_ON_DOMAIN.0
            | forkunion::Capabilities::COLOCATE_POOLS_ON_DOMAIN.0),
);

/// Run `f` with a team of `threads` threads (the calling one included, at most one per core)
/// for the passes it makes on this thread; with one thread, or if the team cannot be started,
/// the passes run serially. The second of the result says so where fewer threads run than were
/// asked for.
pub fn install<R>(threads: usize, f: impl FnOnce() -> R) -> (R, Option<String>) {
    // Spinning workers beyond the cores would take turns with the thread that waits on them.
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let team_size = threads.min(cores);
    let capped = (team_size < threads)
        .then(|| format!("{threads} threads asked for, {team_size} used: the machine has {cores} cores"));
    let (pool, note) = if team_size > 1 {
        match forkunion::Topology::new().map_err(|e| format!("{e:?}")).and_then(|t| {
            forkunion::ThreadPool::try_named_spawn_with_capabilities(
                &t,
                Some("splashlab-sim"),
                team_size,
                forkunion::CallerExclusivity::Inclusive,
                UNPINNED,
            )
            .map_err(|e| format!("{e:?}"))
        }) {
            Ok(pool) => (Some(pool), capped),
            Err(e) => {
                (None, Some(format!("cannot start {team_size} simulator threads ({e}); running on one")))
            }
        }
    } else {
        (None, capped)
    };
    let size = pool.as_ref().map_or(1, |p| p.threads_count());
    let previous = TEAM.with(|t| t.replace(pool));
    let previous_size = THREADS.with(|s| s.replace(size));
    // Restored on the way out even if `f` panics (the team's threads are joined by its drop).
    struct Restore(Option<Option<forkunion::ThreadPool>>, usize);
    impl Drop for Restore {
        fn drop(&mut self) {
            let previous = self.0.take().flatten();
            TEAM.with(|t| drop(t.replace(previous)));
            THREADS.with(|s| s.set(self.1));
        }
    }
    let _restore = Restore(Some(previous), previous_size);
    (f(), note)
}

/// The number of threads the calling thread's passes may use (1 without a team, and inside a
/// dispatched closure).
pub fn threads() -> usize {
    THREADS.with(|s| s.get())
}

/// `f(task)` for every task in 0..`tasks`, the tasks cut into one contiguous run per thread;
/// the results in task order. A panic in a task is raised again here once all have finished.
pub fn map<R: Send>(tasks: usize, f: impl Fn(usize) -> R + Sync) -> Vec<R> {
    // One task needs no team (and taking the team out for it would drop it).
    let pool = if tasks > 1 { TEAM.with(|t| t.borrow_mut().take()) } else { None };
    let Some(mut pool) = pool else {
        // No team, one task, or inside a dispatch (the team is out): serially.
        return (0..tasks).map(&f).collect();
    };
    let size = THREADS.with(|s| s.replace(1));
    let slots: Vec<Mutex<Option<std::thread::Result<R>>>> = (0..tasks).map(|_| Mutex::new(None)).collect();
    let threads = pool.threads_count();
    pool.broadcast(|thread, _| {
        let run = thread * tasks / threads..(thread + 1) * tasks / threads;
        for (task, slot) in run.clone().zip(&slots[run]) {
            let result = catch_unwind(AssertUnwindSafe(|| f(task)));
            *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(result);
        }
    });
    TEAM.with(|t| *t.borrow_mut() = Some(pool));
    THREADS.with(|s| s.set(size));
    slots
        .into_iter()
        .map(|slot| match slot.into_inner().unwrap_or_else(|e| e.into_inner()) {
            Some(Ok(r)) => r,
            Some(Err(panic)) => resume_unwind(panic),
            None => unreachable!("every task runs on exactly one thread"),
        })
        .collect()
}

/// `f(part)` for every part (parts such as disjoint `&mut` slices, which a shared closure cannot
/// hand out by index), the parts cut as [`map`]'s tasks; the results in part order.
pub fn for_each_part<T: Send, R: Send>(parts: Vec<T>, f: impl Fn(T) -> R + Sync) -> Vec<R> {
    let cells: Vec<Mutex<Option<T>>> = parts.into_iter().map(|p| Mutex::new(Some(p))).collect();
    map(cells.len(), |k| {
        let part = cells[k].lock().unwrap_or_else(|e| e.into_inner()).take();
        f(part.expect("each part is taken once"))
    })
}

/// 0..`n` cut into up to [`threads`] contiguous ranges at multiples of `align`.
pub fn aligned_ranges(n: usize, align: usize) -> Vec<std::ops::Range<usize>> {
    let blocks = n.div_ceil(align.max(1));
    let parts = threads().min(blocks).max(1);
    let mut start = 0;
    (0..parts)
        .map(|p| {
            let end = if p + 1 == parts { n } else { ((p + 1) * blocks / parts) * align };
            let r = start..end;
            start = end;
            r
        })
        .collect()
}

/// `s` cut as [`aligned_ranges`], each part with the index of its first element.
pub fn split_aligned<T>(mut s: &mut [T], align: usize) -> Vec<(usize, &mut [T])> {
    aligned_ranges(s.len(), align)
        .into_iter()
        .map(|r| {
            let (head, tail) = std::mem::take(&mut s).split_at_mut(r.len());
            s = tail;
            (r.start, head)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasks_come_back_in_order_on_any_team() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        for threads in [1, 2, 3, cores + 1] {
            let (out, note) = install(threads, || map(10, |k| k * k));
            assert_eq!(out, (0..10).map(|k| k * k).collect::<Vec<_>>(), "{threads} threads");
            // More threads than cores are capped, and said so.
            assert_eq!(note.is_some(), threads > cores, "{threads} threads on {cores} cores: {note:?}");
        }
    }

    #[test]
    fn a_team_really_runs_tasks_on_its_other_threads() {
        let (ids, _) = install(2, || map(2, |_| std::thread::current().id()));
        assert_ne!(ids[0], ids[1]);
        assert_eq!(threads(), 1, "the team is gone after install");
    }

    #[test]
    fn nested_calls_run_serially_and_parts_are_disjoint() {
        let (sums, _) = install(2, || {
            let mut v: Vec<u64> = (0..1000).collect();
            let parts = split_aligned(&mut v, 64);
            assert_eq!(parts.len(), 2);
            assert!(parts.iter().all(|(start, _)| start % 64 == 0));
            for_each_part(parts, |(start, part)| {
                assert_eq!(threads(), 1, "inside a dispatch");
                let inner = map(3, |k| k as u64);
                part.iter_mut().for_each(|x| *x += 1);
                start as u64 + part.iter().sum::<u64>() + inner.iter().sum::<u64>()
            })
        });
        assert_eq!(sums.len(), 2);
    }

    #[test]
    fn a_single_task_leaves_the_team_in_place() {
        let (ids, _) = install(2, || {
            let _ = map(1, |k| k);
            map(2, |_| std::thread::current().id())
        });
        assert_ne!(ids[0], ids[1], "the team is still there after a one-task call");
    }

    /// This test's panic is expected: its message is kept out of the test log (a hook that
    /// passes every other panic to the hook before it, so it may stay installed).
    const EXPECTED_PANIC: &str = "task 3 (expected by the test)";

    #[test]
    fn a_panic_in_a_task_reaches_the_caller() {
        let before = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if info.payload().downcast_ref::<&str>() != Some(&EXPECTED_PANIC) {
                before(info);
            }
        }));
        let caught = catch_unwind(|| {
            install(2, || map(4, |k| if k == 3 { std::panic::panic_any(EXPECTED_PANIC) } else { k }))
        });
        let payload = caught.expect_err("the task's panic reaches the caller");
        assert_eq!(payload.downcast_ref::<&str>(), Some(&EXPECTED_PANIC), "the task's own payload");
        assert_eq!(threads(), 1);
    }
}
