//! A slice cut into consecutive parts, one per member of a [`super::team::Team`]:
//! each member takes its own part mutably, once, during a phase.
//!
//! This is how a phase's code stays safe Rust: an array a phase writes is
//! lent as [`Parts`] (member `m` gets `cuts[m]..cuts[m + 1]`), the arrays it
//! only reads are lent as plain shared slices. Taking a part twice panics,
//! so no two `&mut` can alias.

use std::marker::PhantomData;
use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

/// Most members a team may have (the bits of the taken-mask).
pub(crate) const MAX_MEMBERS: usize = 256;

/// `slice` cut at `cuts` (`cuts[0] = 0 ≤ cuts[1] ≤ … ≤ cuts[n] = len`): `n`
/// parts, member `m` owning `cuts[m]..cuts[m + 1]`.
pub(crate) struct Parts<'a, T> {
    ptr: *mut T,
    cuts: &'a [usize],
    taken: [AtomicU64; MAX_MEMBERS / 64],
    _borrow: PhantomData<&'a mut [T]>,
}

// SAFETY: a `Parts` hands each part to at most one taker (the taken-mask),
// and the parts are disjoint (checked in `new`): sharing it between threads
// is sharing disjoint `&mut [T]`, which is sound for `T: Send`.
unsafe impl<T: Send> Sync for Parts<'_, T> {}
unsafe impl<T: Send> Send for Parts<'_, T> {}

impl<'a, T> Parts<'a, T> {
    /// Lends `slice` in the parts `cuts` gives. Panics unless the cuts start
    /// at 0, never decrease and end at `slice.len()`, and there are at most
    /// [`MAX_MEMBERS`] parts.
    pub fn new(slice: &'a mut [T], cuts: &'a [usize]) -> Self {
        assert!(
            cuts.first() == Some(&0)
                && cuts.last() == Some(&slice.len())
                && cuts.windows(2).all(|w| w[0] <= w[1])
                && cuts.len() <= MAX_MEMBERS + 1,
            "parts must cover the slice in order"
        );
        Self {
            ptr: slice.as_mut_ptr(),
            cuts,
            taken: Default::default(),
            _borrow: PhantomData,
        }
    }

    /// The indices of part `m` in the whole slice.
    pub fn range(&self, m: usize) -> Range<usize> {
        self.cuts[m]..self.cuts[m + 1]
    }

    /// Part `m`, mutably. Panics if it was taken already, or does not exist.
    pub fn take(&self, m: usize) -> &'a mut [T] {
        let r = self.range(m);
        let bit = 1u64 << (m % 64);
        let before = self.taken[m / 64].fetch_or(bit, Ordering::Relaxed);
        assert!(before & bit == 0, "part {m} taken twice");
        // SAFETY: `r` lies within the slice (checked in `new`), parts are
        // disjoint, and this part has not been handed out before.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(r.start), r.len()) }
    }
}

#[cfg(test)]
mod tests {
    use super::Parts;

    #[test]
    fn parts_are_the_cuts_and_each_is_taken_once() {
        let mut v: Vec<u32> = (0..10).collect();
        let cuts = [0, 3, 3, 10];
        let parts = Parts::new(&mut v, &cuts);
        let a = parts.take(0);
        let c = parts.take(2);
        assert_eq!(a, &[0, 1, 2]);
        assert!(parts.take(1).is_empty());
        c[0] = 99;
        assert!(std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| parts.take(2))).is_err());
        assert_eq!(v[3], 99);
    }
}
