//! Damage: failure strain models ε_f and the guards around them.
//!
//! Damage accumulates as `D = Σ Δε̄ᵖ / ε_f` and a particle fails at D ≥ 1 (Leguizamón
//! et al. 2016, §2.3; `method.md` §4.3).
//!
//! **Triaxiality convention (the study's):** `η = p / σ_vm`, p the pressure, positive in
//! compression. With Table 2 (D1 −0.09, D2 0.27, D3 +0.48) ε_f(0) = D1 + D2 = 0.18 and ε_f
//! grows under compression. Data sets written for `σ* = σ_m/σ_vm = −η` are converted by
//! the loader (D3 → −D3), see [`TriaxialityConvention`].

use super::strength::johnson_cook::clamped_rate_ratio;

/// What a damage model supplies: the failure strain.
pub trait DamageModel {
    /// Equivalent plastic strain at failure ε_f (–) at triaxiality `η = p/σ_vm` (–,
    /// pressure positive in compression) and equivalent plastic strain rate `eqps_rate`
    /// (1/s). Always > 0 (possibly +∞: no damage).
    fn failure_strain(&self, triaxiality: f64, eqps_rate: f64) -> f64;
}

/// Smallest failure strain any model may return (–), and the default of the J-C material
/// value `min_failure_strain`. J-C with D1 < 0 gives ε_f ≤ 0 under strong tension (Table 2:
/// η ≤ ln(1/3)/0.48 = −2.29; set C: η ≤ −0.53, which plane-strain tension, η = −0.577,
/// reaches); ε_f is clamped there so D = Δε̄ᵖ/ε_f stays finite, and a point at the floor fails
/// once Δε̄ᵖ passes it. `summary.json` counts such failures (`failures_at_strain_floor`).
pub const MIN_FAILURE_STRAIN: f64 = 1e-6;

/// Bound on |η| (–). Plastic points have σ_vm = σ_y ≥ A, so |η| ≤ |p|/A (≈ 10 at 10 GPa for
/// Ti-6Al-4V); J-C fracture calibrations span |η| ≲ 3. The cap of 100 only acts on
/// near-stress-free points (where η is meaningless) and keeps exp(D3 η) finite for |D3| < 7.
pub const TRIAXIALITY_CAP: f64 = 100.0;

/// Relative von Mises floor: η is reported as 0 when `σ_vm ≤ 1e-12 · G` (a stress-free
/// point has no defined triaxiality; 1e-12·G is 46 mPa for Ti-6Al-4V, round-off level for
/// stresses of order GPa).
pub const TRIAXIALITY_VON_MISES_FLOOR_REL: f64 = 1e-12;

/// Guarded stress triaxiality `η = p/σ_vm` (–, study convention, pressure positive in
/// compression): 0 when `σ_vm ≤ TRIAXIALITY_VON_MISES_FLOOR_REL · G`, otherwise clamped to
/// `[−TRIAXIALITY_CAP, TRIAXIALITY_CAP]`. `pressure`, `von_mises`, `shear_modulus` in Pa.
#[inline]
pub fn triaxiality(pressure: f64, von_mises: f64, shear_modulus: f64) -> f64 {
    // A NaN σ_vm fails the comparison and reports 0.
    if von_mises > TRIAXIALITY_VON_MISES_FLOOR_REL * shear_modulus {
        (pressure / von_mises).clamp(-TRIAXIALITY_CAP, TRIAXIALITY_CAP)
    } else {
        0.0
    }
}

/// Failure-strain guard: `max(ε_f, MIN_FAILURE_STRAIN)` (NaN also maps to the minimum).
#[inline]
pub fn guard_failure_strain(eps_f: f64) -> f64 {
    if eps_f > MIN_FAILURE_STRAIN {
        eps_f
    } else {
        MIN_FAILURE_STRAIN
    }
}

/// How a material file writes the triaxiality in the J-C failure strain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TriaxialityConvention {
    /// `η = p/σ_vm`, pressure positive in compression (the study's; file value
    /// `"pressure-over-von-mises"`, the default). D3 is used as written.
    #[default]
    PressureOverVonMises,
    /// `σ* = σ_m/σ_vm = −p/σ_vm` (file value `"mean-stress-over-von-mises"`, most J-C
    /// tables). The loader stores D3 → −D3, since exp(D3' σ*) = exp(−D3' η).
    MeanStressOverVonMises,
}

