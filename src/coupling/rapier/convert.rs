//! The sheet is f64; rapier is f64 (`rapier-f64`) or f32 (`rapier-f32`).
//! These conversions are the only place that knows which: everything else
//! in the glue is written once, and a scene written against them builds
//! with either (`vec_out(DVec3::new(0.0, 0.0, -9.81))` is rapier's gravity
//! vector in both).

use glam::{DMat3, DQuat, DVec3};

#[cfg(feature = "rapier-f64")]
mod imp {
    use super::*;
    use crate::rapier::math::{Real, Rotation, Vector};

    /// rapier's vector as the sheet's.
    #[inline(always)]
    pub fn vec_in(v: Vector) -> DVec3 {
        v
    }
    /// The sheet's vector as rapier's.
    #[inline(always)]
    pub fn vec_out(v: DVec3) -> Vector {
        v
    }
    /// rapier's rotation as the sheet's.
    #[inline(always)]
    pub fn quat_in(q: Rotation) -> DQuat {
        q
    }
    /// The sheet's rotation as rapier's.
    #[inline(always)]
    pub fn quat_out(q: DQuat) -> Rotation {
        q
    }
    /// rapier's scalar as f64.
    #[inline(always)]
    pub fn real_in(x: Real) -> f64 {
        x
    }
    /// An f64 as rapier's scalar.
    #[inline(always)]
    pub fn real_out(x: f64) -> Real {
        x
    }
}

#[cfg(all(feature = "rapier-f32", not(feature = "rapier-f64")))]
mod imp {
    use super::*;
    use crate::rapier::math::{Real, Rotation, Vector};

    /// rapier's vector as the sheet's.
    #[inline(always)]
    pub fn vec_in(v: Vector) -> DVec3 {
        v.as_dvec3()
    }
    /// The sheet's vector as rapier's.
    #[inline(always)]
    pub fn vec_out(v: DVec3) -> Vector {
        v.as_vec3()
    }
    /// rapier's rotation as the sheet's.
    #[inline(always)]
    pub fn quat_in(q: Rotation) -> DQuat {
        q.as_dquat()
    }
    /// The sheet's rotation as rapier's.
    #[inline(always)]
    pub fn quat_out(q: DQuat) -> Rotation {
        q.as_quat()
    }
    /// rapier's scalar as f64.
    #[inline(always)]
    pub fn real_in(x: Real) -> f64 {
        x as f64
    }
    /// An f64 as rapier's scalar.
    #[inline(always)]
    pub fn real_out(x: f64) -> Real {
        x as Real
    }
}

pub use imp::*;

/// rapier's symmetric angular-inertia matrix as a `DMat3`.
pub fn sdp_in(m: crate::rapier::math::AngularInertia) -> DMat3 {
    let r = real_in;
    DMat3::from_cols(
        DVec3::new(r(m.m11), r(m.m12), r(m.m13)),
        DVec3::new(r(m.m12), r(m.m22), r(m.m23)),
        DVec3::new(r(m.m13), r(m.m23), r(m.m33)),
    )
}
