//! FNV-1a, 64 bits: the one hash maille writes into files (a sweep case's
//! folder name, a checkpoint's checksum and scenario fingerprint, the
//! streamed files a checkpoint vouches for).
//!
//! ```text
//! h₀ = 0xcbf29ce484222325,   hₖ₊₁ = (hₖ ⊕ bₖ) · 0x100000001b3  (mod 2⁶⁴)
//! ```
//!
//! Each step is a bijection of the state for a given byte, so any change
//! confined to one byte always changes the hash; it is not a cryptographic
//! hash (a deliberate forgery is not what it guards against).

/// A running FNV-1a hash.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fnv1a(pub u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Feeds `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        let mut h = self.0;
        for &b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        self.0 = h;
    }

    /// The hash of `bytes`.
    pub fn of(bytes: &[u8]) -> u64 {
        let mut h = Self::default();
        h.update(bytes);
        h.0
    }
}
