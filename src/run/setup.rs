//! From a resolved case to a ready [`Simulation`]: material lookup, target, solver, output
//! folder, or the state of `checkpoint.h5` for `--resume`.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::{fresh_state, impacts, OutputFiles, RunState, Simulation};
use crate::case::ResolvedCase;
use crate::contact::{friction, hertz, ContactParams};
use crate::error::{FvpmError, InputError};
use crate::material::{library, Material, ModelName};
use crate::particles::lattice::TargetSpec;
use crate::solver::{Solver, SolverParams, World};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// The target generator's input from the case.
pub fn target_spec(case: &ResolvedCase) -> TargetSpec {
    let t = &case.target;
    TargetSpec {
        finest_spacing: t.finest_spacing,
        levels: t.levels,
        kappa: t.kappa,
        fine_width: t.fine_width,
        fine_depth: t.fine_depth,
        buffer_layers: t.buffer_layers,
        fixed_layers: t.fixed_layers,
        damping_layers: t.damping_layers,
    }
}

/// Memory a run needs per particle (bytes), measured as the peak resident size over the
/// particle count: 211 MiB for the 19 008 particles of the default resolution (11.6 kB each;
/// most of it the per-slot arrays of ≈ 60 neighbour slots) and 45 MiB for the 3 096 of the
/// quickstart (15 kB, with the fixed part). Used to refuse cases that cannot fit.
pub const BYTES_PER_PARTICLE: f64 = 12.0e3;

/// Largest target the solver can index (particle and slot indices are `u32`).
pub const MAX_PARTICLES: f64 = 2.0e9;

/// Environment variable that sets the memory a run may use, GiB (default: the machine's
/// available memory, `MemAvailable` of `/proc/meminfo`).
pub const MEMORY_LIMIT_ENV: &str = "FVPM_MEMORY_LIMIT_GIB";

/// The memory a run may use (bytes) and where the figure comes from: `FVPM_MEMORY_LIMIT_GIB`
/// when set to a positive number, else `MemAvailable` of `/proc/meminfo`; `None` when neither
/// is known.
pub fn memory_limit() -> Option<(f64, &'static str)> {
    if let Some(gib) = std::env::var(MEMORY_LIMIT_ENV).ok().and_then(|v| v.trim().parse::<f64>().ok()) {
        if gib.is_finite() && gib > 0.0 {
            return Some((gib * 1024f64.powi(3), "FVPM_MEMORY_LIMIT_GIB"));
        }
    }
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb: f64 = info
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some((kb * 1024.0, "the machine's available memory"))
}

/// Particle count of the case's target, counted in floating point (no wrap-around).
pub fn particle_count(case: &ResolvedCase) -> f64 {
    target_spec(case).count_per_level_f64().iter().sum()
}

