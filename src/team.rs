//! A team of spinning workers for the step loop of [`crate::World::run`].
//!
//! A step of a small scene (5000 spheres) takes about half a millisecond and has three
//! parallel stages. Handing each stage to the rayon pool costs a wake-up of the sleeping
//! workers (tens of microseconds on a virtual machine), which ate most of the second thread's
//! gain. For the length of a `run`, the pool's other workers instead join a *team*: they spin
//! (with a pause instruction, and running any pending rayon job of the pool meanwhile, so the
//! serial stages' own rayon work is still shared) until the leader, the thread that steps the
//! world, publishes a stage, and then claim its parts.
//!
//! A stage is cut into a fixed number of parts that do not depend on which thread runs them,
//! so the results stay the same bits on any number of threads. The leader claims parts too and
//! never waits for a helper to arrive: a helper that is late (or never comes, because the pool
//! is busy elsewhere) only leaves more parts to the leader. So a team cannot deadlock, and with
//! no helper it is the serial loop.
//!
//! Protocol (all on the `state` word: epoch, a ready bit, and the parts claimed, as a bit mask
//! for a stage of up to 32 parts, else as a count; see [`for_parts_homed`]): the leader
//! marks a new epoch *not ready*, waits until no helper is still reading the previous job,
//! writes the job, marks it ready, claims parts, and waits until every part is done. A helper
//! that sees a ready epoch it has not served registers as a reader, checks the epoch is still
//! ready, reads the job, claims parts by compare-and-swap on the same word (so a claim of a
//! stale epoch fails) and deregisters.
//!
//! For profiling only, `DEM_TEAM_STATIC=1` (read once) fixes the schedule instead: member `m`
//! of a team of `T` (the leader is 0, the helpers 1.. in spawn order) runs parts `m, m + T,
//! ...` of every stage, and the leader waits for them. Under valgrind, which runs one thread at
//! a time, the dynamic claims go mostly to whichever thread happens to run; with the static
//! schedule `callgrind --separate-threads=yes` counts the instructions each thread would
//! execute per stage (BENCHMARKS.md, "Threads"). The parts, and so the bits, are the same.

use std::cell::{Cell, UnsafeCell};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::*};

/// The job of one stage: part `k` of it is `f(k)`.
type Job<'a> = dyn Fn(usize) + Sync + 'a;

const READY: u64 = 1 << 32;
const PART: u64 = READY - 1;
const EPOCH_SHIFT: u32 = 33;
/// Pause-instruction spins of a waiting thread before it starts yielding its core (a few
/// microseconds).
const SPINS: u32 = 200;

#[derive(Clone, Copy)]
struct JobRef {
    /// Valid while the leader's [`Team::parallel`] call that wrote it runs.
    f: *const Job<'static>,
    parts: usize,
    /// Parts `0..homed` each have a home member (`k % members`), which claims them first.
    homed: usize,
}

/// Stages of at most this many parts are claimed by a bit mask of their parts (each member
/// first takes its own homed parts, then the unhomed ones, then the others' homed ones);
/// larger stages by a counter, in order.
const MASK_PARTS: usize = 32;

/// See the module documentation.
pub(crate) struct Team {
    state: AtomicU64,
    job: UnsafeCell<JobRef>,
    readers: AtomicUsize,
    done: AtomicUsize,
    panicked: AtomicBool,
    stop: AtomicBool,
    /// The leader's epoch counter (only the leader touches it).
    epoch: Cell<u64>,
    /// Members (leader and helpers).
    members: usize,
    /// Members (leader and helpers) under the static schedule; 0: claim parts dynamically.
    fixed: usize,
}

/// Whether `DEM_TEAM_STATIC=1` (read once; see the module docs).
fn static_schedule() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var("DEM_TEAM_STATIC").is_ok_and(|v| v == "1"))
}

// SAFETY: `job` is written only by the leader while no helper reads it (the protocol above),
// and `epoch` only by the leader thread: `Team` is shared with helpers only through `help`,
// which touches neither mutably.
unsafe impl Sync for Team {}

fn noop(_: usize) {}

impl Team {
    /// A team for `members` threads (the leader and `members - 1` helpers).
    pub(crate) fn new(members: usize) -> Self {
        let f: &Job<'static> = &noop;
        Self {
            state: AtomicU64::new(0),
            job: UnsafeCell::new(JobRef {
                f,
                parts: 0,
                homed: 0,
            }),
            readers: AtomicUsize::new(0),
            done: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            epoch: Cell::new(0),
            members: members.max(1),
            fixed: if static_schedule() { members } else { 0 },
        }
    }

