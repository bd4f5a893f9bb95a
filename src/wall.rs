//! What is particular to the retaining wall benchmark: Rankine's thrust on a
//! smooth wall retaining Tresca soil of unit weight gamma and height H.
//! Active: sigma_h = gamma z - 2c, cut off where it would be tension (above
//! z_c = 2c / gamma: the soil leaves a smooth wall there), so
//! P_a = gamma (H - z_c)^2 / 2 (gamma H^2 / 2 - 2 c H with the tension).
//! Passive: sigma_h = gamma z + 2c, P_p = gamma H^2 / 2 + 2 c H.

use crate::footing::Reference;
use serde::Serialize;

/// The thrust on the wall against Rankine's, in `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Thrust {
    /// The soil's push on the wall at the last converged step, kN/m.
    pub thrust_kn_per_m: f64,
    /// Rankine's, with the tension cut off (active) or passive, kN/m.
    pub rankine_kn_per_m: f64,
    /// Active only: gamma H^2 / 2 - 2 c H, the soil pulling on the wall
    /// where it is in tension, kN/m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rankine_with_tension_kn_per_m: Option<f64>,
    pub thrust_error: f64,
    pub unit_weight: f64,
    pub height: f64,
    pub cohesion: f64,
}

/// Rankine's thrust per metre of wall, N/m; None for a reference that is
/// not a wall's.
pub fn rankine(reference: Reference, gamma: f64, height: f64, c: f64) -> Option<f64> {
    let h = height;
    match reference {
        Reference::RankineActive => {
            let zc = 2.0 * c / gamma;
            Some(0.5 * gamma * (h - zc).max(0.0).powi(2))
        }
        Reference::RankinePassive => Some(0.5 * gamma * h * h + 2.0 * c * h),
        Reference::Prandtl => None,
    }
}

/// The wall's thrust against Rankine's, from the soil's `reaction` on the
/// driven wall against its motion, N/m. The soil pushes a wall that moves
/// away from it (active) along the motion, and one that moves into it
/// (passive) back: either way the thrust is positive, and a negative one
/// is a wall the soil pulls, reported as it is.
pub fn thrust(
    reference: Reference,
    reaction: f64,
    gamma: f64,
    height: f64,
    c: f64,
) -> Option<Thrust> {
    let r = rankine(reference, gamma, height, c)?;
    let p = match reference {
        Reference::RankineActive => -reaction,
        _ => reaction,
    };
    Some(Thrust {
        thrust_kn_per_m: p / 1e3,
        rankine_kn_per_m: r / 1e3,
        rankine_with_tension_kn_per_m: (reference == Reference::RankineActive)
            .then(|| (0.5 * gamma * height * height - 2.0 * c * height) / 1e3),
        thrust_error: p / r - 1.0,
        unit_weight: gamma,
        height,
        cohesion: c,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rankine_thrusts_by_hand() {
        // gamma 20 kN/m3, H 4 m, c 10 kPa: z_c = 1 m
        let a = rankine(Reference::RankineActive, 20e3, 4.0, 10e3).unwrap();
        assert!((a - 0.5 * 20e3 * 9.0).abs() < 1e-6);
        let p = rankine(Reference::RankinePassive, 20e3, 4.0, 10e3).unwrap();
        assert!((p - (160e3 + 80e3)).abs() < 1e-6);
        // a cut-off deeper than the wall: no thrust
        assert_eq!(
            rankine(Reference::RankineActive, 20e3, 0.5, 10e3),
            Some(0.0)
        );
        assert_eq!(rankine(Reference::Prandtl, 20e3, 4.0, 10e3), None);
        let t = thrust(Reference::RankineActive, -90e3, 20e3, 4.0, 10e3).unwrap();
        assert!((t.thrust_error - 0.0).abs() < 1e-12);
        assert_eq!(t.rankine_with_tension_kn_per_m, Some(80.0));
        // the soil pulling an active wall back is no thrust: said so
        let t = thrust(Reference::RankineActive, 90e3, 20e3, 4.0, 10e3).unwrap();
        assert_eq!(t.thrust_kn_per_m, -90.0);
        let t = thrust(Reference::RankinePassive, 240e3, 20e3, 4.0, 10e3).unwrap();
        assert!(t.thrust_error.abs() < 1e-12);
    }
}
