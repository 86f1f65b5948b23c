//! The priority gate of a scheduled sweep run (`run.rs`): at most `n` solves run at
//! once, and a freed slot goes to the waiting solve of the chain with the most work
//! left.
//!
//! A continuation chain is sequential (each point starts from the one before), so
//! with more chains than cores a work-stealing pool leaves whichever chain is longest
//! to finish alone: measured on the Table 1 sweeps, the stiffness chain ran its
//! backward pass on one core for the last ~3 s. Run as threads of their own, with
//! every solve passing this gate, the chains and the default-guess solves ahead of
//! them share the cores longest-remaining-work first instead: a chain's expected
//! seconds left are its solves left (estimated at the start) times its mean solve
//! time so far (the mean of all chains' solves before its first one). Ties go to the
//! earlier chain, then to a chain's own solves before its solves ahead, then by
//! point ([`Priority`]).
//!
//! A slot is held only while a solve runs, and a solve taken on by another thread is
//! waited for holding none (see `DefaultSolves`), so the gate cannot deadlock. The
//! order of solves changes only wall times: every solve is deterministic and each
//! chain's logic is sequential.

use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::Instant;

/// Which solve asks for a slot: its chain's index in the run, its kind and its
/// point. Compared after the chains' work left (see the module's notes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(super) struct Priority {
    pub chain: usize,
    pub kind: Kind,
    pub point: usize,
}

/// Within a chain, its own solves (its continuation waits on each) come before the
/// default-guess solves computed ahead of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum Kind {
    Chain,
    Ahead,
}

/// At most `n` solves at once, granted to the chain with the most work left.
pub(super) struct Gate {
    state: Mutex<State>,
    freed: Condvar,
}

struct State {
    free: usize,
    waiting: Vec<(Priority, u64)>,
    next_ticket: u64,
    chains: Vec<Load>,
}

/// A chain's solves: how many are still expected, how many ran and for how long.
#[derive(Clone, Copy)]
struct Load {
    left: usize,
    done: usize,
    seconds: f64,
}

impl State {
    /// Chain `c`'s expected seconds of solves left.
    fn work_left(&self, c: usize) -> f64 {
        let l = &self.chains[c];
        let mean = if l.done > 0 {
            l.seconds / l.done as f64
        } else {
            let (n, s) = self
                .chains
                .iter()
                .fold((0, 0.0), |(n, s), l| (n + l.done, s + l.seconds));
            if n > 0 {
                s / n as f64
            } else {
                1.0
            }
        };
        mean * l.left as f64
    }

    /// The waiting solve to grant next.
    fn first(&self) -> Option<(Priority, u64)> {
        self.waiting.iter().copied().min_by(|a, b| {
            let (la, lb) = (self.work_left(a.0.chain), self.work_left(b.0.chain));
            lb.total_cmp(&la).then(a.cmp(b))
        })
    }
}

/// A running solve's slot, given back on drop.
pub(super) struct Slot<'a>(&'a Gate);

