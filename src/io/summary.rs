//! `summary.json` and `impacts.csv` (contracts.md, "Files of a run").
//!
//! Both are rewritten as a whole after every impact, through [`super::atomic`], so a killed run
//! always has a complete, parseable pair describing the impacts done so far.
//!
//! The JSON names are those of the contract (`max_normal_force_N`, `mean_ultimate_stress_Pa`,
//! …); the Rust field names are their snake-case forms and carry a `serde(rename)`.
//! `impacts.csv` has one row per [`ImpactRecord`] with the same names, 3-vectors split into
//! `_x`, `_y`, `_z` columns. Floats are written in the shortest representation that parses
//! back to the same `f64` (Rust's `{:e}`; `serde_json` uses the same shortest-round-trip rule),
//! so a value read from the CSV is bit-identical to the one read from the JSON. `None` is JSON
//! `null` and an empty CSV field. A non-finite float is JSON `null` (serde_json's rule) and
//! `NaN`/`inf`/`-inf` in the CSV.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::atomic::{write_atomic, write_atomic_or_in_place};
use super::IoError;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// File name of the run summary inside the run folder.
pub const SUMMARY_FILE: &str = "summary.json";
/// File name of the per-impact table inside the run folder.
pub const IMPACTS_FILE: &str = "impacts.csv";

/// State of a run, written as a lowercase string.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// All impacts done.
    Completed,
    /// Still running (the summary is rewritten after every impact).
    Running,
    /// Stopped by an error; `failure_reason` says why.
    Failed,
}

/// One impact of the erodent on the target (one row of `impacts.csv`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ImpactRecord {
    /// Impact number, from 0.
    pub index: usize,
    /// Aim point on the target surface (m).
    pub point_m: [f64; 3],
    /// Erodent velocity before contact (m/s).
    pub v_in_m_per_s: [f64; 3],
    /// Erodent velocity after separation (m/s).
    pub v_out_m_per_s: [f64; 3],
    /// Contact duration (s).
    pub contact_time_s: f64,
    /// Largest normal contact force (N).
    #[serde(rename = "max_normal_force_N")]
    pub max_normal_force_n: f64,
    /// Largest penetration of the sphere into the target surface (m).
    pub max_penetration_m: f64,
    /// Target mass removed during this impact (kg).
    pub eroded_mass_kg: f64,
    /// Erodent angular velocity after separation (rad/s).
    pub spin_out_rad_per_s: [f64; 3],
    /// Coefficient of restitution `|v_out| / |v_in|` (–).
    pub restitution: f64,
    /// Number of particles removed (damage ≥ 1) during this impact.
    pub failed_particles: usize,
    /// Mean plastic work density wᵖ of the particles removed in this impact (J/m³); `None`
    /// when none failed.
    #[serde(rename = "mean_plastic_work_density_at_failure_J_per_m3")]
    pub mean_plastic_work_density_at_failure_j_per_m3: Option<f64>,
    /// Mean peak von Mises stress of the particles removed in this impact (Pa); `None` when
    /// none failed.
    #[serde(rename = "mean_ultimate_stress_Pa")]
    pub mean_ultimate_stress_pa: Option<f64>,
    /// Mean equivalent plastic strain ε̄ᵖ at removal of the particles removed in this impact
    /// (–); `None` when none failed.
    pub mean_failure_plastic_strain: Option<f64>,
    /// Erodent mass delivered up to and including this impact (kg).
    pub cumulative_erodent_mass_kg: f64,
    /// Target mass eroded up to and including this impact (kg).
    pub cumulative_eroded_mass_kg: f64,
    /// Largest single-particle penalty overlap δ during the impact (m): with a well-chosen
    /// penalty factor it is a small fraction of `max_penetration_m`.
    #[serde(default)]
    pub max_penalty_overlap_m: f64,
    /// Diagnostic, not the eroded mass: ρ times the domain volume the removals of this impact
    /// uncovered (kg), the book fvpm used before the removed-mass convention.
    #[serde(default)]
    pub lost_domain_mass_kg: f64,
    /// Cumulative [`ImpactRecord::lost_domain_mass_kg`] (kg).
    #[serde(default)]
    pub cumulative_lost_domain_mass_kg: f64,
    /// Where the erodent first touched the target (m): the sphere surface point along the
    /// normal-force-weighted contact normal of the first contact step; zeros without contact.
    #[serde(default)]
    pub contact_point_m: [f64; 3],
    /// Local impact angle at the first contact, from the local surface (degrees, 90 = normal):
    /// `asin(v̂_in · n̂)`, n̂ the contact normal there; 0 without contact.
    #[serde(default)]
    pub local_angle_deg: f64,
    /// Mean von Mises stress in the failure step of the particles removed by damage in this
    /// impact (Pa); `None` when none failed.
    #[serde(rename = "mean_stress_at_failure_Pa", default)]
    pub mean_stress_at_failure_pa: Option<f64>,
    /// Magnitude of the net friction impulse on the erodent, |∫ f_friction dt| (N s).
    #[serde(rename = "friction_impulse_N_s", default)]
    pub friction_impulse_n_s: f64,
    /// `true` when the sphere was still in contact or on a path back into the target at
    /// `numerics.max_impact_time` and was taken away (its `v_out` is then the velocity at that
    /// moment); CSV 1/0.
    #[serde(default)]
    pub timed_out: bool,
    /// Time steps of the impact's approach (before first contact), contact (until the sphere
    /// has left) and relaxation phases.
    #[serde(default)]
    pub steps_approach: u64,
    /// See [`ImpactRecord::steps_approach`].
    #[serde(default)]
    pub steps_contact: u64,
    /// See [`ImpactRecord::steps_approach`].
    #[serde(default)]
    pub steps_relaxation: u64,
    /// Crater depth after the impact: the deepest point of the top surface (union of supports)
    /// below the original surface over the finest box (m, `run::crater`).
    #[serde(default)]
    pub crater_depth_m: f64,
    /// Highest point of the top surface above the original surface (the lip), m.
    #[serde(default)]
    pub lip_height_m: f64,
    /// Net volume below the original surface, `Σ (H₀ − H) ΔA` (m³).
    #[serde(default)]
    pub crater_volume_m3: f64,
    /// Highest damage `D = Σ Δε̄ᵖ/ε_f` among the target's particles at the end of the impact
    /// (–): the incubation's progress, since a particle is removed when its `D` reaches 1.
    /// `None` for impacts recorded before the field existed (an empty CSV cell).
    #[serde(default)]
    pub max_damage: Option<f64>,
    /// Mean stress triaxiality `η = p/σ_vm` in the failure step of the particles removed by
    /// damage in this impact (–, pressure positive in compression: > 0 compressive, −⅓
    /// uniaxial tension); `None` when none failed and for impacts recorded before the field
    /// existed.
    #[serde(default)]
    pub mean_triaxiality_at_failure: Option<f64>,
}