/// Refuses a target too large to build: more particles than the solver can index, or an
/// estimated memory ([`BYTES_PER_PARTICLE`] per particle) above `limit` (bytes, from
/// [`memory_limit`]). The error names the target key that, set back to its default, shrinks
/// the target most (the one that made it large).
pub fn check_target_size(case: &ResolvedCase, file: &str, limit: Option<(f64, &str)>) -> Result<(), InputError> {
    let n = particle_count(case);
    let bytes = n * BYTES_PER_PARTICLE;
    let gib = |b: f64| b / 1024f64.powi(3);
    let reason = if !(n.is_finite() && n <= MAX_PARTICLES) {
        format!("the target would have {n:.3e} particles, more than the {MAX_PARTICLES:.1e} the solver can index")
    } else {
        match limit {
            Some((cap, source)) if bytes > cap => format!(
                "the target would have {n:.3e} particles, ≈ {:.3} GiB at ≈ {:.0} kB each, more than the {:.3} GiB of \
                 {source} (set {MEMORY_LIMIT_ENV} to allow more)",
                gib(bytes),
                BYTES_PER_PARTICLE / 1e3,
                gib(cap)
            ),
            _ => return Ok(()),
        }
    };
    // Each target key set back to its default (where that is smaller), and the count it gives.
    let d = crate::case::Target::default();
    let shrunk = |key: &str| {
        let mut c = case.clone();
        let t = &mut c.target;
        match key {
            "target.finest_spacing" => t.finest_spacing = t.finest_spacing.max(d.finest_spacing),
            "target.fine_width" => t.fine_width = t.fine_width.min(d.fine_width),
            "target.fine_depth" => t.fine_depth = t.fine_depth.min(d.fine_depth),
            "target.levels" => t.levels = t.levels.min(d.levels),
            _ => t.buffer_layers = t.buffer_layers.min(d.buffer_layers),
        }
        particle_count(&c)
    };
    let key =
        ["target.finest_spacing", "target.fine_width", "target.fine_depth", "target.levels", "target.buffer_layers"]
            .into_iter()
            .map(|k| (k, shrunk(k)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or("target.finest_spacing", |(k, _)| k);
    Err(InputError::new(file, key, reason))
}

/// Steps per impact above which `fvpm check` and `fvpm run` warn: 10⁷ steps are hours per
/// impact even for a small target (the standard case takes ≈ 10³).
pub const ABSURD_STEPS_PER_IMPACT: f64 = 1.0e7;

/// The expected cost of one impact: acoustic `Δt = C Δx/(c_L + v)`, a contact time of the
/// order of the elastic Hertz estimate `2.87 (m²/(R E*² vₙ))^{1/5}`, and at most
/// `(start_gap/vₙ + t_c + relaxation_time)/Δt` steps.
#[derive(Debug, Clone, Copy)]
pub struct ImpactCost {
    /// Acoustic time step (s).
    pub dt: f64,
    /// Hertz contact time estimate (s).
    pub contact_time: f64,
    /// Upper estimate of the steps per impact.
    pub steps: f64,
    /// The relaxation cap (s), for the warning.
    relaxation_time: f64,
    max_impact_time: f64,
}

impl ImpactCost {
    /// A one-line warning when the steps per impact are absurd ([`ABSURD_STEPS_PER_IMPACT`]),
    /// naming the time that makes them so.
    pub fn warning(&self) -> Option<String> {
        if self.steps.is_finite() && self.steps <= ABSURD_STEPS_PER_IMPACT {
            return None;
        }
        let (key, t) = if self.relaxation_time >= self.max_impact_time {
            ("numerics.relaxation_time", self.relaxation_time)
        } else {
            ("numerics.max_impact_time", self.max_impact_time)
        };
        Some(format!(
            "about {:.2e} steps per impact (Δt {:.3e} s): {key} = {t:e} s is far longer than the ≈ {:.1e} s an \
             impact needs",
            self.steps, self.dt, self.contact_time
        ))
    }
}

/// See [`ImpactCost`].
pub fn expected_steps_per_impact(case: &ResolvedCase, mat: &Material) -> ImpactCost {
    let dt = case.numerics.cfl * case.target.finest_spacing / (mat.longitudinal_wave_speed() + case.erodent.velocity);
    let m = case.erodent_mass();
    let r = 0.5 * case.erodent.diameter;
    let e_star = contact_params(case, mat).effective_modulus;
    let vn = case.erodent.velocity * case.erodent.angle_deg.to_radians().sin();
    let tc = 2.87 * (m * m / (r * e_star * e_star * vn)).powf(0.2);
    let n = &case.numerics;
    let t_contact = case.erodent.start_gap / vn + tc.min(n.max_impact_time);
    ImpactCost {
        dt,
        contact_time: tc,
        steps: t_contact / dt + n.relaxation_time / (dt * n.effective_relaxation_step_factor()),
        relaxation_time: n.relaxation_time,
        max_impact_time: n.max_impact_time,
    }
}

/// Model enum from the case's model name.
pub fn model_of(case: &ResolvedCase, file: &str) -> Result<ModelName, InputError> {
    ModelName::parse(case.model_name())
        .ok_or_else(|| InputError::new(file, "target.model", format!("unknown model {:?}", case.model_name())))
}

/// Loads the case's material: `materials/<stem>.toml` next to the case (its folder or its
/// parent), then `./materials/`, then the copy built into the binary.
pub fn load_material(case: &ResolvedCase, case_path: Option<&Path>, file: &str) -> Result<Material, InputError> {
    let model = model_of(case, file)?;
    let stem = &case.target.material;
    let name = format!("{stem}.toml");
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(p) = case_path.and_then(|p| p.parent()) {
        dirs.push(p.join("materials"));
        if let Some(pp) = p.parent() {
            dirs.push(pp.join("materials"));
        }
    }
    dirs.push(PathBuf::from("materials"));
    for d in dirs {
        let f = d.join(&name);
        if f.is_file() {
            return library::load_material(&f, model, &case.material);
        }
    }
    match library::embedded_material(stem) {
        Some(text) => library::load_material_str(text, &name, model, &case.material),
        None => Err(InputError::new(
            file,
            "target.material",
            format!("no material file {name} found (looked in materials/ next to the case and in ./materials)"),
        )),
    }
}

/// Solver parameters from the case (absorbing-layer rate: `c_L / band` when not given).
pub fn solver_params(case: &ResolvedCase, mat: &Material) -> SolverParams {
    let spec = target_spec(case);
    let b = spec.boxes();
    let coarse = b.spacing.last().copied().unwrap_or(case.target.finest_spacing);
    let band = case.target.damping_layers as f64 * coarse;
    let boundary = if case.target.damping_rate > 0.0 {
        case.target.damping_rate
    } else if band > 0.0 {
        mat.longitudinal_wave_speed() / band
    } else {
        0.0
    };
    SolverParams {
        cfl: case.numerics.cfl,
        contact_cfl: case.numerics.contact_cfl,
        boundary_damping: boundary,
        geometry_tolerance: case.numerics.geometry_tolerance,
        curvature_clip: case.numerics.stress_reconstruction,
        ale: crate::solver::ale::AleParams { shift: case.numerics.ale_shift, distortion: case.numerics.ale_distortion },
        multirate: case.numerics.multirate,
        damage_regularisation: case.damage.solver_rule(),
        riemann_dissipation: case.numerics.riemann_dissipation,
        ..Default::default()
    }
}

/// Relaxation damping (1/s): given, or twice the angular frequency of the block's lowest
/// thickness mode, `2 · π c_L /(2 H)` (critical damping of that mode).
pub fn relaxation_damping(case: &ResolvedCase, mat: &Material) -> f64 {
    if case.numerics.relaxation_damping > 0.0 {
        return case.numerics.relaxation_damping;
    }
    let b = target_spec(case).boxes();
    let depth = b.depth.last().copied().unwrap_or(case.target.fine_depth);
    2.0 * std::f64::consts::PI * mat.longitudinal_wave_speed() / (2.0 * depth)
}

/// Contact parameters: E* from the target and the erodent (rigid: 1/E_s = 0); the stick
/// spring from Mindlin's ratio of the target's ν; spin as the case says.
pub fn contact_params(case: &ResolvedCase, mat: &Material) -> ContactParams {
    let e = &case.erodent;
    let erodent = if e.rigid { None } else { Some((e.youngs_modulus, e.poisson_ratio)) };
    ContactParams {
        penalty_factor: case.numerics.penalty_factor,
        effective_modulus: hertz::effective_modulus(mat.elastic.youngs_modulus, mat.elastic.poisson_ratio, erodent),
        friction: e.friction,
        tangential_stiffness_ratio: friction::mindlin_stiffness_ratio(mat.elastic.poisson_ratio),
        rotation: e.rotation,
    }
}

/// Where a resumed run keeps the `case.toml` its checkpointed impacts ran with, when it goes on
/// with a changed case.
pub const PREVIOUS_CASE_FILE: &str = "case.previous.toml";

/// Moves an existing `case.previous.toml` of `out_dir` to the first free
/// `case.previous.N.toml` (N = 2, 3, …), so the next change of settings does not overwrite it;
/// best effort (a failure leaves it where it is, to be overwritten).
pub fn keep_older_previous_case(out_dir: &Path) {
    let current = out_dir.join(PREVIOUS_CASE_FILE);
    if !current.is_file() {
        return;
    }
    if let Some(free) = (2..).map(|n| out_dir.join(format!("case.previous.{n}.toml"))).find(|p| !p.exists()) {
        let _ = std::fs::rename(&current, free);
    }
}

/// The dotted keys whose values differ between two resolved case files (`old → new`), sorted
/// by key, leaving out `numerics.threads` (results do not depend on it) and keys the old file
/// lacks whose new value is their default (a key added by a later build, e.g.
/// `numerics.multirate`: the old run had its default behaviour); unparsable text gives no keys.
pub fn changed_keys(old: &str, new: &str) -> Vec<String> {
    fn default_at(path: &str) -> Option<toml::Value> {
        let mut v = toml::Value::Table(crate::case::ResolvedCase::default().to_table().ok()?);
        for part in path.split('.') {
            v = v.as_table()?.get(part)?.clone();
        }
        Some(v)
    }
    fn walk(old: Option<&toml::Value>, new: &toml::Value, prefix: &str, out: &mut Vec<String>) {
        match (old, new) {
            (Some(toml::Value::Table(o)), toml::Value::Table(n)) => {
                for (k, v) in n {
                    let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    walk(o.get(k), v, &key, out);
                }
            }
            (Some(o), n) if o == n => {}
            _ if prefix == "numerics.threads" => {}
            (None, n) if default_at(prefix).as_ref() == Some(n) => {}
            (o, n) => out.push(match o {
                Some(o) => format!("{prefix} {o} → {n}"),
                None => format!("{prefix} (new) → {n}"),
            }),
        }
    }
    let (Ok(o), Ok(n)) = (old.parse::<toml::Table>(), new.parse::<toml::Table>()) else { return Vec::new() };
    let mut out = Vec::new();
    walk(Some(&toml::Value::Table(o)), &toml::Value::Table(n), "", &mut out);
    out
}

/// Prepares the run of `case` into `out_dir`: builds the simulation, fresh or resumed from
/// `out_dir/checkpoint.h5`.
pub fn prepare(
    case: ResolvedCase,
    case_label: &str,
    case_path: Option<&Path>,
    out_dir: &Path,
    resume: bool,
    verbosity: i8,
) -> Result<Simulation, FvpmError> {
    check_target_size(&case, case_label, memory_limit())?;
    let mat = load_material(&case, case_path, case_label)?;
    if let Some(w) = expected_steps_per_impact(&case, &mat).warning() {
        if verbosity >= 0 {
            eprintln!("{case_label}: warning: {w}");
        }
    }
    let out_err =
        |e: std::io::Error| InputError::new(out_dir.display().to_string(), "--out", format!("cannot be written: {e}"));
    std::fs::create_dir_all(out_dir).map_err(out_err)?;
    let probe = out_dir.join(".fvpm-write-test");
    std::fs::write(&probe, b"").map_err(out_err)?;
    let _ = std::fs::remove_file(&probe);
    let out = OutputFiles { dir: out_dir.to_path_buf() };
    let params = solver_params(&case, &mat);
    let contact = contact_params(&case, &mat);
    let relax = relaxation_damping(&case, &mat);
    let fresh = target_spec(&case).build();
    // The crater reference: the top of the initial lattice over the finest box, sampled at half
    // the finest spacing.
    let initial_surface =
        super::crater::HeightMap::of(&fresh, 0.5 * case.target.fine_width, 0.5 * case.target.finest_spacing);
    let mut geometry_state = None;
    let state = if resume {
        let ck = out.checkpoint();
        let bad = |reason: String| FvpmError::Input(InputError::new(ck.display().to_string(), "--resume", reason));
        let (particles, json) = crate::io::checkpoint::read_checkpoint(&ck).map_err(|e| bad(e.to_string()))?;
        let mut v: serde_json::Value =
            serde_json::from_str(&json).map_err(|e| bad(format!("not an fvpm run state: {e}")))?;
        super::migrate_state(&mut v);
        let mut st: RunState = serde_json::from_value(v).map_err(|e| bad(format!("not an fvpm run state: {e}")))?;
        if !super::check_state_format(&st) {
            return Err(bad(format!("unknown state format {:?}", st.format)));
        }
        if particles.len() != st.world.acceleration.len() {
            return Err(bad("particle count and state disagree".into()));
        }
        check_checkpoint_matches_case(&particles, st.world.failures.len(), &fresh).map_err(bad)?;
        st.world.particles = particles;
        geometry_state = crate::io::checkpoint::read_checkpoint_geometry(&ck).map_err(|e| bad(e.to_string()))?;
        st
    } else {
        fresh_state(World { particles: fresh.clone(), ..Default::default() })
    };
    let mut state = state;
    let mut solver = if resume {
        let why = if geometry_state.is_some() {
            "its geometry history does not fit its particles"
        } else {
            "it has no geometry history (written by an older build, or stripped)"
        };
        let amortised = params.geometry_tolerance > 0.0;
        let (solver, continued) = Solver::resume(params, mat, contact, &mut state.world, geometry_state);
        if amortised && !continued && verbosity >= 0 {
            eprintln!(
                "{case_label}: warning: {}: {why}; the geometry is evaluated afresh, so the run does not \
                 continue bit for bit as an uninterrupted one",
                out.checkpoint().display()
            );
        }
        solver
    } else {
        Solver::new(params, mat, contact, &mut state.world)
    };
    // The allowed domain is the one of the case's initial target (as in a fresh run), not of
    // the checkpoint's positions: otherwise a run that failed because a particle left the
    // domain would, resumed, take that particle's position as the new extent and go on.
    // Same formula as `Solver::new`.
    let extent = fresh.position.iter().map(|x| x.norm()).fold(0.0, f64::max);
    solver.domain_radius = 10.0 * extent.max(1e-9);
    let text = case.to_toml_string()?;
    let case_file = out_dir.join("case.toml");
    if resume {
        // A resumed run continues with the case it is given now; if that differs from the one
        // the checkpointed impacts ran with, say which keys changed and keep the old file.
        if let Ok(before) = std::fs::read_to_string(&case_file) {
            let changed = changed_keys(&before, &text);
            if !changed.is_empty() {
                let kept = out_dir.join(PREVIOUS_CASE_FILE);
                // An earlier change's record is not overwritten: it moves to the first free
                // `case.previous.N.toml` (N ≥ 2), so every set of settings the impacts ran with stays.
                keep_older_previous_case(out_dir);
                let where_kept = match std::fs::rename(&case_file, &kept) {
                    Ok(()) => format!("kept in {}", kept.display()),
                    Err(e) => format!("which could not be kept ({e})"),
                };
                if verbosity >= 0 {
                    eprintln!(
                        "{case_label}: warning: resuming with changed settings ({}); the impacts before the \
                         checkpoint ran with the old ones, {where_kept}",
                        changed.join(", ")
                    );
                }
            }
        }
    }
    crate::io::atomic::write_atomic(&case_file, text.as_bytes())?;
    let points = impacts::impact_points(case.erodent.seed, case.erodent.impacts as usize, case.erodent.spot_diameter);
    Ok(Simulation {
        case,
        case_label: case_label.to_owned(),
        solver,
        state,
        points,
        out,
        relax_damping: relax,
        threads: rayon::current_num_threads(),
        stop: Arc::new(AtomicBool::new(false)),
        verbosity,
        max_steps: None,
        failure_reported: false,
        session: super::Session::started(),
        initial_surface,
    })
}

/// Checks that a checkpoint's particles come from the target of this case: every particle
/// removed since the start has a failure record, so the checkpoint's particles plus its
/// failure records must be the case's initial particle count, and each particle must exist
/// in the case's initial target with the same level, spacing and fixed flag.
fn check_checkpoint_matches_case(
    particles: &crate::particles::Particles,
    removed: usize,
    fresh: &crate::particles::Particles,
) -> Result<(), String> {
    let (n, n0) = (particles.len(), fresh.len());
    if n + removed != n0 {
        return Err(format!(
            "checkpoint is from another case: it has {n} particles and {removed} removed, \
             this case's target has {n0}"
        ));
    }
    let index: std::collections::HashMap<u64, usize> = fresh.id.iter().enumerate().map(|(i, id)| (*id, i)).collect();
    for i in 0..n {
        let id = particles.id[i];
        let same = index.get(&id).is_some_and(|&k| {
            fresh.level[k] == particles.level[i]
                && fresh.spacing[k].to_bits() == particles.spacing[i].to_bits()
                && fresh.fixed[k] == particles.fixed[i]
        });
        if !same {
            return Err(format!(
                "checkpoint is from another case: particle {id} (level {}, spacing {:e} m) is not in this case's target",
                particles.level[i], particles.spacing[i]
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::{changed_keys, keep_older_previous_case, PREVIOUS_CASE_FILE};

    #[test]
    fn changed_keys_names_each_differing_dotted_key_with_both_values() {
        let old = "[numerics]\ncfl = 0.3\nthreads = 2\n[erodent]\nimpacts = 40\n";
        let new = "[numerics]\ncfl = 0.45\nthreads = 1\n[erodent]\nimpacts = 40\nseed = 2\n";
        assert_eq!(
            changed_keys(old, new),
            vec!["erodent.seed (new) → 2".to_owned(), "numerics.cfl 0.3 → 0.45".to_owned()]
        );
        assert!(changed_keys(new, new).is_empty());
        // A key the old file lacks, at its default: not a change (a later build added it).
        assert!(changed_keys("[numerics]\ncfl = 0.45\n", "[numerics]\ncfl = 0.45\nmultirate = false\n").is_empty());
        assert_eq!(
            changed_keys("[numerics]\ncfl = 0.45\n", "[numerics]\ncfl = 0.45\nmultirate = true\n"),
            vec!["numerics.multirate (new) → true".to_owned()]
        );
        assert!(changed_keys("not = [toml", new).is_empty());
    }

    #[test]
    fn an_earlier_previous_case_is_kept_under_the_first_free_number() {
        let dir = std::env::temp_dir().join(format!("fvpm-previous-case-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        keep_older_previous_case(&dir); // nothing to keep: nothing happens
        assert!(std::fs::read_dir(&dir).unwrap().next().is_none());
        for text in ["first", "second", "third"] {
            keep_older_previous_case(&dir);
            std::fs::write(dir.join(PREVIOUS_CASE_FILE), text).unwrap();
        }
        let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
        assert_eq!(read("case.previous.2.toml"), "first");
        assert_eq!(read("case.previous.3.toml"), "second");
        assert_eq!(read(PREVIOUS_CASE_FILE), "third");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
