//! Applies all correlations to given impact conditions ([`evaluate_conditions`]) or to every
//! recorded impact of a finished run ([`evaluate_run`], from `DIR/impacts.csv`), and writes
//! `DIR/correlations.csv` ([`write_correlations_csv`]).
//!
//! Per impact, from the recorded incoming velocity v_in: speed |v_in| and angle from the surface
//! α = atan(|v_z|/|v_t|) ([`super::speed_and_angle`]); from the recorded maximum penetration y:
//! the indentation width w = 2√(2Ry − y²) ([`super::dong::indentation_width`]). Finnie, Bitter
//! and the semi-empirical model use (|v_in|, α); Dong et al. use U_x = |v_t| and (w, y). Each
//! model's prediction for the impact is its erosion ratio times the erodent mass m (kg of
//! target); the run totals divide the summed predictions by the summed erodent mass (kg/kg).
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::constants::Constants;
use super::dong::{self, Indentation};
use super::{bitter, finnie, semi_empirical, speed_and_angle, sphere_mass};
use crate::error::{FvpmError, InputError};
use crate::io::atomic::write_atomic;
use crate::io::summary::{format_f64, read_impacts_csv, IMPACTS_FILE};
use crate::io::IoError;
use std::fmt::Write as _;
use std::path::Path;

/// File name of the per-impact correlation table inside a run folder.
pub const CORRELATIONS_FILE: &str = "correlations.csv";

/// The predictions of all models, split into their parts. Units depend on use: kg of target per
/// kg of erodent (erosion ratios) or kg of target per impact ([`CorrelationRow::predicted_kg`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModelErosion {
    /// Finnie (1960) cutting, [`finnie::erosion`].
    pub finnie: f64,
    /// Bitter (1963) deformation wear part.
    pub bitter_deformation: f64,
    /// Bitter (1963) cutting wear part.
    pub bitter_cutting: f64,
    /// Semi-empirical model, cutting part.
    pub semi_empirical_cutting: f64,
    /// Semi-empirical model, deformation part.
    pub semi_empirical_deformation: f64,
    /// Dong et al. (2020), cutting part.
    pub dong_cutting: f64,
    /// Dong et al. (2020), deformation (fatigue) part.
    pub dong_deformation: f64,
}

impl ModelErosion {
    /// Bitter total: deformation + cutting.
    pub fn bitter(&self) -> f64 {
        self.bitter_deformation + self.bitter_cutting
    }

    /// Semi-empirical total: cutting + deformation.
    pub fn semi_empirical(&self) -> f64 {
        self.semi_empirical_cutting + self.semi_empirical_deformation
    }

    /// Dong et al. total: cutting + deformation.
    pub fn dong(&self) -> f64 {
        self.dong_cutting + self.dong_deformation
    }

    /// (name, value) of the totals and parts, in table order; the names are the CSV column stems.
    pub fn named(&self) -> [(&'static str, f64); 10] {
        [
            ("finnie", self.finnie),
            ("bitter", self.bitter()),
            ("bitter_deformation", self.bitter_deformation),
            ("bitter_cutting", self.bitter_cutting),
            ("semi_empirical", self.semi_empirical()),
            ("semi_empirical_cutting", self.semi_empirical_cutting),
            ("semi_empirical_deformation", self.semi_empirical_deformation),
            ("dong", self.dong()),
            ("dong_cutting", self.dong_cutting),
            ("dong_deformation", self.dong_deformation),
        ]
    }

    /// Every value multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        ModelErosion {
            finnie: self.finnie * factor,
            bitter_deformation: self.bitter_deformation * factor,
            bitter_cutting: self.bitter_cutting * factor,
            semi_empirical_cutting: self.semi_empirical_cutting * factor,
            semi_empirical_deformation: self.semi_empirical_deformation * factor,
            dong_cutting: self.dong_cutting * factor,
            dong_deformation: self.dong_deformation * factor,
        }
    }

    fn add(&mut self, o: &ModelErosion) {
        self.finnie += o.finnie;
        self.bitter_deformation += o.bitter_deformation;
        self.bitter_cutting += o.bitter_cutting;
        self.semi_empirical_cutting += o.semi_empirical_cutting;
        self.semi_empirical_deformation += o.semi_empirical_deformation;
        self.dong_cutting += o.dong_cutting;
        self.dong_deformation += o.dong_deformation;
    }
}

