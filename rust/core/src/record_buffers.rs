//! Recycled record buffers.
//!
//! A SET1 run records 6.5 MB in nine columns of about 780 kB. glibc serves blocks of that size
//! with fresh `mmap`s and returns them to the kernel when freed, so in a plain Python process
//! every run paid about 1,600 page faults (some 2 ms of an 11 ms call) to have the kernel hand
//! the same amount of zeroed memory back. The Python layer returns the buffers behind a result's
//! arrays here when the arrays are garbage-collected ([`give_back`]), and the next run's
//! [`take`] reuses them, already mapped.
//!
//! The pool holds at most [`MAX_POOLED_BYTES`] in at most [`MAX_BUFFERS`] buffers; a buffer
//! smaller than [`MIN_POOLED_BYTES`] is never pooled (the allocator serves those from its own
//! free lists), and [`take`] only hands out a buffer of at most twice the requested capacity,
//! so a short run does not pin a long run's memory. Core users who never give buffers back
//! simply allocate, as before.

use std::sync::Mutex;

/// Most memory the pool keeps (bytes).
pub const MAX_POOLED_BYTES: usize = 64 << 20;
/// Most buffers the pool keeps.
pub const MAX_BUFFERS: usize = 64;
/// Smallest buffer worth pooling (bytes).
pub const MIN_POOLED_BYTES: usize = 64 << 10;

/// Buffers kept for reuse, with the bounds above.
#[derive(Debug, Default)]
pub struct BufferPool {
    buffers: Vec<Vec<f64>>,
}

fn bytes(v: &Vec<f64>) -> usize {
    v.capacity() * std::mem::size_of::<f64>()
}

impl BufferPool {
    /// An empty pool.
    pub const fn new() -> Self {
        Self {
            buffers: Vec::new(),
        }
    }

    /// An empty buffer with room for `n` values, if one fits (capacity in `n..=2 n`).
    pub fn take(&mut self, n: usize) -> Option<Vec<f64>> {
        if n.saturating_mul(std::mem::size_of::<f64>()) < MIN_POOLED_BYTES {
            return None;
        }
        let best = self
            .buffers
            .iter()
            .enumerate()
            .filter(|(_, v)| v.capacity() >= n && v.capacity() <= n.saturating_mul(2))
            .min_by_key(|(_, v)| v.capacity())
            .map(|(i, _)| i)?;
        let mut v = self.buffers.swap_remove(best);
        v.clear();
        Some(v)
    }

    /// Keep `v` for a later [`BufferPool::take`]; it is dropped instead if it is small or the pool is
    /// full.
    pub fn give_back(&mut self, v: Vec<f64>) {
        if bytes(&v) >= MIN_POOLED_BYTES
            && self.buffers.len() < MAX_BUFFERS
            && self.bytes() + bytes(&v) <= MAX_POOLED_BYTES
        {
            self.buffers.push(v);
        }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.buffers.iter().map(bytes).sum()
    }
}

/// The process's pool, shared by every run and thread.
static POOL: Mutex<BufferPool> = Mutex::new(BufferPool::new());

fn shared() -> std::sync::MutexGuard<'static, BufferPool> {
    // A poisoned lock only means a thread panicked while holding it: the list is still valid.
    POOL.lock().unwrap_or_else(|e| e.into_inner())
}

/// [`BufferPool::take`] from the process's pool.
pub fn take(n: usize) -> Option<Vec<f64>> {
    if n.saturating_mul(std::mem::size_of::<f64>()) < MIN_POOLED_BYTES {
        return None; // without taking the lock
    }
    shared().take(n)
}

/// [`BufferPool::give_back`] to the process's pool.
pub fn give_back(v: Vec<f64>) {
    if bytes(&v) >= MIN_POOLED_BYTES {
        shared().give_back(v);
    }
}

/// Bytes the process's pool holds.
pub fn pooled_bytes() -> usize {
    shared().bytes()
}

/// Free every buffer of the process's pool.
pub fn clear() {
    shared().buffers.clear();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_are_reused_within_bounds() {
        let mut pool = BufferPool::new();
        let n = 100_000; // 800 kB
        let mut v = Vec::with_capacity(n);
        v.extend((0..n).map(|i| i as f64));
        let ptr = v.as_ptr();
        pool.give_back(v);
        assert_eq!(pool.bytes(), 8 * n);
        // Too large a request, or one the buffer would be over twice the size for: no.
        assert!(pool.take(n + 1).is_none());
        assert!(pool.take(n / 3).is_none());
        // A fitting one gets the same memory, emptied.
        let w = pool.take(n - 10).expect("pooled buffer");
        assert_eq!((w.as_ptr(), w.len()), (ptr, 0));
        assert_eq!(pool.bytes(), 0);
        // Small buffers are not kept, and the pool stops at its byte bound.
        pool.give_back(Vec::with_capacity(100));
        assert_eq!(pool.bytes(), 0);
        let big = MAX_POOLED_BYTES / 8 / 2 + 1;
        pool.give_back(Vec::with_capacity(big));
        pool.give_back(Vec::with_capacity(big));
        assert_eq!(pool.bytes(), 8 * big);
        assert!(pool.take(100).is_none()); // under the pooling size: the caller allocates
                                           // The smallest fitting buffer is chosen.
        pool.give_back(Vec::with_capacity(n));
        assert_eq!(pool.take(n).map(|v| v.capacity()), Some(n));
    }

    #[test]
    fn the_pool_keeps_at_most_max_buffers() {
        let mut pool = BufferPool::new();
        for _ in 0..MAX_BUFFERS + 5 {
            pool.give_back(Vec::with_capacity(MIN_POOLED_BYTES / 8));
        }
        assert_eq!(pool.buffers.len(), MAX_BUFFERS);
    }
}