/// The run's figures, `summary.json` (contracts.md lists the minimum fields; all are here).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// `completed`, `running` or `failed`.
    pub status: RunStatus,
    /// Why the run failed (`None` unless `status` is `failed`).
    pub failure_reason: Option<String>,
    /// Case file the run was started from.
    pub case: String,
    /// Material name, e.g. `Ti-6Al-4V`.
    pub material: String,
    /// Strength model: `johnson-cook`, `cowper-symonds` or `linear-hardening`.
    pub model: String,
    /// Number of target particles at the start.
    pub n_particles: usize,
    /// Number of impacts done.
    pub n_impacts: usize,
    /// Target mass at the start (kg).
    pub initial_target_mass_kg: f64,
    /// Target mass now (kg); `initial_target_mass_kg − eroded_mass_kg` to round-off.
    pub target_mass_kg: f64,
    /// Erodent mass delivered so far (kg).
    pub erodent_mass_kg: f64,
    /// Target mass removed so far (kg): the sum of the removed particles' masses.
    pub eroded_mass_kg: f64,
    /// Diagnostic, not the eroded mass: ρ times the domain volume the removals uncovered (kg).
    #[serde(default)]
    pub lost_domain_mass_kg: f64,
    /// Steady erosion rate: slope of cumulative eroded vs erodent mass over the steady part
    /// (mg/g).
    pub erosion_rate_mg_per_g: f64,
    /// Half-width of the 95 % confidence interval of `erosion_rate_mg_per_g` (mg/g).
    pub erosion_rate_ci95_mg_per_g: f64,
    /// `true` once a steady part was detected (see `run::steady`).
    pub steady: bool,
    /// First impact of the steady part.
    pub steady_from_impact: Option<usize>,
    /// Mean plastic work density at failure over all removed particles (J/m³).
    #[serde(rename = "mean_plastic_work_density_at_failure_J_per_m3")]
    pub mean_plastic_work_density_at_failure_j_per_m3: Option<f64>,
    /// Mean peak von Mises stress of all removed particles (Pa).
    #[serde(rename = "mean_ultimate_stress_Pa")]
    pub mean_ultimate_stress_pa: Option<f64>,
    /// Mean equivalent plastic strain at removal over all removed particles (–).
    pub mean_failure_plastic_strain: Option<f64>,
    /// Mean von Mises stress in the failure step over all particles removed by damage (Pa).
    #[serde(rename = "mean_stress_at_failure_Pa", default)]
    pub mean_stress_at_failure_pa: Option<f64>,
    /// Mean stress triaxiality `η = p/σ_vm` in the failure step over all particles removed by
    /// damage (–, [`ImpactRecord::mean_triaxiality_at_failure`]).
    #[serde(default)]
    pub mean_triaxiality_at_failure: Option<f64>,
    /// Particles removed by damage whose failure strain in the failure step was the J-C floor
    /// (`johnson-cook.damage.min_failure_strain`) rather than the formula.
    #[serde(default)]
    pub failures_at_strain_floor: usize,
    /// Crater depth after the last impact (m; [`ImpactRecord::crater_depth_m`]).
    #[serde(default)]
    pub crater_depth_m: f64,
    /// Lip height after the last impact (m).
    #[serde(default)]
    pub lip_height_m: f64,
    /// Net crater volume after the last impact (m³).
    #[serde(default)]
    pub crater_volume_m3: f64,
    /// Impacts whose sphere was taken away at `numerics.max_impact_time` (see
    /// [`ImpactRecord::timed_out`]).
    #[serde(default)]
    pub timed_out_impacts: usize,
    /// Solver time steps taken.
    pub steps: u64,
    /// Wall-clock time of the run (s).
    pub wall_time_s: f64,
    /// Throughput: particle updates per wall-clock second.
    pub particle_steps_per_s: f64,
    /// Worker threads used.
    pub threads: usize,
    /// Kinetic plus deviatoric elastic energy diffused by the upwind remap of ALE particle
    /// shifting over the run (J); 0 when shifting is off (`numerics.ale_shift = 0`).
    #[serde(rename = "ale_diffusion_J", default)]
    pub ale_diffusion_j: f64,
    /// One entry per impact, in order.
    pub impacts: Vec<ImpactRecord>,
}