impl TriaxialityConvention {
    /// The material-file spelling.
    pub fn as_str(&self) -> &'static str {
        match self {
            TriaxialityConvention::PressureOverVonMises => "pressure-over-von-mises",
            TriaxialityConvention::MeanStressOverVonMises => "mean-stress-over-von-mises",
        }
    }

    /// D3 in the study's convention (η = p/σ_vm) from D3 written in this convention.
    pub fn d3_in_study_convention(&self, d3: f64) -> f64 {
        match self {
            TriaxialityConvention::PressureOverVonMises => d3,
            TriaxialityConvention::MeanStressOverVonMises => -d3,
        }
    }
}

/// Johnson-Cook failure strain, isothermal, in the study's convention:
/// `ε_f = [D1 + D2 exp(D3 η)] [1 + D4 ln max(ε̄̇ᵖ/ε̇₀, 1)]`, η = p/σ_vm.
///
/// Leguizamón et al. 2016, Table 1 and Table 2 (D1 −0.09, D2 0.27, D3 0.48, D4 0.014,
/// ε̇₀ = 1 1/s); Johnson & Cook 1985 with the D5 thermal term dropped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JohnsonCookDamage {
    /// D1 (–).
    pub d1: f64,
    /// D2 (–).
    pub d2: f64,
    /// D3 (–), for η = p/σ_vm (already converted if the file used σ_m/σ_vm).
    pub d3: f64,
    /// D4 (–), rate sensitivity.
    pub d4: f64,
    /// Reference rate ε̇₀ (1/s), that of the J-C strength table.
    pub reference_rate: f64,
    /// Floor of ε_f (–), > 0: J-C with D1 < 0 gives ε_f ≤ 0 in strong tension, where the fit
    /// has no data; a point there fails once its plastic strain passes the floor (material
    /// file `min_failure_strain`, default [`MIN_FAILURE_STRAIN`]).
    pub min_failure_strain: f64,
}

impl JohnsonCookDamage {
    /// The unfloored `[D1 + D2 exp(D3 η)][1 + D4 ln max(ε̇/ε̇₀, 1)]` (–).
    #[inline]
    pub fn raw_failure_strain(&self, triaxiality: f64, eqps_rate: f64) -> f64 {
        let tri = self.d1 + self.d2 * (self.d3 * triaxiality).exp();
        let rate = 1.0 + self.d4 * clamped_rate_ratio(eqps_rate, self.reference_rate).ln();
        tri * rate
    }
}

impl DamageModel for JohnsonCookDamage {
    /// `max([D1 + D2 exp(D3 η)][1 + D4 ln max(ε̇/ε̇₀, 1)], min_failure_strain)` (NaN → the floor).
    #[inline]
    fn failure_strain(&self, triaxiality: f64, eqps_rate: f64) -> f64 {
        let raw = self.raw_failure_strain(triaxiality, eqps_rate);
        if raw > self.min_failure_strain {
            raw
        } else {
            self.min_failure_strain.max(MIN_FAILURE_STRAIN)
        }
    }
}

/// The damage models of the study.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Damage {
    /// No damage: ε_f = +∞, D never grows.
    None,
    /// Constant failure strain (the study's L-H and C-S runs: 0.18).
    MaxPlasticStrain {
        /// ε_f (–), > 0.
        failure_strain: f64,
    },
    /// Johnson-Cook failure strain.
    JohnsonCook(JohnsonCookDamage),
}

impl Damage {
    /// `true` when the failure strain at (η, ε̇) is the model's floor rather than its formula
    /// (only J-C has a floor that physical states reach).
    pub fn at_floor(&self, triaxiality: f64, eqps_rate: f64) -> bool {
        match self {
            // A NaN raw value also takes the floor (see `failure_strain`).
            Damage::JohnsonCook(d) => {
                d.failure_strain(triaxiality, eqps_rate) != d.raw_failure_strain(triaxiality, eqps_rate)
            }
            _ => false,
        }
    }
}

