//! Values scripted over time: keyframes with step or linear interpolation.

use crate::{TactileState, Wrench};

/// How a [`Timeline`] fills the time between keyframes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Holds each keyframe's value until the next keyframe.
    Step,
    /// Interpolates linearly between neighbouring keyframes.
    Linear,
}

/// A value that can be interpolated between two keyframes.
pub trait Interpolate: Clone {
    /// The value a `fraction` (0 to 1) of the way from `self` to `later`.
    fn interpolate(&self, later: &Self, fraction: f64) -> Self;
}

impl Interpolate for f64 {
    fn interpolate(&self, later: &Self, fraction: f64) -> Self {
        self + (later - self) * fraction
    }
}

impl Interpolate for Wrench {
    fn interpolate(&self, later: &Self, fraction: f64) -> Self {
        Wrench {
            force_n: self.force_n.lerp(&later.force_n, fraction),
            torque_nm: self.torque_nm.lerp(&later.torque_nm, fraction),
        }
    }
}

/// Continuous fields are interpolated (angles too, without wrapping); `contact`
/// and `markers_tracked` are taken from the earlier keyframe.
impl Interpolate for TactileState {
    fn interpolate(&self, later: &Self, fraction: f64) -> Self {
        let lerp = |a: f64, b: f64| a + (b - a) * fraction;
        TactileState {
            stamp_s: lerp(self.stamp_s, later.stamp_s),
            age_s: lerp(self.age_s, later.age_s),
            contact: self.contact,
            normal_force_n: lerp(self.normal_force_n, later.normal_force_n),
            shear_n: self.shear_n.lerp(&later.shear_n, fraction),
            torque_nm: lerp(self.torque_nm, later.torque_nm),
            normal_force_rate_n_per_s: lerp(
                self.normal_force_rate_n_per_s,
                later.normal_force_rate_n_per_s,
            ),
            shear_rate_n_per_s: lerp(self.shear_rate_n_per_s, later.shear_rate_n_per_s),
            torque_rate_nm_per_s: lerp(self.torque_rate_nm_per_s, later.torque_rate_nm_per_s),
            contact_center_m: self
                .contact_center_m
                .lerp(&later.contact_center_m, fraction),
            contact_angle_rad: lerp(self.contact_angle_rad, later.contact_angle_rad),
            contact_area_m2: lerp(self.contact_area_m2, later.contact_area_m2),
            markers_tracked: self.markers_tracked,
        }
    }
}

/// A value over time, given as keyframes `(t_s, value)`.
///
/// Before the first keyframe the value is the first keyframe's, after the last
/// the last's; an empty timeline gives `T::default()`. Keyframes may be added in
/// any order; at equal times the one added last wins.
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline<T> {
    keyframes: Vec<(f64, T)>,
    interpolation: Interpolation,
}

impl<T: Interpolate + Default> Timeline<T> {
    /// An empty timeline.
    pub fn new(interpolation: Interpolation) -> Self {
        Timeline {
            keyframes: Vec::new(),
            interpolation,
        }
    }

    /// An empty timeline that holds each value until the next keyframe.
    pub fn step() -> Self {
        Self::new(Interpolation::Step)
    }

    /// An empty timeline that interpolates linearly.
    pub fn linear() -> Self {
        Self::new(Interpolation::Linear)
    }

    /// One value for all time.
    pub fn constant(value: T) -> Self {
        Self::step().at(0.0, value)
    }

    /// Adds the keyframe `value` at `t_s`.
    pub fn at(mut self, t_s: f64, value: T) -> Self {
        let index = self.keyframes.partition_point(|(t, _)| *t <= t_s);
        self.keyframes.insert(index, (t_s, value));
        self
    }

    /// The value at `t_s`.
    pub fn value_at(&self, t_s: f64) -> T {
        let after = self.keyframes.partition_point(|(t, _)| *t <= t_s);
        match (after.checked_sub(1), self.keyframes.get(after)) {
            (None, None) => T::default(),
            (None, Some((_, first))) => first.clone(),
            (Some(i), None) => self.keyframes[i].1.clone(),
            (Some(i), Some((t1, v1))) => {
                let (t0, v0) = &self.keyframes[i];
                match self.interpolation {
                    Interpolation::Step => v0.clone(),
                    Interpolation::Linear => v0.interpolate(v1, (t_s - t0) / (t1 - t0)),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_holds_and_linear_interpolates() {
        let step = Timeline::step().at(1.0, 10.0).at(0.0, 0.0).at(2.0, 20.0);
        assert_eq!(step.value_at(-1.0), 0.0);
        assert_eq!(step.value_at(0.5), 0.0);
        assert_eq!(step.value_at(1.0), 10.0);
        assert_eq!(step.value_at(1.999), 10.0);
        assert_eq!(step.value_at(5.0), 20.0);

        let linear = Timeline::linear().at(0.0, 0.0).at(2.0, 20.0);
        assert!((linear.value_at(0.5) - 5.0).abs() < 1e-12);
        assert!((linear.value_at(1.5) - 15.0).abs() < 1e-12);
        assert_eq!(linear.value_at(3.0), 20.0);
        assert_eq!(Timeline::<f64>::linear().value_at(1.0), 0.0);
    }

    #[test]
    fn equal_times_last_added_wins() {
        let t = Timeline::linear().at(0.0, 0.0).at(1.0, 1.0).at(1.0, 5.0);
        assert_eq!(t.value_at(1.0), 5.0);
        assert!((t.value_at(0.5) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn tactile_state_takes_discrete_fields_from_the_earlier_keyframe() {
        let a = TactileState::default();
        let b = TactileState {
            contact: true,
            normal_force_n: 10.0,
            markers_tracked: 63,
            ..TactileState::default()
        };
        let mid = a.interpolate(&b, 0.5);
        assert!(!mid.contact);
        assert_eq!(mid.markers_tracked, 0);
        assert!((mid.normal_force_n - 5.0).abs() < 1e-12);
    }
}