/// Writes `dir/summary.json` (pretty JSON) atomically.
pub fn write_summary(dir: &Path, summary: &Summary) -> Result<(), IoError> {
    let path = dir.join(SUMMARY_FILE);
    let mut text = serde_json::to_string_pretty(summary)
        .map_err(|e| IoError::new(&path, format!("cannot serialise summary: {e}")))?;
    text.push('\n');
    // The summary is the record of why a run stopped: on a full disk it is rewritten in place.
    write_atomic_or_in_place(&path, text.as_bytes())
}

/// Reads `dir/summary.json` back.
pub fn read_summary(dir: &Path) -> Result<Summary, IoError> {
    let path = dir.join(SUMMARY_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| IoError::new(&path, e))?;
    serde_json::from_str(&text).map_err(|e| IoError::new(&path, format!("invalid summary: {e}")))
}

impl Summary {
    /// The `running` summary a sweep writes into a case folder before it prepares the case: it
    /// holds the file's blocks, so that a failure on a full disk can overwrite it with the
    /// reason. Left behind by a killed process it means "start afresh" (no checkpoint).
    pub fn placeholder(case: &str, model: &str) -> Summary {
        Summary { status: RunStatus::Running, failure_reason: None, ..Summary::failed_before_start(case, model, "") }
    }