/// Erosion ratios of all models for one impact (kg/kg): speed `speed` (m/s), angle `alpha`
/// from the surface (rad), a sphere of diameter `diameter` (m) and density `density` (kg/m³).
/// With `indentation = None` Dong's indentation comes from [`dong::rigid_plastic_depth`];
/// otherwise the given (recorded) one is used. Returns the ratios and the indentation used.
pub fn evaluate_impact(
    speed: f64,
    alpha: f64,
    diameter: f64,
    density: f64,
    indentation: Option<Indentation>,
    c: &Constants,
) -> (ModelErosion, Indentation) {
    let rho_t = c.target.density;
    let radius = 0.5 * diameter;
    let mass = sphere_mass(diameter, density);
    let bp = bitter::BitterParameters::new(&c.bitter, density, c.contact_modulus());
    let b = bitter::erosion(speed, alpha, rho_t, &bp);
    let s = semi_empirical::erosion(speed, alpha, rho_t, &c.semi_empirical);
    let (d, ind) = match indentation {
        Some(ind) => (dong::erosion(mass, radius, speed * alpha.cos(), &ind, rho_t, &c.dong), ind),
        None => dong::erosion_for_conditions(mass, radius, speed, alpha, rho_t, &c.dong),
    };
    let e = ModelErosion {
        finnie: finnie::erosion(speed, alpha, rho_t, &c.finnie),
        bitter_deformation: b.deformation,
        bitter_cutting: b.cutting,
        semi_empirical_cutting: s.cutting,
        semi_empirical_deformation: s.deformation,
        dong_cutting: d.cutting,
        dong_deformation: d.deformation,
    };
    (e, ind)
}

/// The models evaluated for given conditions, with the model-specific quantities worth showing.
#[derive(Debug, Clone, PartialEq)]
pub struct ConditionsEvaluation {
    /// Erosion ratios (kg of target per kg of erodent).
    pub erosion_kg_per_kg: ModelErosion,
    /// Erodent mass m = ρ π d³/6 (kg).
    pub erodent_mass_kg: f64,
    /// Dong's rigid-plastic indentation (depth and width, m).
    pub indentation: Indentation,
    /// Bitter's threshold velocity K (m/s).
    pub bitter_threshold_velocity_m_per_s: f64,
    /// Bitter's α₀ at this speed (degrees); `None` when the speed is below K.
    pub bitter_critical_angle_deg: Option<f64>,
    /// Finnie's branch angle arctan(k/6) (degrees).
    pub finnie_transition_angle_deg: f64,
    /// The semi-empirical θ_c = arctan(K/2) (degrees).
    pub semi_empirical_critical_angle_deg: f64,
}

/// Evaluates all models for speed `velocity` (m/s), angle `angle_deg` from the surface
/// (degrees, (0, 90]), a sphere of diameter `diameter` (m) and density `density` (kg/m³).
/// Out-of-range arguments are [`InputError`]s with file `conditions` and the argument's name.
pub fn evaluate_conditions(
    velocity: f64,
    angle_deg: f64,
    diameter: f64,
    density: f64,
    c: &Constants,
) -> Result<ConditionsEvaluation, InputError> {
    let checks = [
        ("velocity", velocity, velocity.is_finite() && velocity > 0.0, "must be > 0"),
        ("angle_deg", angle_deg, angle_deg > 0.0 && angle_deg <= 90.0, "must be in (0, 90]"),
        ("diameter", diameter, diameter.is_finite() && diameter > 0.0, "must be > 0"),
        ("density", density, density.is_finite() && density > 0.0, "must be > 0"),
    ];
    for (key, value, ok, rule) in checks {
        if !ok {
            return Err(InputError::new("conditions", key, format!("{rule}, got {value}")));
        }
    }
    let alpha = angle_deg.to_radians();
    let (erosion, indentation) = evaluate_impact(velocity, alpha, diameter, density, None, c);
    let bp = bitter::BitterParameters::new(&c.bitter, density, c.contact_modulus());
    Ok(ConditionsEvaluation {
        erosion_kg_per_kg: erosion,
        erodent_mass_kg: sphere_mass(diameter, density),
        indentation,
        bitter_threshold_velocity_m_per_s: bp.threshold_velocity,
        bitter_critical_angle_deg: bitter::critical_angle(velocity, &bp).map(f64::to_degrees),
        finnie_transition_angle_deg: finnie::transition_angle(c.finnie.k).to_degrees(),
        semi_empirical_critical_angle_deg: semi_empirical::critical_angle(c.semi_empirical.projected_area_ratio)
            .to_degrees(),
    })
}

