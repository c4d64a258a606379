//! The linear equation of state of weakly compressible SPH (paper Eq. 3).

use serde::{Deserialize, Serialize};

/// p = c0² (ρ − ρ0) + p_b.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EquationOfState {
    /// Sound speed c0 (m/s).
    pub sound_speed: f64,
    /// Reference density ρ0.
    pub reference_density: f64,
    /// Background pressure p_b (Pa).
    pub background_pressure: f64,
}

impl EquationOfState {
    /// Pressure from density (Eq. 3).
    #[inline(always)]
    pub fn pressure(&self, density: f64) -> f64 {
        self.sound_speed * self.sound_speed * (density - self.reference_density) + self.background_pressure
    }

    /// Density from pressure: the inverse of Eq. 3, used after the Taylor
    /// correction of pressure (Eq. 7) and by boundaries that prescribe pressure.
    #[inline(always)]
    pub fn density(&self, pressure: f64) -> f64 {
        self.reference_density + (pressure - self.background_pressure) / (self.sound_speed * self.sound_speed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_inverts_pressure() {
        let eos = EquationOfState {
            sound_speed: 12.0,
            reference_density: 1000.0,
            background_pressure: 50.0,
        };
        for rho in [990.0, 1000.0, 1003.7] {
            assert!((eos.density(eos.pressure(rho)) - rho).abs() < 1e-10);
        }
        assert_eq!(eos.pressure(1000.0), 50.0);
    }
}