    /// The `failed` summary of a run that stopped before it could write one itself (it could
    /// not be prepared, or it panicked): the reason, the case and model, and zeros elsewhere.
    pub fn failed_before_start(case: &str, model: &str, reason: &str) -> Summary {
        Summary {
            status: RunStatus::Failed,
            failure_reason: Some(reason.to_owned()),
            case: case.to_owned(),
            material: String::new(),
            model: model.to_owned(),
            n_particles: 0,
            n_impacts: 0,
            initial_target_mass_kg: 0.0,
            target_mass_kg: 0.0,
            erodent_mass_kg: 0.0,
            eroded_mass_kg: 0.0,
            lost_domain_mass_kg: 0.0,
            erosion_rate_mg_per_g: 0.0,
            erosion_rate_ci95_mg_per_g: 0.0,
            steady: false,
            steady_from_impact: None,
            mean_plastic_work_density_at_failure_j_per_m3: None,
            mean_ultimate_stress_pa: None,
            mean_failure_plastic_strain: None,
            mean_stress_at_failure_pa: None,
            mean_triaxiality_at_failure: None,
            timed_out_impacts: 0,
            failures_at_strain_floor: 0,
            crater_depth_m: 0.0,
            lip_height_m: 0.0,
            crater_volume_m3: 0.0,
            steps: 0,
            wall_time_s: 0.0,
            particle_steps_per_s: 0.0,
            threads: 0,
            ale_diffusion_j: 0.0,
            impacts: Vec::new(),
        }
    }
}

/// Column names of `impacts.csv`, in order.
pub fn impacts_csv_header() -> Vec<String> {
    let mut h = vec!["index".to_string()];
    let vec3 = |h: &mut Vec<String>, name: &str| {
        for c in ["x", "y", "z"] {
            h.push(format!("{name}_{c}"));
        }
    };
    vec3(&mut h, "point_m");
    vec3(&mut h, "v_in_m_per_s");
    vec3(&mut h, "v_out_m_per_s");
    for n in ["contact_time_s", "max_normal_force_N", "max_penetration_m", "eroded_mass_kg"] {
        h.push(n.to_string());
    }
    vec3(&mut h, "spin_out_rad_per_s");
    for n in [
        "restitution",
        "failed_particles",
        "mean_plastic_work_density_at_failure_J_per_m3",
        "mean_ultimate_stress_Pa",
        "mean_failure_plastic_strain",
        "max_penalty_overlap_m",
        "cumulative_erodent_mass_kg",
        "cumulative_eroded_mass_kg",
        "lost_domain_mass_kg",
        "cumulative_lost_domain_mass_kg",
    ] {
        h.push(n.to_string());
    }
    vec3(&mut h, "contact_point_m");
    h.push("local_angle_deg".to_string());
    h.push("mean_stress_at_failure_Pa".to_string());
    h.push("friction_impulse_N_s".to_string());
    h.push("timed_out".to_string());
    for n in
        ["steps_approach", "steps_contact", "steps_relaxation", "crater_depth_m", "lip_height_m", "crater_volume_m3"]
    {
        h.push(n.to_string());
    }
    h.push("max_damage".to_string());
    h.push("mean_triaxiality_at_failure".to_string());
    h
}

/// Shortest text that parses back to exactly `v` (`{:e}`; `NaN`, `inf`, `-inf` when not finite).
pub fn format_f64(v: f64) -> String {
    if v.is_finite() {
        format!("{v:e}")
    } else if v.is_nan() {
        "NaN".to_string()
    } else if v > 0.0 {
        "inf".to_string()
    } else {
        "-inf".to_string()
    }
}

/// The full text of `impacts.csv` for `impacts` (header + one line per impact, `\n` endings).
pub fn impacts_csv_text(impacts: &[ImpactRecord]) -> String {
    let mut s = impacts_csv_header().join(",");
    s.push('\n');
    for r in impacts {
        let mut fields: Vec<String> = vec![r.index.to_string()];
        for v in [&r.point_m, &r.v_in_m_per_s, &r.v_out_m_per_s] {
            fields.extend(v.iter().map(|c| format_f64(*c)));
        }
        for v in [r.contact_time_s, r.max_normal_force_n, r.max_penetration_m, r.eroded_mass_kg] {
            fields.push(format_f64(v));
        }
        fields.extend(r.spin_out_rad_per_s.iter().map(|c| format_f64(*c)));
        fields.push(format_f64(r.restitution));
        fields.push(r.failed_particles.to_string());
        for o in
            [r.mean_plastic_work_density_at_failure_j_per_m3, r.mean_ultimate_stress_pa, r.mean_failure_plastic_strain]
        {
            fields.push(o.map(format_f64).unwrap_or_default());
        }
        fields.push(format_f64(r.max_penalty_overlap_m));
        fields.push(format_f64(r.cumulative_erodent_mass_kg));
        fields.push(format_f64(r.cumulative_eroded_mass_kg));
        fields.push(format_f64(r.lost_domain_mass_kg));
        fields.push(format_f64(r.cumulative_lost_domain_mass_kg));
        fields.extend(r.contact_point_m.iter().map(|c| format_f64(*c)));
        fields.push(format_f64(r.local_angle_deg));
        fields.push(r.mean_stress_at_failure_pa.map(format_f64).unwrap_or_default());
        fields.push(format_f64(r.friction_impulse_n_s));
        fields.push(u8::from(r.timed_out).to_string());
        for n in [r.steps_approach, r.steps_contact, r.steps_relaxation] {
            fields.push(n.to_string());
        }
        for v in [r.crater_depth_m, r.lip_height_m, r.crater_volume_m3] {
            fields.push(format_f64(v));
        }
        fields.push(r.max_damage.map(format_f64).unwrap_or_default());
        fields.push(r.mean_triaxiality_at_failure.map(format_f64).unwrap_or_default());
        let _ = writeln!(s, "{}", fields.join(","));
    }
    s
}