/// One recorded impact with the models' predictions (one line of `correlations.csv`).
#[derive(Debug, Clone, PartialEq)]
pub struct CorrelationRow {
    /// Impact number (as in `impacts.csv`).
    pub index: usize,
    /// |v_in| (m/s).
    pub speed_m_per_s: f64,
    /// Angle from the surface, atan(|v_z|/|v_t|) (degrees).
    pub angle_deg: f64,
    /// Recorded maximum penetration y (m).
    pub max_penetration_m: f64,
    /// Indentation width w = 2√(2Ry − y²) (m).
    pub indentation_width_m: f64,
    /// Erodent mass of the impact, ρ π d³/6 (kg).
    pub erodent_mass_kg: f64,
    /// Target mass the simulation removed in this impact (kg).
    pub simulated_eroded_mass_kg: f64,
    /// Each model's predicted removed mass for this impact (kg of target).
    pub predicted_kg: ModelErosion,
}

/// Evaluates every model for each impact recorded in `dir/impacts.csv`, for spheres of diameter
/// `erodent_diameter` (m) and density `erodent_density` (kg/m³).
///
/// Errors: an unreadable file is [`FvpmError::Io`]; a non-positive diameter or density, or an
/// impact with a zero or non-finite incoming velocity or a non-finite penetration, is an
/// [`InputError`] naming `impacts.csv` and the line.
pub fn evaluate_run(
    dir: &Path,
    constants: &Constants,
    erodent_diameter: f64,
    erodent_density: f64,
) -> Result<Vec<CorrelationRow>, FvpmError> {
    for (key, v) in [("erodent.diameter", erodent_diameter), ("erodent.density", erodent_density)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(InputError::new("evaluate_run", key, format!("must be > 0, got {v}")).into());
        }
    }
    let records = read_impacts_csv(dir)?;
    let file = dir.join(IMPACTS_FILE).display().to_string();
    let mass = sphere_mass(erodent_diameter, erodent_density);
    let radius = 0.5 * erodent_diameter;
    let mut rows = Vec::with_capacity(records.len());
    for (k, r) in records.iter().enumerate() {
        let line = format!("line {}", k + 2);
        let (speed, alpha) = speed_and_angle(r.v_in_m_per_s);
        if !(speed.is_finite() && speed > 0.0) {
            let reason = format!("incoming velocity must be finite and non-zero, got {:?}", r.v_in_m_per_s);
            return Err(InputError::new(&file, format!("{line}: v_in_m_per_s"), reason).into());
        }
        if !r.max_penetration_m.is_finite() {
            let reason = format!("must be finite, got {}", r.max_penetration_m);
            return Err(InputError::new(&file, format!("{line}: max_penetration_m"), reason).into());
        }
        let ind = Indentation::from_depth(radius, r.max_penetration_m);
        let (ratios, _) = evaluate_impact(speed, alpha, erodent_diameter, erodent_density, Some(ind), constants);
        rows.push(CorrelationRow {
            index: r.index,
            speed_m_per_s: speed,
            angle_deg: alpha.to_degrees(),
            max_penetration_m: ind.depth_m,
            indentation_width_m: ind.width_m,
            erodent_mass_kg: mass,
            simulated_eroded_mass_kg: r.eroded_mass_kg,
            predicted_kg: ratios.scaled(mass),
        });
    }
    Ok(rows)
}

/// Totals of a run's rows.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTotals {
    /// Number of impacts.
    pub impacts: usize,
    /// Σ erodent mass (kg).
    pub erodent_mass_kg: f64,
    /// Σ simulated eroded mass / Σ erodent mass (kg/kg), all impacts (incubation included).
    pub simulated_kg_per_kg: f64,
    /// Σ predicted mass / Σ erodent mass per model (kg/kg).
    pub models_kg_per_kg: ModelErosion,
}

