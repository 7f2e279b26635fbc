//! Eight `f64` lanes and their masks: the values of the hot passes.
//!
//! A [`V8`] is eight links (or nodes) side by side; every operation is the
//! same IEEE operation on each lane, written so that the compiler emits one
//! vector instruction for it (one AVX-512, two AVX2 or four SSE2
//! registers). A comparison gives an [`M8`] of all-ones or all-zero lanes,
//! which selects lane by lane. `max`/`min` return the second operand when
//! the lanes compare unordered or equal, as the x86 instructions do, so
//! every vector path gives the same bits.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes per value.
pub const LANES: usize = 8;

/// Eight `f64` lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct V8(pub [f64; LANES]);

/// Eight lane masks: all bits set (true) or clear (false).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct M8(pub [u64; LANES]);

macro_rules! lanewise {
    ($a:expr, $b:expr, $op:tt) => {{
        let (a, b) = ($a.0, $b.0);
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = a[l] $op b[l];
        }
        V8(r)
    }};
}

impl Add for V8 {
    type Output = V8;
    #[inline(always)]
    fn add(self, o: V8) -> V8 {
        lanewise!(self, o, +)
    }
}

impl Sub for V8 {
    type Output = V8;
    #[inline(always)]
    fn sub(self, o: V8) -> V8 {
        lanewise!(self, o, -)
    }
}

impl Mul for V8 {
    type Output = V8;
    #[inline(always)]
    fn mul(self, o: V8) -> V8 {
        lanewise!(self, o, *)
    }
}

impl Div for V8 {
    type Output = V8;
    #[inline(always)]
    fn div(self, o: V8) -> V8 {
        lanewise!(self, o, /)
    }
}

impl Mul<f64> for V8 {
    type Output = V8;
    #[inline(always)]
    fn mul(self, o: f64) -> V8 {
        self * V8::splat(o)
    }
}

impl Mul<V8> for f64 {
    type Output = V8;
    #[inline(always)]
    fn mul(self, o: V8) -> V8 {
        V8::splat(self) * o
    }
}

impl Add<f64> for V8 {
    type Output = V8;
    #[inline(always)]
    fn add(self, o: f64) -> V8 {
        self + V8::splat(o)
    }
}

impl Sub<V8> for f64 {
    type Output = V8;
    #[inline(always)]
    fn sub(self, o: V8) -> V8 {
        V8::splat(self) - o
    }
}

impl Neg for V8 {
    type Output = V8;
    #[inline(always)]
    fn neg(self) -> V8 {
        V8(self.0.map(|x| -x))
    }
}

macro_rules! compare {
    ($name:ident, $op:tt) => {
        #[doc = concat!("Lane by lane `self ", stringify!($op), " o`.")]
        #[inline(always)]
        pub fn $name(self, o: V8) -> M8 {
            let mut r = [0u64; LANES];
            for l in 0..LANES {
                r[l] = if self.0[l] $op o.0[l] { u64::MAX } else { 0 };
            }
            M8(r)
        }
    };
}

// Lanes by index: the loops the vectorizer turns into one instruction.
#[allow(clippy::needless_range_loop)]
impl V8 {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> V8 {
        V8([x; LANES])
    }

    /// Lanes `s[k..k + 8]`.
    #[inline(always)]
    pub fn load(s: &[f64], k: usize) -> V8 {
        V8(s[k..k + LANES].try_into().expect("eight lanes"))
    }

    /// The first `n` lanes from `s[k..]`, the rest `pad`.
    #[inline(always)]
    pub fn load_partial(s: &[f64], k: usize, n: usize, pad: f64) -> V8 {
        let mut v = [pad; LANES];
        v[..n].copy_from_slice(&s[k..k + n]);
        V8(v)
    }

    /// Stores the lanes into `s[k..k + 8]`.
    #[inline(always)]
    pub fn store(self, s: &mut [f64], k: usize) {
        s[k..k + LANES].copy_from_slice(&self.0);
    }

    /// Stores the first `n` lanes into `s[k..]`.
    #[inline(always)]
    pub fn store_partial(self, s: &mut [f64], k: usize, n: usize) {
        s[k..k + n].copy_from_slice(&self.0[..n]);
    }

    /// `f` of each lane (`f` a scalar law function, inlined lane by lane).
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> V8 {
        V8(self.0.map(f))
    }

    /// Lane by lane square root (IEEE, correctly rounded).
    #[inline(always)]
    pub fn sqrt(self) -> V8 {
        V8(self.0.map(f64::sqrt))
    }

    /// Lane by lane `self > o ? self : o`.
    #[inline(always)]
    pub fn max(self, o: V8) -> V8 {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = if self.0[l] > o.0[l] {
                self.0[l]
            } else {
                o.0[l]
            };
        }
        V8(r)
    }

    compare!(gt, >);
    compare!(ne, !=);

    /// The largest lane (`self > o ? self : o` from the first).
    #[inline(always)]
    pub fn max_lane(self) -> f64 {
        let a = self.0;
        let m = |x: f64, y: f64| if x > y { x } else { y };
        m(
            m(m(a[0], a[4]), m(a[2], a[6])),
            m(m(a[1], a[5]), m(a[3], a[7])),
        )
    }

    /// The lanes added in a fixed tree.
    #[inline(always)]
    pub fn sum(self) -> f64 {
        let a = self.0;
        ((a[0] + a[4]) + (a[2] + a[6])) + ((a[1] + a[5]) + (a[3] + a[7]))
    }
}

// Lanes by index: the loops the vectorizer turns into one instruction.
#[allow(clippy::needless_range_loop)]
impl M8 {
    /// Every lane false.
    #[inline(always)]
    pub fn none() -> M8 {
        M8([0; LANES])
    }

    /// Lane by lane and.
    #[inline(always)]
    pub fn and(self, o: M8) -> M8 {
        let mut r = [0u64; LANES];
        for l in 0..LANES {
            r[l] = self.0[l] & o.0[l];
        }
        M8(r)
    }

    /// Whether any lane is true.
    #[inline(always)]
    pub fn any(self) -> bool {
        let a = self.0;
        (((a[0] | a[4]) | (a[2] | a[6])) | ((a[1] | a[5]) | (a[3] | a[7]))) != 0
    }

    /// Lane by lane: `a` where true, else `b`.
    #[inline(always)]
    pub fn select(self, a: V8, b: V8) -> V8 {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = f64::from_bits((a.0[l].to_bits() & self.0[l]) | (b.0[l].to_bits() & !self.0[l]));
        }
        V8(r)
    }

    /// Bit `l` set where lane `l` is true.
    #[inline(always)]
    pub fn bits(self) -> u32 {
        let mut b = 0u32;
        for l in 0..LANES {
            b |= ((self.0[l] != 0) as u32) << l;
        }
        b
    }
}
