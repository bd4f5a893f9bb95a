//! The interface laws: what an interface takes out of the soil's sliding
//! past a rigid body at one node, in one step. A law is a type that
//! implements [`InterfaceLaw`]; [`Interface`] is the plain description a
//! case gives, and [`Interface::law`] makes it one.

use std::fmt::Debug;
use std::sync::Arc;

/// What the law sees at one node where the soil touches a body.
#[derive(Clone, Copy, Debug)]
pub struct Touch {
    /// How fast the soil approaches the body along the normal, past its
    /// gap, m/s (negative: it is pulled off a bonded interface).
    pub closing: f64,
    /// The body's boundary length at the node, m.
    pub length: f64,
    /// The soil's nodal mass, kg/m.
    pub mass: f64,
    pub dt: f64,
}

/// A law across the interface, in shear.
pub trait InterfaceLaw: Debug + Send + Sync {
    /// One velocity: the soil moves with the body in every direction, with
    /// no gap and no slip.
    fn tied(&self) -> bool {
        false
    }

    /// The most shear force the interface carries at a node of boundary
    /// length `length`, m, pressed on by the normal force `normal`, N/m
    /// (negative: pulled).
    fn shear_force(&self, normal: f64, length: f64) -> f64;

    /// How the most shear force grows with the normal force where the
    /// soil presses: the friction coefficient (the implicit tangent).
    fn friction(&self) -> f64 {
        0.0
    }

    /// The most tangential relative speed the interface takes out at this
    /// node in one step, m/s: the soil slips by what is left. The normal
    /// impulse m closing over the step is the normal force.
    fn shear_limit(&self, t: &Touch) -> f64 {
        self.shear_force(t.mass * t.closing / t.dt, t.length) * t.dt / t.mass
    }
}

/// The soil moves with the body.
#[derive(Clone, Copy, Debug)]
pub struct Tied;

impl InterfaceLaw for Tied {
    fn tied(&self) -> bool {
        true
    }
    fn shear_force(&self, _: f64, _: f64) -> f64 {
        f64::INFINITY
    }
}

/// No shear.
#[derive(Clone, Copy, Debug)]
pub struct Frictionless;

impl InterfaceLaw for Frictionless {
    fn shear_force(&self, _: f64, _: f64) -> f64 {
        0.0
    }
}

/// Shear up to mu times the normal force (explicitly: the normal impulse
/// m dv_n takes out up to mu dv_n of the tangential speed). Pulled on a
/// bonded interface, it carries no friction.
#[derive(Clone, Copy, Debug)]
pub struct Coulomb {
    pub mu: f64,
}

impl InterfaceLaw for Coulomb {
    fn shear_force(&self, normal: f64, _: f64) -> f64 {
        self.mu * normal.max(0.0)
    }
    fn friction(&self) -> f64 {
        self.mu
    }
}

/// Shear up to a stress (alpha c of an undrained clay), whatever the
/// normal force, over the node's boundary length.
#[derive(Clone, Copy, Debug)]
pub struct Adhesion {
    /// Pa.
    pub shear: f64,
}

impl InterfaceLaw for Adhesion {
    fn shear_force(&self, _: f64, length: f64) -> f64 {
        self.shear * length
    }
}

/// The law across an interface, as a case or a problem gives it. Every one
/// but `Tied` lets the soil separate from the body, unless the body says
/// otherwise ([`super::BodySpec::separation`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interface {
    Tied,
    Frictionless,
    Coulomb {
        mu: f64,
    },
    /// `shear` in Pa.
    Adhesion {
        shear: f64,
    },
}

impl Interface {
    /// The law this describes.
    pub fn law(self) -> Arc<dyn InterfaceLaw> {
        match self {
            Interface::Tied => Arc::new(Tied),
            Interface::Frictionless => Arc::new(Frictionless),
            Interface::Coulomb { mu } => Arc::new(Coulomb { mu }),
            Interface::Adhesion { shear } => Arc::new(Adhesion { shear }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_law_takes_out_what_it_says() {
        let t = Touch {
            closing: 0.02,
            length: 0.5,
            mass: 100.0,
            dt: 1e-4,
        };
        assert!(Interface::Tied.law().tied());
        assert_eq!(Interface::Frictionless.law().shear_limit(&t), 0.0);
        // mu dv_n
        let c = Interface::Coulomb { mu: 0.5 }.law();
        assert!((c.shear_limit(&t) - 0.01).abs() < 1e-17);
        // as a force: mu N, and mu its slope where pressed
        assert_eq!((c.shear_force(2e3, 0.5), c.friction()), (1e3, 0.5));
        assert_eq!(c.shear_force(-2e3, 0.5), 0.0);
        let pulled = Touch {
            closing: -0.02,
            ..t
        };
        assert_eq!(
            Interface::Coulomb { mu: 0.5 }.law().shear_limit(&pulled),
            0.0
        );
        // 10 kPa over 0.5 m for 1e-4 s on 100 kg/m: 5e-3 m/s, pushed or pulled
        let a = Interface::Adhesion { shear: 10e3 }.law();
        assert!((a.shear_limit(&t) - 5e-3).abs() < 1e-15);
        assert_eq!(a.shear_limit(&t), a.shear_limit(&pulled));
        assert_eq!((a.shear_force(-1.0, 0.5), a.friction()), (5e3, 0.0));
    }
}