    /// The claim order of `member` for `job`: `(own, unhomed)`, bit masks of its homed parts
    /// and of the parts with no home (meaningful for a stage of at most [`MASK_PARTS`] parts).
    fn preference(&self, job: JobRef, member: usize) -> (u64, u64) {
        if job.parts > MASK_PARTS {
            return (0, 0);
        }
        let homed = job.homed.min(job.parts);
        let own = (member..homed)
            .step_by(self.members)
            .fold(0u64, |m, k| m | 1 << k);
        let unhomed = ((1u64 << job.parts) - 1) & !((1u64 << homed) - 1);
        (own, unhomed)
    }

    /// Claims a part of epoch `e`, if any is left: in a stage of at most [`MASK_PARTS`] parts
    /// (the low bits of `state` mark the claimed parts) the lowest unclaimed of `member`'s own
    /// parts, else of the unhomed ones, else of any (`pref` from [`Team::preference`]); in a
    /// larger stage (the low bits count the claimed parts) the next in order.
    #[inline]
    fn claim(&self, e: u64, parts: usize, pref: (u64, u64)) -> Option<usize> {
        let masked = parts <= MASK_PARTS;
        let mut s = self.state.load(Acquire);
        loop {
            if s >> EPOCH_SHIFT != e || s & READY == 0 {
                return None;
            }
            let (k, next) = if masked {
                let free = ((1u64 << parts) - 1) & !(s & PART);
                let pick = [free & pref.0, free & pref.1, free]
                    .into_iter()
                    .find(|&m| m != 0)?;
                let k = pick.trailing_zeros() as usize;
                (k, s | 1 << k)
            } else {
                let k = (s & PART) as usize;
                if k >= parts {
                    return None;
                }
                (k, s + 1)
            };
            match self.state.compare_exchange_weak(s, next, AcqRel, Acquire) {
                Ok(_) => return Some(k),
                Err(now) => s = now,
            }
        }
    }