impl Gate {
    /// A gate of `n` ≥ 1 slots for chains expected to run `solves[c]` solves each.
    pub(super) fn new(n: usize, solves: &[usize]) -> Gate {
        Gate {
            state: Mutex::new(State {
                free: n.max(1),
                waiting: Vec::new(),
                next_ticket: 0,
                chains: solves
                    .iter()
                    .map(|&left| Load {
                        left,
                        done: 0,
                        seconds: 0.0,
                    })
                    .collect(),
            }),
            freed: Condvar::new(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // the state stays consistent whatever panicked while holding the lock
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Wait for a slot: until one is free and this solve is the one to grant next.
    pub(super) fn acquire(&self, priority: Priority) -> Slot<'_> {
        let mut s = self.lock();
        let me = (priority, s.next_ticket);
        s.next_ticket += 1;
        s.waiting.push(me);
        while !(s.free > 0 && s.first() == Some(me)) {
            s = self.freed.wait(s).unwrap_or_else(|e| e.into_inner());
        }
        s.waiting.retain(|w| *w != me);
        s.free -= 1;
        if s.free > 0 {
            // another slot is free: the next waiter in line may take it
            self.freed.notify_all();
        }
        Slot(self)
    }

    /// The chains, the one with the most work left first (ties: the earlier chain).
    pub(super) fn by_work_left(&self) -> Vec<usize> {
        let s = self.lock();
        let mut order: Vec<usize> = (0..s.chains.len()).collect();
        order.sort_by(|&a, &b| s.work_left(b).total_cmp(&s.work_left(a)).then(a.cmp(&b)));
        order
    }

    /// Run the solve `f` holding a slot of `priority` (see [`Slot::run`]).
    pub(super) fn run<T>(&self, priority: Priority, f: impl FnOnce() -> T) -> T {
        self.acquire(priority).run(priority.chain, f)
    }
}

impl Slot<'_> {
    /// Run chain `chain`'s solve `f` in this slot, count its time to the chain, and
    /// give the slot back.
    pub(super) fn run<T>(self, chain: usize, f: impl FnOnce() -> T) -> T {
        let t0 = Instant::now();
        let out = f();
        let dt = t0.elapsed().as_secs_f64();
        let mut s = self.0.lock();
        let l = &mut s.chains[chain];
        l.left = l.left.saturating_sub(1);
        l.done += 1;
        l.seconds += dt;
        drop(s);
        out
    }
}

impl Drop for Slot<'_> {
    fn drop(&mut self) {
        let mut s = self.0.lock();
        s.free += 1;
        drop(s);
        self.0.freed.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Arc;
    use std::time::Duration;

    fn prio(chain: usize, kind: Kind, point: usize) -> Priority {
        Priority { chain, kind, point }
    }

    #[test]
    fn never_more_solves_than_slots_at_once() {
        let gate = Gate::new(2, &[5, 5, 5]);
        let (running, most) = (AtomicUsize::new(0), AtomicUsize::new(0));
        std::thread::scope(|sc| {
            for t in 0..6 {
                let (gate, running, most) = (&gate, &running, &most);
                sc.spawn(move || {
                    for i in 0..5 {
                        gate.run(prio(t % 3, Kind::Chain, i), || {
                            let now = running.fetch_add(1, Ordering::SeqCst) + 1;
                            most.fetch_max(now, Ordering::SeqCst);
                            std::thread::sleep(Duration::from_millis(2));
                            running.fetch_sub(1, Ordering::SeqCst);
                        });
                    }
                });
            }
        });
        assert_eq!(most.load(Ordering::SeqCst), 2);
    }

    /// The order in which `waiters` (chain, kind, point) get the one slot of a gate
    /// with the chains' `load` (solves left, solves done, their seconds), all of
    /// them queued while the slot is held.
    fn grant_order(load: &[(usize, usize, f64)], waiters: &[(usize, Kind, usize)]) -> Vec<usize> {
        let gate = Arc::new(Gate::new(1, &vec![0; load.len()]));
        for (l, &(left, done, seconds)) in gate.lock().chains.iter_mut().zip(load) {
            *l = Load {
                left,
                done,
                seconds,
            };
        }
        let order = Arc::new(Mutex::new(Vec::new()));
        let held = gate.acquire(prio(0, Kind::Chain, 0));
        let handles: Vec<_> = waiters
            .iter()
            .enumerate()
            .map(|(i, &(chain, kind, point))| {
                let (g, order) = (Arc::clone(&gate), Arc::clone(&order));
                let h = std::thread::spawn(move || {
                    // the grants themselves add no load: acquire, not run
                    let _slot = g.acquire(prio(chain, kind, point));
                    order.lock().unwrap().push(i);
                });
                // each waiter in the queue before the next one starts
                while gate.lock().waiting.len() <= i {
                    std::thread::yield_now();
                }
                h
            })
            .collect();
        drop(held);
        for h in handles {
            h.join().unwrap();
        }
        let order = order.lock().unwrap().clone();
        order
    }

    #[test]
    fn equal_loads_go_by_chain_then_kind_then_point() {
        let order = grant_order(
            &[(3, 0, 0.0), (3, 0, 0.0)],
            &[
                (1, Kind::Chain, 0),
                (0, Kind::Ahead, 4),
                (0, Kind::Ahead, 2),
                (0, Kind::Chain, 9),
            ],
        );
        assert_eq!(order, vec![3, 2, 1, 0]);
    }

    #[test]
    fn the_chain_with_the_most_work_left_goes_first() {
        // chain 0: 4 solves left at 0.1 s; chain 1: 2 left at 0.5 s; chain 2: 10
        // left, none run yet (the mean of all solves so far, 0.3 s)
        let order = grant_order(
            &[(4, 2, 0.2), (2, 2, 1.0), (10, 0, 0.0)],
            &[
                (0, Kind::Chain, 0),
                (1, Kind::Ahead, 3),
                (2, Kind::Ahead, 1),
            ],
        );
        assert_eq!(order, vec![2, 1, 0]);
    }

    #[test]
    fn chains_are_listed_by_work_left() {
        let gate = Gate::new(1, &[4, 2, 10, 0]);
        for (l, (done, seconds)) in
            gate.lock()
                .chains
                .iter_mut()
                .zip([(2, 0.2), (2, 1.0), (0, 0.0), (1, 9.0)])
        {
            l.done = done;
            l.seconds = seconds;
        }
        // 0.4, 1.0, 10 × (10.2 / 5) and nothing left
        assert_eq!(gate.by_work_left(), vec![2, 1, 0, 3]);
    }
}