/// Writes `dir/impacts.csv` atomically (see the module docs for the format).
pub fn write_impacts_csv(dir: &Path, impacts: &[ImpactRecord]) -> Result<(), IoError> {
    write_atomic(&dir.join(IMPACTS_FILE), impacts_csv_text(impacts).as_bytes())
}

/// Reads `dir/impacts.csv` back into records (inverse of [`write_impacts_csv`]).
pub fn read_impacts_csv(dir: &Path) -> Result<Vec<ImpactRecord>, IoError> {
    let path = dir.join(IMPACTS_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| IoError::new(&path, e))?;
    let mut lines = text.lines();
    let header = lines.next().ok_or_else(|| IoError::new(&path, "empty file, no header"))?;
    let columns = impacts_csv_header();
    // Files written before the last columns existed (`max_damage`, then
    // `mean_triaxiality_at_failure`) read with those fields empty.
    let Some(n_cols) = (columns.len() - 2..=columns.len()).rev().find(|&k| header == columns[..k].join(",")) else {
        return Err(IoError::new(&path, format!("unexpected header {header:?}")));
    };
    let mut out = Vec::new();
    for (k, line) in lines.enumerate() {
        let row = k + 2;
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != n_cols {
            return Err(IoError::new(&path, format!("line {row}: {} fields, expected {n_cols}", f.len())));
        }
        let num = |i: usize| -> Result<f64, IoError> {
            f[i].parse::<f64>().map_err(|e| IoError::new(&path, format!("line {row}, column {i}: {:?}: {e}", f[i])))
        };
        let int = |i: usize| -> Result<usize, IoError> {
            f[i].parse::<usize>().map_err(|e| IoError::new(&path, format!("line {row}, column {i}: {:?}: {e}", f[i])))
        };
        let opt = |i: usize| -> Result<Option<f64>, IoError> {
            if f[i].is_empty() {
                Ok(None)
            } else {
                num(i).map(Some)
            }
        };
        let v3 = |i: usize| -> Result<[f64; 3], IoError> { Ok([num(i)?, num(i + 1)?, num(i + 2)?]) };
        out.push(ImpactRecord {
            index: int(0)?,
            point_m: v3(1)?,
            v_in_m_per_s: v3(4)?,
            v_out_m_per_s: v3(7)?,
            contact_time_s: num(10)?,
            max_normal_force_n: num(11)?,
            max_penetration_m: num(12)?,
            eroded_mass_kg: num(13)?,
            spin_out_rad_per_s: v3(14)?,
            restitution: num(17)?,
            failed_particles: int(18)?,
            mean_plastic_work_density_at_failure_j_per_m3: opt(19)?,
            mean_ultimate_stress_pa: opt(20)?,
            mean_failure_plastic_strain: opt(21)?,
            max_penalty_overlap_m: num(22)?,
            cumulative_erodent_mass_kg: num(23)?,
            cumulative_eroded_mass_kg: num(24)?,
            lost_domain_mass_kg: num(25)?,
            cumulative_lost_domain_mass_kg: num(26)?,
            contact_point_m: v3(27)?,
            local_angle_deg: num(30)?,
            mean_stress_at_failure_pa: opt(31)?,
            friction_impulse_n_s: num(32)?,
            timed_out: int(33)? != 0,
            steps_approach: int(34)? as u64,
            steps_contact: int(35)? as u64,
            steps_relaxation: int(36)? as u64,
            crater_depth_m: num(37)?,
            lip_height_m: num(38)?,
            crater_volume_m3: num(39)?,
            max_damage: if n_cols > 40 { opt(40)? } else { None },
            mean_triaxiality_at_failure: if n_cols > 41 { opt(41)? } else { None },
        });
    }
    Ok(out)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("fvpm-summary-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// Impacts with awkward floats (tiny, huge, many digits) so that any lossy formatting shows.
    pub(crate) fn sample_impacts(n: usize, seed: u64) -> Vec<ImpactRecord> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut cum_e = 0.0;
        let mut cum_t = 0.0;
        (0..n)
            .map(|i| {
                let mut r = || rng.random::<f64>();
                let m_e = 4.1e-6 * (1.0 + r());
                let m_t = if i < 2 { 0.0 } else { 1.0e-9 * r() };
                cum_e += m_e;
                cum_t += m_t;
                let failed = i >= 2;
                ImpactRecord {
                    index: i,
                    point_m: [1e-4 * (r() - 0.5), 0.0, -1.0e-300 * r()],
                    v_in_m_per_s: [100.0 * r(), 0.0, -100.0 / 3.0],
                    v_out_m_per_s: [0.1 + 0.2, -r(), 7.0],
                    contact_time_s: 1.234_567_890_123_4e-7 * r(),
                    max_normal_force_n: 1e3 * r(),
                    max_penetration_m: 1e-6 * r(),
                    eroded_mass_kg: m_t,
                    spin_out_rad_per_s: [r(), -r(), 1e10 * r()],
                    restitution: r(),
                    failed_particles: if failed { 3 + i } else { 0 },
                    mean_plastic_work_density_at_failure_j_per_m3: failed.then(|| 1e9 * r()),
                    mean_ultimate_stress_pa: failed.then(|| 1.1e9 * r()),
                    mean_failure_plastic_strain: failed.then(&mut r),
                    cumulative_erodent_mass_kg: cum_e,
                    cumulative_eroded_mass_kg: cum_t,
                    max_penalty_overlap_m: 1e-8 * r(),
                    lost_domain_mass_kg: 0.2 * m_t,
                    cumulative_lost_domain_mass_kg: 0.2 * cum_t,
                    contact_point_m: [1e-5 * r(), -1e-6 * r(), -1e-7 * r()],
                    local_angle_deg: 45.0 + r(),
                    mean_stress_at_failure_pa: failed.then(|| 1.0e9 * r()),
                    friction_impulse_n_s: 1e-8 * r(),
                    timed_out: i == 1,
                    steps_approach: 7,
                    steps_contact: 400 + i as u64,
                    steps_relaxation: 300,
                    crater_depth_m: 1e-6 * r(),
                    lip_height_m: 1e-7 * r(),
                    crater_volume_m3: 1e-16 * r(),
                    max_damage: (i != 1).then(&mut r),
                    mean_triaxiality_at_failure: failed.then(|| 2.0 * r() - 1.0),
                }
            })
            .collect()
    }

    pub(crate) fn sample_summary(impacts: Vec<ImpactRecord>) -> Summary {
        let last = impacts.last().cloned();
        Summary {
            status: RunStatus::Running,
            failure_reason: None,
            case: "cases/ti64-jc-45deg.toml".into(),
            material: "Ti-6Al-4V".into(),
            model: "johnson-cook".into(),
            n_particles: 12345,
            n_impacts: impacts.len(),
            initial_target_mass_kg: 1.0e-3,
            target_mass_kg: 1.0e-3 - last.as_ref().map_or(0.0, |l| l.cumulative_eroded_mass_kg),
            erodent_mass_kg: last.as_ref().map_or(0.0, |l| l.cumulative_erodent_mass_kg),
            eroded_mass_kg: last.as_ref().map_or(0.0, |l| l.cumulative_eroded_mass_kg),
            lost_domain_mass_kg: last.as_ref().map_or(0.0, |l| l.cumulative_lost_domain_mass_kg),
            erosion_rate_mg_per_g: 0.12,
            erosion_rate_ci95_mg_per_g: 0.01,
            steady: false,
            steady_from_impact: None,
            mean_plastic_work_density_at_failure_j_per_m3: None,
            mean_ultimate_stress_pa: Some(1.2e9),
            mean_failure_plastic_strain: None,
            mean_stress_at_failure_pa: None,
            mean_triaxiality_at_failure: None,
            timed_out_impacts: 0,
            failures_at_strain_floor: 0,
            crater_depth_m: 0.0,
            lip_height_m: 0.0,
            crater_volume_m3: 0.0,
            steps: 1_000_000,
            wall_time_s: 12.5,
            particle_steps_per_s: 3.3e6,
            threads: 2,
            ale_diffusion_j: 0.0,
            impacts,
        }
    }

    #[test]
    fn summary_json_has_the_contract_field_names() {
        let s = sample_summary(sample_impacts(3, 1));
        let v: serde_json::Value = serde_json::to_value(&s).unwrap();
        for key in [
            "status",
            "failure_reason",
            "case",
            "material",
            "model",
            "n_particles",
            "n_impacts",
            "initial_target_mass_kg",
            "target_mass_kg",
            "erodent_mass_kg",
            "eroded_mass_kg",
            "erosion_rate_mg_per_g",
            "erosion_rate_ci95_mg_per_g",
            "steady",
            "steady_from_impact",
            "mean_plastic_work_density_at_failure_J_per_m3",
            "mean_ultimate_stress_Pa",
            "mean_failure_plastic_strain",
            "steps",
            "wall_time_s",
            "particle_steps_per_s",
            "threads",
            "impacts",
        ] {
            assert!(v.get(key).is_some(), "summary.json lacks {key}");
        }
        assert_eq!(v["status"], "running");
        assert!(v["steady_from_impact"].is_null());
        assert!(v["mean_failure_plastic_strain"].is_null());
        let imp = &v["impacts"][0];
        for key in [
            "index",
            "point_m",
            "v_in_m_per_s",
            "v_out_m_per_s",
            "contact_time_s",
            "max_normal_force_N",
            "max_penetration_m",
            "eroded_mass_kg",
        ] {
            assert!(imp.get(key).is_some(), "impact entry lacks {key}");
        }
        assert_eq!(imp["point_m"].as_array().map(|a| a.len()), Some(3));
        assert!(imp["mean_ultimate_stress_Pa"].is_null(), "no failure in impact 0 must be null");
        for (st, txt) in [(RunStatus::Completed, "completed"), (RunStatus::Failed, "failed")] {
            assert_eq!(serde_json::to_value(st).unwrap(), txt);
        }
    }

    #[test]
    fn csv_and_json_agree_bit_for_bit() {
        let d = scratch("agree");
        let impacts = sample_impacts(25, 7);
        let s = sample_summary(impacts.clone());
        write_summary(&d, &s).unwrap();
        write_impacts_csv(&d, &impacts).unwrap();
        let json_text = std::fs::read_to_string(d.join(SUMMARY_FILE)).unwrap();
        let from_csv = read_impacts_csv(&d).unwrap();
        assert_eq!(from_csv.len(), impacts.len());
        // The CSV gives back every value bit for bit (Rust's `str::parse` is exact)...
        for (a, b) in from_csv.iter().zip(&impacts) {
            assert_eq!(a, b, "CSV row {} differs from what was written", a.index);
            assert_eq!(a.point_m[2].to_bits(), b.point_m[2].to_bits());
            assert_eq!(a.cumulative_eroded_mass_kg.to_bits(), b.cumulative_eroded_mass_kg.to_bits());
        }
        // ...and summary.json holds the shortest round-trip text of those same values: every
        // JSON number token of an impact parses (exactly) to the CSV's value.
        let expected = serde_json::to_string_pretty(&sample_summary(from_csv.clone())).unwrap() + "\n";
        assert_eq!(json_text, expected, "summary.json is the serialisation of the CSV values");
        for r in &from_csv {
            for v in [r.contact_time_s, r.cumulative_eroded_mass_kg, r.point_m[2], r.spin_out_rad_per_s[2]] {
                let token = serde_json::to_string(&v).unwrap();
                assert!(json_text.contains(&token), "{token} missing from summary.json");
                assert_eq!(token.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{token}");
            }
        }
        // serde_json's default float parser (no `float_roundtrip` feature) may be off by one
        // ulp on reading; everything else reads back exactly.
        let from_json = read_summary(&d).unwrap();
        assert_eq!(from_json.impacts.len(), impacts.len());
        for (a, b) in from_json.impacts.iter().zip(&impacts) {
            let ulps = (a.point_m[2].to_bits() as i64 - b.point_m[2].to_bits() as i64).abs();
            assert!(ulps <= 1, "impact {}: {ulps} ulp", a.index);
            assert_eq!(a.index, b.index);
            assert_eq!(a.mean_ultimate_stress_pa.is_some(), b.mean_ultimate_stress_pa.is_some());
        }
        assert_eq!((from_json.status, from_json.steady_from_impact), (s.status, s.steady_from_impact));
        let names: Vec<String> =
            std::fs::read_dir(&d).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into()).collect();
        assert_eq!(names.len(), 2, "only the two files, no temporaries: {names:?}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn csv_header_matches_json_names_with_split_vectors() {
        let h = impacts_csv_header();
        assert_eq!(h[0], "index");
        assert_eq!(&h[1..4], ["point_m_x", "point_m_y", "point_m_z"]);
        assert!(h.contains(&"max_normal_force_N".to_string()));
        assert!(h.contains(&"cumulative_eroded_mass_kg".to_string()));
        // Columns added later come after the older ones, so readers by position keep working.
        let pos = |n: &str| h.iter().position(|c| c == n).unwrap();
        assert!(pos("cumulative_eroded_mass_kg") < pos("lost_domain_mass_kg"));
        assert_eq!(&h[h.len() - 2..], ["max_damage", "mean_triaxiality_at_failure"]);
        // Every JSON key of an impact appears as a column (vectors as _x/_y/_z).
        let v = serde_json::to_value(&sample_impacts(3, 2)[2]).unwrap();
        for (k, val) in v.as_object().unwrap() {
            if val.is_array() {
                assert!(h.contains(&format!("{k}_x")), "column {k}_x missing");
            } else {
                assert!(h.contains(k), "column {k} missing");
            }
        }
        // Five 3-vectors (point, v_in, v_out, spin, contact point): two extra columns each.
        assert_eq!(v.as_object().unwrap().len() + 2 * 5, h.len(), "no extra columns");
    }

    /// A run folder written before `mean_triaxiality_at_failure` existed (one column fewer),
    /// or before `max_damage` too (two fewer), still reads, with those fields empty and
    /// everything else as written; a resumed run then rewrites it whole.
    #[test]
    fn impacts_written_before_the_last_columns_read_with_them_empty() {
        let d = scratch("old-header");
        let impacts = sample_impacts(4, 5);
        let text = impacts_csv_text(&impacts);
        let drop_last = |t: &str| -> String {
            t.lines().map(|l| l.rsplit_once(',').map_or(l, |(head, _)| head).to_owned() + "\n").collect()
        };
        let one_fewer = drop_last(&text);
        std::fs::write(d.join(IMPACTS_FILE), &one_fewer).unwrap();
        let back = read_impacts_csv(&d).unwrap();
        assert_eq!(back.len(), impacts.len());
        for (a, b) in back.iter().zip(&impacts) {
            assert_eq!(*a, ImpactRecord { mean_triaxiality_at_failure: None, ..b.clone() });
        }
        std::fs::write(d.join(IMPACTS_FILE), drop_last(&one_fewer)).unwrap();
        let back = read_impacts_csv(&d).unwrap();
        for (a, b) in back.iter().zip(&impacts) {
            assert_eq!(*a, ImpactRecord { max_damage: None, mean_triaxiality_at_failure: None, ..b.clone() });
        }
        std::fs::write(d.join(IMPACTS_FILE), drop_last(&drop_last(&one_fewer))).unwrap();
        assert!(read_impacts_csv(&d).is_err(), "three columns fewer is not a known header");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn float_format_round_trips_and_marks_non_finite() {
        for v in [0.1 + 0.2, 1e-300, -2.5e300, 5e-324, 0.0, -0.0, 1.0 / 3.0] {
            let s = format_f64(v);
            assert_eq!(s.parse::<f64>().ok().map(f64::to_bits), Some(v.to_bits()), "{v} -> {s}");
        }
        assert_eq!(format_f64(f64::NAN), "NaN");
        assert_eq!(format_f64(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn malformed_csv_is_an_error_naming_the_file_and_line() {
        let d = scratch("bad");
        let mut text = impacts_csv_text(&sample_impacts(2, 3));
        text.push_str("1,2,3\n");
        std::fs::write(d.join(IMPACTS_FILE), text).unwrap();
        let e = read_impacts_csv(&d).expect_err("must fail");
        assert!(e.to_string().contains("impacts.csv") && e.to_string().contains("line 4"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
