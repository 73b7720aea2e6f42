//! Units a map's columns may be given in, and their conversion to SI.

use serde::Serialize;

/// The unit of a flow column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FlowUnit {
    /// Mass flow, kg/s (GasTurb `.map` files: corrected mass flow).
    KgPerS,
    /// Mass flow, kg/h.
    KgPerH,
    /// Mass flow, lb/s.
    LbPerS,
    /// Inlet volume flow, m³/s.
    M3PerS,
    /// Inlet volume flow, m³/h.
    M3PerH,
    /// Already non-dimensional (`phi`).
    Dimensionless,
}

impl FlowUnit {
    /// Parse the text between brackets of a column name (`kg/s`, `m3/h`, `-`, ...).
    ///
    /// ```
    /// use surge::map::FlowUnit;
    /// assert_eq!(FlowUnit::parse("m3/h"), Some(FlowUnit::M3PerH));
    /// assert_eq!(FlowUnit::parse("furlong"), None);
    /// ```
    pub fn parse(s: &str) -> Option<Self> {
        Some(
            match s.trim().to_ascii_lowercase().replace('³', "3").as_str() {
                "kg/s" => FlowUnit::KgPerS,
                "kg/h" => FlowUnit::KgPerH,
                "lb/s" | "lbm/s" => FlowUnit::LbPerS,
                "m3/s" => FlowUnit::M3PerS,
                "m3/h" => FlowUnit::M3PerH,
                "-" | "" | "1" => FlowUnit::Dimensionless,
                _ => return None,
            },
        )
    }

    /// The factor to SI (kg/s or m³/s).
    pub fn to_si(self) -> f64 {
        match self {
            FlowUnit::KgPerS | FlowUnit::M3PerS | FlowUnit::Dimensionless => 1.0,
            FlowUnit::KgPerH | FlowUnit::M3PerH => 1.0 / 3600.0,
            FlowUnit::LbPerS => 0.453_592_37,
        }
    }

    /// Whether it is a volume flow (needs the inlet density for a mass flow).
    pub fn is_volumetric(self) -> bool {
        matches!(self, FlowUnit::M3PerS | FlowUnit::M3PerH)
    }

    /// The unit as written.
    pub fn as_str(self) -> &'static str {
        match self {
            FlowUnit::KgPerS => "kg/s",
            FlowUnit::KgPerH => "kg/h",
            FlowUnit::LbPerS => "lb/s",
            FlowUnit::M3PerS => "m3/s",
            FlowUnit::M3PerH => "m3/h",
            FlowUnit::Dimensionless => "-",
        }
    }
}

/// What a map's pressure column is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum PressureQuantity {
    /// Total pressure ratio `p2/p1`.
    PressureRatio,
    /// Polytropic head in J/kg.
    HeadJPerKg,
    /// Polytropic head in kJ/kg.
    HeadKJPerKg,
    /// Head in metres of fluid column (`g h`, g = 9.80665 m/s²).
    HeadM,
    /// Already non-dimensional (`psi`).
    Psi,
}

impl PressureQuantity {
    /// Parse a column name with its unit (`pressure_ratio`, `head[kJ/kg]`, `psi`, ...).
    ///
    /// ```
    /// use surge::map::PressureQuantity;
    /// assert_eq!(PressureQuantity::parse("head", "kJ/kg"), Some(PressureQuantity::HeadKJPerKg));
    /// assert_eq!(PressureQuantity::parse("pressure_ratio", ""), Some(PressureQuantity::PressureRatio));
    /// ```
    pub fn parse(name: &str, unit: &str) -> Option<Self> {
        let unit = unit.trim().to_ascii_lowercase();
        match name {
            "pressure_ratio" | "pr" if matches!(unit.as_str(), "" | "-" | "1") => {
                Some(PressureQuantity::PressureRatio)
            }
            "psi" if matches!(unit.as_str(), "" | "-" | "1") => Some(PressureQuantity::Psi),
            "head" => Some(match unit.as_str() {
                "j/kg" => PressureQuantity::HeadJPerKg,
                "kj/kg" => PressureQuantity::HeadKJPerKg,
                "m" => PressureQuantity::HeadM,
                _ => return None,
            }),
            _ => None,
        }
    }

    /// Whether it is a head (`psi = head / (½ U²)`) rather than a pressure ratio.
    pub fn is_head(self) -> bool {
        matches!(
            self,
            PressureQuantity::HeadJPerKg | PressureQuantity::HeadKJPerKg | PressureQuantity::HeadM
        )
    }

    /// The factor of a head to J/kg (1 for the others).
    pub fn head_to_si(self) -> f64 {
        match self {
            PressureQuantity::HeadKJPerKg => 1000.0,
            PressureQuantity::HeadM => 9.806_65,
            _ => 1.0,
        }
    }

    /// Column name and unit as written in a CSV header.
    pub fn column(self) -> &'static str {
        match self {
            PressureQuantity::PressureRatio => "pressure_ratio",
            PressureQuantity::HeadJPerKg => "head[J/kg]",
            PressureQuantity::HeadKJPerKg => "head[kJ/kg]",
            PressureQuantity::HeadM => "head[m]",
            PressureQuantity::Psi => "psi",
        }
    }

    /// The pressure rise `psi` in map units when no machine is given: `PR − 1` or the head itself.
    pub fn rise(self, v: f64) -> f64 {
        match self {
            PressureQuantity::PressureRatio => v - 1.0,
            _ => v,
        }
    }

    /// The inverse of [`PressureQuantity::rise`].
    pub fn from_rise(self, r: f64) -> f64 {
        match self {
            PressureQuantity::PressureRatio => r + 1.0,
            _ => r,
        }
    }
}