impl DamageModel for Damage {
    #[inline]
    fn failure_strain(&self, triaxiality: f64, eqps_rate: f64) -> f64 {
        match self {
            Damage::None => f64::INFINITY,
            Damage::MaxPlasticStrain { failure_strain } => guard_failure_strain(*failure_strain),
            Damage::JohnsonCook(d) => d.failure_strain(triaxiality, eqps_rate),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table2() -> JohnsonCookDamage {
        JohnsonCookDamage { d1: -0.09, d2: 0.27, d3: 0.48, d4: 0.014, reference_rate: 1.0, min_failure_strain: 1e-6 }
    }

    #[test]
    fn jc_failure_strain_is_0_18_at_zero_triaxiality_and_grows_under_compression() {
        let d = table2();
        let f0 = d.failure_strain(0.0, 0.5);
        assert!((f0 - 0.18).abs() <= 2.0 * f64::EPSILON, "ε_f(0) measured {f0}, expected 0.18");
        // values.txt "J-C failure strain" row (paper Table 2), printed to 1e-4: the function of
        // its argument is the same; the argument is η = p/σ_vm here (study convention).
        for (eta, want) in [(-1.0 / 3.0, 0.1401), (1.0 / 3.0, 0.2268), (0.6, 0.2701), (1.0, 0.3463)] {
            let got = d.failure_strain(eta, 0.0);
            assert!((got - want).abs() <= 0.5e-4, "η = {eta}: measured {got}, expected {want} ± 5e-5");
        }
        let mut prev = d.failure_strain(-1.0, 0.0);
        for k in 1..=40 {
            let eta = -1.0 + 0.1 * k as f64;
            let f = d.failure_strain(eta, 0.0);
            assert!(f > prev, "ε_f must grow with compression: ε_f({eta}) = {f} ≤ ε_f(prev) = {prev}");
            prev = f;
        }
    }

    #[test]
    fn jc_failure_strain_rate_factor_matches_values_txt() {
        // values.txt: rate factor at 1e5 1/s = 1.1611809565095832
        let f = table2().failure_strain(0.0, 1e5) / 0.18;
        assert!((f - 1.1611809565095832).abs() < 1e-14, "measured {f}, expected 1.1611809565095832");
    }

    #[test]
    fn jc_failure_strain_is_clamped_positive_in_strong_tension() {
        let f = table2().failure_strain(-5.0, 0.0);
        assert_eq!(f, MIN_FAILURE_STRAIN, "raw ε_f < 0 at η = −5 must clamp to {MIN_FAILURE_STRAIN}, got {f}");
    }

    #[test]
    fn jc_failure_strain_floor_is_the_material_value_and_reported() {
        // Set C (D2 0.20, D3 1.5) in plane-strain tension η = −1/√3: raw ε_f = −0.09 +
        // 0.2 exp(−0.866) = −0.0059 < 0, so the floor applies and is reported.
        let c = JohnsonCookDamage { d2: 0.20, d3: 1.5, min_failure_strain: 0.02, ..table2() };
        let eta = -1.0 / 3f64.sqrt();
        assert!(c.raw_failure_strain(eta, 0.0) < 0.0);
        assert_eq!(c.failure_strain(eta, 0.0), 0.02);
        let d = Damage::JohnsonCook(c);
        assert!(d.at_floor(eta, 0.0));
        assert!(!d.at_floor(0.0, 0.0), "ε_f(0) = 0.11 is the formula's");
        assert!(!Damage::MaxPlasticStrain { failure_strain: 0.18 }.at_floor(eta, 0.0));
    }

    #[test]
    fn triaxiality_is_zero_for_stress_free_point_and_capped() {
        let g = 45.8e9;
        assert_eq!(triaxiality(1e9, 0.0, g), 0.0);
        assert_eq!(triaxiality(1e9, 1e-3, g), 0.0);
        assert_eq!(triaxiality(1e9, 1e6, g), TRIAXIALITY_CAP);
        assert_eq!(triaxiality(-1e9, 1e6, g), -TRIAXIALITY_CAP);
        assert_eq!(triaxiality(5e8, 1e9, g), 0.5);
    }

    #[test]
    fn the_two_triaxiality_conventions_give_the_same_failure_strain() {
        let study = table2();
        let d3_file = -0.48; // the same set written for σ* = σ_m/σ_vm
        let conv = JohnsonCookDamage {
            d3: TriaxialityConvention::MeanStressOverVonMises.d3_in_study_convention(d3_file),
            ..study
        };
        for (p, vm) in [(3e8, 1.2e9), (-4e8, 1.1e9), (0.0, 1e9)] {
            let eta = p / vm;
            let sigma_star = -p / vm;
            let a = study.failure_strain(eta, 10.0);
            let b = conv.failure_strain(eta, 10.0);
            let direct = (-0.09 + 0.27 * (d3_file * sigma_star).exp()) * (1.0 + 0.014 * 10f64.ln());
            assert_eq!(a, b, "p = {p}: study {a} vs converted {b}");
            assert!((a - direct).abs() <= 1e-15, "p = {p}: {a} vs σ*-convention formula {direct}");
        }
    }
}
