//! Quaternion helpers of the rod and the rotational inertia floor.

use nalgebra::{UnitQuaternion, Vector3};

use super::RodParams;

/// `q` turned by the small world rotation vector `dtheta` (first order,
/// renormalised).
///
/// The renormalisation is one Newton step of `1 / sqrt(|q|^2)` about 1: for
/// `|q|^2 = 1 + e` it leaves an error of order `e^2` (`e = |dtheta|^2 / 4`,
/// mostly below 1e-6 for the corrections of a substep) without a square root or
/// a division on the solver's critical path. Turns with `e` above 1e-3 (a
/// rigid body's first contact) normalise exactly. Every substep ends with one
/// more renormalisation ([`Cable::update_velocities`]), which leaves the frames
/// unit to rounding.
#[inline]
pub fn rotate_by(q: &UnitQuaternion<f64>, dtheta: &Vector3<f64>) -> UnitQuaternion<f64> {
    let qq = q.quaternion();
    let w = nalgebra::Quaternion::from_parts(0.0, *dtheta);
    renormalised(qq + (w * qq) * 0.5)
}

/// `q` scaled to unit length: by one Newton step of `1 / sqrt(|q|^2)` when
/// `|q|^2` is within 1e-3 of 1 (error of order `(|q|^2 - 1)^2`), exactly otherwise.
#[inline]
pub fn renormalised(q: nalgebra::Quaternion<f64>) -> UnitQuaternion<f64> {
    let n2 = q.norm_squared();
    if (n2 - 1.0).abs() > 1e-3 {
        return UnitQuaternion::new_normalize(q);
    }
    UnitQuaternion::new_unchecked(q * (0.5 * (3.0 - n2)))
}

/// The third material axis d3 (the tangent) of frame `q`: the rotation's last column.
#[inline]
pub fn tangent_of(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    Vector3::new(
        2.0 * (x * z + w * y),
        2.0 * (y * z - w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Angular velocity (world) that turns `from` into `to` in `h` seconds.
#[inline]
pub fn angular_velocity(
    from: &UnitQuaternion<f64>,
    to: &UnitQuaternion<f64>,
    h: f64,
) -> Vector3<f64> {
    angular_velocity_with(from, to, 2.0 / h)
}

/// [`angular_velocity`] given `2 / h`.
#[inline]
pub(super) fn angular_velocity_with(
    from: &UnitQuaternion<f64>,
    to: &UnitQuaternion<f64>,
    two_over_h: f64,
) -> Vector3<f64> {
    let d = to * from.inverse();
    let v = d.imag() * two_over_h;
    if d.w < 0.0 { -v } else { v }
}

/// Rotation vector (first order: twice the imaginary part, sign-fixed) of the
/// rotation from frame `a` to frame `b`, expressed in frame `a`.
#[inline]
pub fn darboux(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> Vector3<f64> {
    let r = a.inverse() * b;
    let v = r.imag() * 2.0;
    if r.w < 0.0 { -v } else { v }
}

/// Largest substep the rotational inertia floor is laid out for, s (1 ms / 8).
pub const DESIGN_SUBSTEP_S: f64 = 0.001 / 8.0;
/// Bound on `h^2 / I` against the stiffest bend-twist compliance `l / K`.
pub const INERTIA_FLOOR_RATIO: f64 = 0.02;

/// The smallest rotational inertia a segment is given, kg m^2.
///
/// XPBD with one projection a substep and multipliers reset every substep
/// realises a compliance of `alpha + h^2 / I` instead of `alpha`; a 4 mm cable's
/// true segment inertia makes `h^2 / I` as large as `alpha = l / EI`, which would
/// halve the bending stiffness. The segments' rotational inertia is raised so that
/// `h^2 / I <= INERTIA_FLOOR_RATIO * l / max(EI, GJ)` at [`DESIGN_SUBSTEP_S`]
/// (rotary inertia only; the mass and its distribution along the cable are
/// untouched, so statics and the low bending modes keep their values).
pub fn rotational_inertia_floor(params: &RodParams) -> f64 {
    let k = params
        .bending_stiffness_nm2
        .max(params.torsional_stiffness_nm2);
    DESIGN_SUBSTEP_S * DESIGN_SUBSTEP_S * k / (INERTIA_FLOOR_RATIO * params.segment_length_m)
}