/// Sums the rows: each model's predicted mass and the simulated mass over all impacts, divided
/// by the total erodent mass (kg/kg). With no rows (or no erodent mass) the ratios are 0.
pub fn run_totals(rows: &[CorrelationRow]) -> RunTotals {
    let mut sum = ModelErosion::default();
    let (mut m, mut sim) = (0.0, 0.0);
    for r in rows {
        sum.add(&r.predicted_kg);
        m += r.erodent_mass_kg;
        sim += r.simulated_eroded_mass_kg;
    }
    let inv = if m > 0.0 { 1.0 / m } else { 0.0 };
    RunTotals {
        impacts: rows.len(),
        erodent_mass_kg: m,
        simulated_kg_per_kg: sim * inv,
        models_kg_per_kg: sum.scaled(inv),
    }
}

/// Column names of `correlations.csv`, in order: the impact's figures, then `<model>_kg` for
/// each entry of [`ModelErosion::named`] (predicted target mass of that impact, kg).
pub fn correlations_csv_header() -> Vec<String> {
    let mut h: Vec<String> = [
        "index",
        "speed_m_per_s",
        "angle_deg",
        "max_penetration_m",
        "indentation_width_m",
        "erodent_mass_kg",
        "simulated_eroded_mass_kg",
    ]
    .iter()
    .map(|s| (*s).to_owned())
    .collect();
    h.extend(ModelErosion::default().named().iter().map(|(n, _)| format!("{n}_kg")));
    h
}

/// The text of `correlations.csv` (header + one line per row, shortest round-trip floats).
pub fn correlations_csv_text(rows: &[CorrelationRow]) -> String {
    let mut s = correlations_csv_header().join(",");
    s.push('\n');
    for r in rows {
        let mut f = vec![r.index.to_string()];
        for v in [
            r.speed_m_per_s,
            r.angle_deg,
            r.max_penetration_m,
            r.indentation_width_m,
            r.erodent_mass_kg,
            r.simulated_eroded_mass_kg,
        ] {
            f.push(format_f64(v));
        }
        f.extend(r.predicted_kg.named().iter().map(|(_, v)| format_f64(*v)));
        let _ = writeln!(s, "{}", f.join(","));
    }
    s
}

/// Writes `dir/correlations.csv` atomically ([`write_atomic`]).
pub fn write_correlations_csv(dir: &Path, rows: &[CorrelationRow]) -> Result<(), IoError> {
    write_atomic(&dir.join(CORRELATIONS_FILE), correlations_csv_text(rows).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conditions_reject_bad_arguments_by_name() {
        let c = match Constants::builtin() {
            Ok(c) => c,
            Err(e) => panic!("{e}"),
        };
        let e = evaluate_conditions(55.0, 0.0, 1e-4, 3100.0, &c).err().map(|e| e.key);
        assert_eq!(e.as_deref(), Some("angle_deg"));
        let e = evaluate_conditions(-1.0, 30.0, 1e-4, 3100.0, &c).err().map(|e| e.key);
        assert_eq!(e.as_deref(), Some("velocity"));
    }

    #[test]
    fn totals_divide_by_the_erodent_mass() {
        let p = ModelErosion { finnie: 2.0, ..Default::default() };
        let row = |i| CorrelationRow {
            index: i,
            speed_m_per_s: 1.0,
            angle_deg: 30.0,
            max_penetration_m: 0.0,
            indentation_width_m: 0.0,
            erodent_mass_kg: 4.0,
            simulated_eroded_mass_kg: 1.0,
            predicted_kg: p,
        };
        let t = run_totals(&[row(0), row(1)]);
        assert_eq!(t.impacts, 2);
        assert!((t.models_kg_per_kg.finnie - 0.5).abs() < 1e-15);
        assert!((t.simulated_kg_per_kg - 0.25).abs() < 1e-15);
        let text = correlations_csv_text(&[row(0)]);
        assert_eq!(text.lines().count(), 2);
        assert_eq!(text.lines().nth(1).map(|l| l.split(',').count()), Some(correlations_csv_header().len()));
    }
}
