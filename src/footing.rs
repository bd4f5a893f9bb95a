//! What is particular to the strip footing benchmark: Prandtl's collapse
//! pressure q_u = (pi + 2) c on undrained (Tresca) clay, and loads told
//! against it. The ultimate loads are read off any curve by
//! [`crate::solver::limit`]; everything else in `mpm` is problem-agnostic.

use serde::{Deserialize, Serialize};

/// Prandtl's bearing capacity factor N_c of a smooth or rough strip footing
/// on Tresca soil: q_u / c = pi + 2.
pub const PI_PLUS_2: f64 = std::f64::consts::PI + 2.0;

/// A closed-form answer a case can name (`reference = "prandtl"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reference {
    /// A strip footing on Tresca clay: q_u / c = pi + 2, c the undrained
    /// strength of the loaded material.
    Prandtl,
    /// A smooth wall moved away from Tresca soil ([`crate::wall`]).
    RankineActive,
    /// A smooth wall pushed into Tresca soil ([`crate::wall`]).
    RankinePassive,
}

impl Reference {
    /// The collapse pressure over c, for a footing.
    pub fn qu_over_c(self) -> Option<f64> {
        match self {
            Reference::Prandtl => Some(PI_PLUS_2),
            _ => None,
        }
    }

    pub fn describe(self) -> &'static str {
        match self {
            Reference::Prandtl => "pi + 2",
            Reference::RankineActive => "Rankine's active thrust",
            Reference::RankinePassive => "Rankine's passive thrust",
        }
    }
}

/// "q/c = 5.3800 (+4.64% against pi + 2)", or the pressure alone.
pub fn describe_load(
    q: Option<f64>,
    cohesion: Option<f64>,
    reference: Option<Reference>,
) -> String {
    match (q, cohesion) {
        (None, _) => "not reached".into(),
        (Some(q), None) => format!("{:.1} kPa", q / 1e3),
        (Some(q), Some(c)) => {
            let mut s = format!("{:.1} kPa, q/c = {:.4}", q / 1e3, q / c);
            if let Some(r) = reference
                && let Some(nc) = r.qu_over_c()
            {
                s.push_str(&format!(
                    " ({:+.2}% against {})",
                    100.0 * (q / c / nc - 1.0),
                    r.describe()
                ));
            }
            s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loads_are_described_against_the_reference_when_there_is_one() {
        let q = Some(538e3);
        assert_eq!(
            describe_load(q, Some(100e3), Some(Reference::Prandtl)),
            "538.0 kPa, q/c = 5.3800 (+4.64% against pi + 2)"
        );
        assert_eq!(
            describe_load(q, Some(100e3), None),
            "538.0 kPa, q/c = 5.3800"
        );
        assert_eq!(describe_load(q, None, None), "538.0 kPa");
        assert_eq!(describe_load(None, None, None), "not reached");
    }
}
