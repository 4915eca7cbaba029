//! Length units of programs and sidecars, and the conversions between them.

use serde::{Deserialize, Serialize};

/// A length unit: the unit of a program (G20/G21, G70/G71) or of a sidecar.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// Millimetres.
    Mm,
    /// Inches.
    Inch,
}

impl Units {
    /// Millimetres per one of this unit.
    pub(crate) fn mm_per_unit(self) -> f64 {
        match self {
            Units::Mm => 1.0,
            Units::Inch => 25.4,
        }
    }

    /// Factor that converts a length in `self` into `to`.
    pub fn factor_to(self, to: Units) -> f64 {
        self.mm_per_unit() / to.mm_per_unit()
    }

    /// Fewest digits after the decimal point a changed coordinate may have:
    /// the controller's resolution (0.001 mm, 0.0001 inch).
    pub(crate) fn min_decimals(self) -> usize {
        match self {
            Units::Mm => 3,
            Units::Inch => 4,
        }
    }

    /// The unit's short name as users write it.
    pub fn name(self) -> &'static str {
        match self {
            Units::Mm => "mm",
            Units::Inch => "inch",
        }
    }
}

impl std::fmt::Display for Units {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