    /// Runs the parts of epoch `e` this thread can claim; a panic is recorded, not unwound
    /// (the leader re-raises it once every part is done).
    fn work(&self, e: u64, job: JobRef, member: usize) {
        if self.fixed > 1 {
            // static schedule (profiling): parts member, member + fixed, ...; the leader waits
            // for every part of epoch `e`, so the job stays alive
            for k in (member..job.parts).step_by(self.fixed) {
                // SAFETY: as below (the leader waits for this part)
                let f = unsafe { &*job.f };
                if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(k))).is_err() {
                    self.panicked.store(true, Relaxed);
                }
                self.done.fetch_add(1, Release);
            }
            return;
        }
        let pref = self.preference(job, member);
        while let Some(k) = self.claim(e, job.parts, pref) {
            // SAFETY: a claim of epoch `e` succeeded, so the leader is inside the
            // `parallel` call of epoch `e` and waits for this part: the job is alive.
            let f = unsafe { &*job.f };
            if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(k))).is_err() {
                self.panicked.store(true, Relaxed);
            }
            self.done.fetch_add(1, Release);
        }
    }

    /// Runs `f(k)` for every `k` in `0..parts` on the team, returning when all are done; parts
    /// `0..homed` go first to their home member `k % members` (see [`for_parts_homed`]).
    /// Leader only (the thread of [`with_team`]).
    pub(crate) fn parallel(&self, parts: usize, homed: usize, f: &Job<'_>) {
        if parts <= 1 {
            if parts == 1 {
                f(0);
            }
            return;
        }
        let e = (self.epoch.get() + 1) & ((1 << (64 - EPOCH_SHIFT)) - 1);
        self.epoch.set(e);
        // not ready: no new reader can pass, wait for those still holding the old job
        self.state.store(e << EPOCH_SHIFT, SeqCst);
        while self.readers.load(SeqCst) != 0 {
            std::hint::spin_loop();
        }
        // SAFETY: the lifetime is erased for storage only; the job is called only through a
        // claim of this epoch, and this call returns only after every part of it is done.
        let f_static = unsafe {
            std::mem::transmute::<*const Job<'_>, *const Job<'static>>(f as *const Job<'_>)
        };
        let job = JobRef {
            f: f_static,
            parts,
            homed,
        };
        // SAFETY: no reader (checked above, and none can enter before `READY` is set)
        unsafe { *self.job.get() = job };
        self.done.store(0, Relaxed);
        self.state.store(e << EPOCH_SHIFT | READY, SeqCst);
        self.work(e, job, 0);
        let mut spins = 0u32;
        while self.done.load(Acquire) != parts {
            // a helper still runs a part: spin, then yield if it takes long (it may have been
            // descheduled on a busy machine)
            spins = spins.saturating_add(1);
            if spins < SPINS {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
        if self.panicked.swap(false, Relaxed) {
            panic!("a part of a parallel stage of the step loop panicked");
        }
    }

    /// The helper loop of member `member` (1.., in spawn order): serve the leader's stages
    /// until [`Team::stop`].
    pub(crate) fn help(&self, member: usize) {
        let mut served = 0u64;
        let mut idle = 0u32;
        loop {
            let s = self.state.load(Acquire);
            let e = s >> EPOCH_SHIFT;
            if s & READY != 0 && e != served {
                self.readers.fetch_add(1, SeqCst);
                let s2 = self.state.load(SeqCst);
                if s2 >> EPOCH_SHIFT == e && s2 & READY != 0 {
                    // SAFETY: registered as a reader while epoch `e` is ready: the leader
                    // does not write the job until the reader count is back to zero.
                    let job = unsafe { *self.job.get() };
                    self.work(e, job, member);
                }
                self.readers.fetch_sub(1, SeqCst);
                served = e;
                idle = 0;
                continue;
            }
            if self.stop.load(Acquire) {
                return;
            }
            idle = idle.saturating_add(1);
            if idle < SPINS {
                std::hint::spin_loop();
            } else if rayon::yield_now() == Some(rayon::Yield::Executed) {
                // shared the pool's pending work (e.g. a neighbour rebuild's parallel loops)
                idle = 0;
            } else {
                // nothing to do for a while: let other threads of the machine run (on an idle
                // core this returns at once, so the helper stays within a microsecond or two)
                std::thread::yield_now();
            }
        }
    }

    /// Tells the helpers to return.
    pub(crate) fn stop(&self) {
        self.stop.store(true, Release);
    }
}

thread_local! {
    /// The team this thread leads, if any (null otherwise, and while it runs a stage).
    static CURRENT: Cell<*const Team> = const { Cell::new(std::ptr::null()) };
    /// Whether [`for_parts`] runs its parts in order on this thread (see [`serially`]).
    static SERIAL: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f` with [`for_parts`] called from this thread running every part in order on it:
/// for a scene too small to gain from a second thread, where handing a stage of a few
/// microseconds to the pool costs more than the stage. The parts, and so the bits, are those
/// of the parallel run.
pub(crate) fn serially<R>(f: impl FnOnce() -> R) -> R {
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            SERIAL.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(SERIAL.with(|c| c.replace(true)));
    f()
}

/// Runs `f` with this thread as the leader of `team`: [`for_parts`] called from this thread
/// (and not from inside a stage) runs on the team.
pub(crate) fn with_team<R>(team: &Team, f: impl FnOnce() -> R) -> R {
    struct Restore(*const Team);
    impl Drop for Restore {
        fn drop(&mut self) {
            CURRENT.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(CURRENT.with(|c| c.replace(team)));
    f()
}

/// Runs `f(k)` for every `k` in `0..parts`, in parallel: on the team this thread leads, or
/// else on the rayon pool. The parts must not depend on each other. Every part has a home
/// member (see [`for_parts_homed`]).
pub(crate) fn for_parts(parts: usize, f: &(dyn Fn(usize) + Sync)) {
    for_parts_homed(parts, parts, f);
}

/// [`for_parts`] where only the parts `0..homed` have a home member on a team: member
/// `k % members` (the leader is member 0) claims part `k` before any other part, and the
/// others take it only once they have run out of their own and of the unhomed parts (a late or
/// absent helper never holds a stage up). Stages cut the same way, part `k` being the same
/// particles from stage to stage (a block of the force passes and of the kick-drift pass), so
/// run on the same thread, and the particles' arrays stay in that core's caches: with the parts
/// going to whichever member came first, the leader and the helper swapped blocks from one stage
/// to the next about as often as not (counted on the 5k bed), and each swap moves a block's
/// arrays between the cores. Which thread runs a part changes no result.
pub(crate) fn for_parts_homed(parts: usize, homed: usize, f: &(dyn Fn(usize) + Sync)) {
    if SERIAL.with(|c| c.get()) {
        (0..parts).for_each(f);
        return;
    }
    let team = CURRENT.with(|c| c.get());
    if team.is_null() {
        use rayon::prelude::*;
        if parts <= 1 {
            (0..parts).for_each(f);
        } else {
            (0..parts).into_par_iter().for_each(f);
        }
        return;
    }
    // a stage run from inside a stage goes to rayon, not to the busy team
    let _inside = with_null();
    // SAFETY: CURRENT holds a team only inside `with_team`, which borrows it
    unsafe { &*team }.parallel(parts, homed, f);
}

/// Clears [`CURRENT`] until the guard drops.
fn with_null() -> impl Drop {
    struct Restore(*const Team);
    impl Drop for Restore {
        fn drop(&mut self) {
            CURRENT.with(|c| c.set(self.0));
        }
    }
    Restore(CURRENT.with(|c| c.replace(std::ptr::null())))
}

/// A mutable slice shared by the parts of a stage, each of which takes a disjoint range.
pub(crate) struct Shared<T> {
    ptr: *mut T,
    len: usize,
}

// SAFETY: parts take disjoint ranges (the caller's contract of `range`)
unsafe impl<T: Send> Sync for Shared<T> {}
unsafe impl<T: Send> Send for Shared<T> {}

impl<T> Shared<T> {
    pub(crate) fn new(s: &mut [T]) -> Self {
        Self {
            ptr: s.as_mut_ptr(),
            len: s.len(),
        }
    }

    /// Element `i`.
    ///
    /// # Safety
    /// `i` must be in bounds; no two live results (of `at` or [`Shared::range`]) may alias, and
    /// the slice given to [`Shared::new`] must outlive them and not be used otherwise meanwhile.
    #[allow(clippy::mut_from_ref)]
    #[inline]
    pub(crate) unsafe fn at(&self, i: usize) -> &mut T {
        // checked in debug builds only: the callers index with maps they maintain (a hot path)
        debug_assert!(i < self.len, "index {i} of {}", self.len);
        &mut *self.ptr.add(i)
    }

    /// All the elements, to read.
    ///
    /// # Safety
    /// No result of [`Shared::range`] may be live meanwhile, and the slice given to
    /// [`Shared::new`] must outlive the result and not be used otherwise meanwhile.
    pub(crate) unsafe fn all(&self) -> &[T] {
        if self.len == 0 {
            return &[];
        }
        std::slice::from_raw_parts(self.ptr, self.len)
    }

    /// The elements `lo..hi` (clamped to an empty slice for an empty array).
    ///
    /// # Safety
    /// No two live results may overlap, and the slice given to [`Shared::new`] must outlive
    /// them and not be used otherwise meanwhile.
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn range(&self, lo: usize, hi: usize) -> &mut [T] {
        if self.len == 0 {
            return &mut [];
        }
        assert!(
            lo <= hi && hi <= self.len,
            "range {lo}..{hi} of {}",
            self.len
        );
        std::slice::from_raw_parts_mut(self.ptr.add(lo), hi - lo)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every part runs exactly once per stage, over many stages, with helpers or without.
    #[test]
    fn every_part_runs_once() {
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let team = Team::new(threads);
                rayon::scope(|s| {
                    for m in 1..threads {
                        let team = &team;
                        s.spawn(move |_| team.help(m));
                    }
                    with_team(&team, || {
                        for stage in 0..2000usize {
                            // masked claims up to 32 parts, counted ones beyond
                            let parts = 1 + stage % 5 + 30 * (stage % 3 == 2) as usize;
                            let hits: Vec<AtomicUsize> =
                                (0..parts).map(|_| AtomicUsize::new(0)).collect();
                            for_parts_homed(parts, stage % 4, &|k| {
                                hits[k].fetch_add(k + stage, Relaxed);
                            });
                            for (k, h) in hits.iter().enumerate() {
                                assert_eq!(h.load(Relaxed), k + stage, "stage {stage}");
                            }
                        }
                    });
                    team.stop();
                });
            });
        }
    }

    /// The claim order: a member's own homed parts first (lowest first), then the unhomed ones,
    /// then the other members' homed ones; a claim of another epoch, or of a stage not ready,
    /// fails. Three members, seven parts, the first five homed (member 0: parts 0 and 3;
    /// member 1: 1 and 4; member 2: 2), 5 and 6 unhomed.
    #[test]
    fn claims_go_home_first() {
        let team = Team::new(3);
        let f: &Job<'static> = &noop;
        let job = JobRef {
            f,
            parts: 7,
            homed: 5,
        };
        let e = 5u64;
        team.state.store(e << EPOCH_SHIFT | READY, SeqCst);
        let pref = |m: usize| team.preference(job, m);
        assert_eq!(pref(0), (0b01001, 0b1100000));
        assert_eq!(pref(2), (0b00100, 0b1100000));
        assert_eq!(team.claim(e + 1, 7, pref(1)), None);
        let order: Vec<Option<usize>> = [1, 1, 1, 0, 1, 1, 2, 1]
            .iter()
            .map(|&m| team.claim(e, 7, pref(m)))
            .collect();
        assert_eq!(
            order,
            [
                Some(1),
                Some(4),
                Some(5),
                Some(0),
                Some(6),
                Some(2),
                Some(3),
                None
            ]
        );
        team.state.store(e << EPOCH_SHIFT, SeqCst);
        assert_eq!(team.claim(e, 7, pref(0)), None);
        // a stage of more than MASK_PARTS parts: in order, whoever asks
        team.state.store(e << EPOCH_SHIFT | READY, SeqCst);
        let big = JobRef { parts: 40, ..job };
        assert_eq!(team.preference(big, 1), (0, 0));
        assert_eq!(team.claim(e, 40, (0, 0)), Some(0));
        assert_eq!(team.claim(e, 40, (0, 0)), Some(1));
    }
}
