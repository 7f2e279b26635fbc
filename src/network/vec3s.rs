//! An array of 3-vectors stored as three coordinate arrays.

use glam::DVec3;

/// `n` vectors stored as three arrays `x`, `y`, `z` (struct of arrays), so
/// that the step's passes over nodes and links read and write whole
/// registers of one coordinate at a time.
///
/// Element access is by value: [`Vec3s::get`] builds a [`DVec3`],
/// [`Vec3s::set`] stores one.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Vec3s {
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) z: Vec<f64>,
}

impl Vec3s {
    /// `n` zero vectors.
    pub fn zeros(n: usize) -> Self {
        Self {
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![0.0; n],
        }
    }

    /// Number of vectors.
    #[inline]
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when empty.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Vector `i`. Panics if `i` is out of range, like indexing.
    #[inline(always)]
    pub fn get(&self, i: usize) -> DVec3 {
        DVec3::new(self.x[i], self.y[i], self.z[i])
    }

    /// Sets vector `i` to `v`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, v: DVec3) {
        self.x[i] = v.x;
        self.y[i] = v.y;
        self.z[i] = v.z;
    }

    /// Adds `v` to vector `i`.
    #[inline(always)]
    pub fn add(&mut self, i: usize, v: DVec3) {
        self.x[i] += v.x;
        self.y[i] += v.y;
        self.z[i] += v.z;
    }

    /// Appends `v`.
    pub fn push(&mut self, v: DVec3) {
        self.x.push(v.x);
        self.y.push(v.y);
        self.z.push(v.z);
    }

    /// Sets every vector to `v`.
    pub fn fill(&mut self, v: DVec3) {
        self.x.fill(v.x);
        self.y.fill(v.y);
        self.z.fill(v.z);
    }

    /// The vectors in order, by value.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = DVec3> + '_ {
        (0..self.len()).map(|i| self.get(i))
    }

    /// The vectors as an array of [`DVec3`].
    pub fn to_vec(&self) -> Vec<DVec3> {
        self.iter().collect()
    }

    /// The three coordinate arrays.
    pub fn components(&self) -> [&[f64]; 3] {
        [&self.x, &self.y, &self.z]
    }

    /// The three coordinate arrays, mutable.
    pub fn components_mut(&mut self) -> [&mut [f64]; 3] {
        [&mut self.x, &mut self.y, &mut self.z]
    }
}

impl FromIterator<DVec3> for Vec3s {
    fn from_iter<I: IntoIterator<Item = DVec3>>(iter: I) -> Self {
        let mut v = Self::default();
        for p in iter {
            v.push(p);
        }
        v
    }
}

impl From<&[DVec3]> for Vec3s {
    fn from(v: &[DVec3]) -> Self {
        v.iter().copied().collect()
    }
}
