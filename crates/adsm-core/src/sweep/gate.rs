//! The priority gate of a scheduled sweep run (`run.rs`): at most `n` solves run at
//! once, and a freed slot goes to the waiting solve of highest priority.
//!
//! A continuation chain is sequential (each point starts from the one before), so
//! with more chains than cores a work-stealing pool leaves whichever chain is longest
//! to finish alone: measured on the Table 1 sweeps, the stiffness chain ran its
//! backward pass on one core for the last ~3 s. Run as threads of their own, with
//! every solve passing this gate, the chains and the default-guess solves ahead of
//! them share the cores in priority order instead ([`Priority`]).
//!
//! A slot is held only while a solve runs, and a solve taken on by another thread is
//! waited for holding none (see `DefaultSolves`), so the gate cannot deadlock. The order of solves changes only wall times: every solve is
//! deterministic and each chain's logic is sequential.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::{Condvar, Mutex, MutexGuard};

/// The priority of a solve, lowest first: its chain's index in the run (earlier
/// chains first), then its kind ([`Kind`]), then its point.
///
/// Chain order first: a chain's default-guess solves computed ahead are what lets it
/// run one warm solve after another, so the first chain's outrank the next chains'
/// own solves. On the Table 1 sweeps (stiffness, damping, weight) this gave 12.4 s
/// where the kind first (every chain's own solves before any solve ahead) gave
/// 13.5 s: the three chains then kept both cores, and the stiffness chain solved
/// its default guesses itself.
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

/// At most `n` solves at once, granted in [`Priority`] order (ties: first come).
pub(super) struct Gate {
    state: Mutex<State>,
    freed: Condvar,
}

struct State {
    free: usize,
    waiting: BinaryHeap<Reverse<(Priority, u64)>>,
    next_ticket: u64,
}

/// A running solve's slot, given back on drop.
pub(super) struct Slot<'a>(&'a Gate);

impl Gate {
    /// A gate of `n` ≥ 1 slots.
    pub(super) fn new(n: usize) -> Gate {
        Gate {
            state: Mutex::new(State {
                free: n.max(1),
                waiting: BinaryHeap::new(),
                next_ticket: 0,
            }),
            freed: Condvar::new(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // the state stays consistent whatever panicked while holding the lock
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Wait for a slot: until one is free and no waiting solve has a higher priority.
    pub(super) fn acquire(&self, priority: Priority) -> Slot<'_> {
        let mut s = self.lock();
        let me = Reverse((priority, s.next_ticket));
        s.next_ticket += 1;
        s.waiting.push(me);
        while !(s.free > 0 && s.waiting.peek() == Some(&me)) {
            s = self.freed.wait(s).unwrap_or_else(|e| e.into_inner());
        }
        s.waiting.pop();
        s.free -= 1;
        if s.free > 0 {
            // another slot is free: the next waiter in line may take it
            self.freed.notify_all();
        }
        Slot(self)
    }

    /// Run `f` holding a slot of `priority`.
    pub(super) fn run<T>(&self, priority: Priority, f: impl FnOnce() -> T) -> T {
        let _slot = self.acquire(priority);
        f()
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
        Priority { kind, chain, point }
    }

    #[test]
    fn priorities_order_by_chain_then_kind_then_point() {
        assert!(prio(0, Kind::Ahead, 9) < prio(1, Kind::Chain, 0));
        assert!(prio(1, Kind::Chain, 9) < prio(1, Kind::Ahead, 0));
        assert!(prio(1, Kind::Ahead, 2) < prio(1, Kind::Ahead, 3));
    }

    #[test]
    fn never_more_solves_than_slots_at_once() {
        let gate = Gate::new(2);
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

    #[test]
    fn a_freed_slot_goes_to_the_highest_priority_waiter() {
        let gate = Arc::new(Gate::new(1));
        let order = Arc::new(Mutex::new(Vec::new()));
        let held = gate.acquire(prio(0, Kind::Chain, 0));
        let waiters: Vec<_> = [(2, 0), (1, 5), (1, 2), (3, 1)]
            .into_iter()
            .enumerate()
            .map(|(queued, (chain, point))| {
                let (g, order) = (Arc::clone(&gate), Arc::clone(&order));
                let h = std::thread::spawn(move || {
                    g.run(prio(chain, Kind::Ahead, point), || {
                        order.lock().unwrap().push((chain, point))
                    })
                });
                // each waiter in the queue before the next one starts
                while gate.lock().waiting.len() <= queued {
                    std::thread::yield_now();
                }
                h
            })
            .collect();
        drop(held);
        for h in waiters {
            h.join().unwrap();
        }
        assert_eq!(*order.lock().unwrap(), vec![(1, 2), (1, 5), (2, 0), (3, 1)]);
    }
}
