//! `fvpm correlations`: analytical erosion models (Finnie, Bitter, Arabnejad/Charton, Dong et al.).
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::CorrelationsArgs;
use crate::error::{FvpmError, InputError};

/// Runs `fvpm correlations`: checks the impact conditions; the models themselves live in
/// `crate::correlations`, which is not built yet.
pub(crate) fn correlations_command(args: &CorrelationsArgs) -> Result<(), FvpmError> {
    let checks = [
        ("--velocity", args.velocity, "must be > 0", args.velocity.is_some_and(|v| v.is_finite() && v > 0.0)),
        ("--angle-deg", args.angle_deg, "must be in (0, 90]", args.angle_deg.is_some_and(|a| a > 0.0 && a <= 90.0)),
        ("--diameter", args.diameter, "must be > 0", args.diameter.is_some_and(|d| d.is_finite() && d > 0.0)),
        ("--density", args.density, "must be > 0", args.density.is_some_and(|d| d.is_finite() && d > 0.0)),
    ];
    for (flag, value, rule, ok) in checks {
        if let (Some(v), false) = (value, ok) {
            return Err(InputError::new("command line", flag, format!("{rule}, got {v}")).into());
        }
    }
    Err(FvpmError::Run("the analytical correlations are not built yet".to_owned()))
}
