//! `checkpoint.h5`: the full solver state for `--resume`, written atomically.
//!
//! # Layout (format `fvpm-checkpoint`, version 2)
//!
//! Root attributes `format = "fvpm-checkpoint"` (variable-length UTF-8) and `version = 2`
//! (i64), then one dataset per [`Particles`] field, `n` rows each, stored with the field's own
//! type so every `f64` keeps its exact bit pattern. The datasets follow the fields' table in
//! `particles` ([`Particles::columns`], [`Particles::from_columns`]), so a new field is written
//! and read without a change here (and must be added to this table, which a test checks):
//!
//! | dataset | shape | type | field |
//! |---|---|---|---|
//! | `particles/id` | n | u64 | `id` |
//! | `particles/level` | n | u8 | `level` |
//! | `particles/position`, `particles/velocity` | n × 3 | f64 | `Vec3` x, y, z |
//! | `particles/spacing`, `support_radius`, `volume`, `mass`, `void_volume`, `density`, `pressure`, `damping` | n | f64 | same name |
//! | `particles/stress_dev` | n × 6 | f64 | `SymTensor3` xx, yy, zz, xy, yz, xz |
//! | `particles/plastic` | n × 5 | f64 | `PlasticState` eqps, eqps_rate, damage, plastic_work, peak_von_mises |
//! | `particles/fixed` | n | u8 | `fixed` (0/1) |
//! | `state_json` | scalar | variable-length UTF-8 | the rest of the run's state, JSON from the caller |
//!
//! An amortised run also stores its geometry history, group `geometry` ([`GeometryState`];
//! `m` neighbour slots): without it `--resume` evaluates the geometry afresh and the run
//! continues, but not bit for bit as the uninterrupted one ([`crate::solver::Solver::resume`]).
//! A reader that does not know the group ignores it, so the version stays 2.
//!
//! | dataset | shape | type | field |
//! |---|---|---|---|
//! | `geometry/ptr` | n + 1 | u32 | exact neighbour CSR row offsets |
//! | `geometry/index` | m | u32 | neighbour per slot |
//! | `geometry/gamma_on`, `geometry/rel_ref` | m × 3 | f64 | Γ per slot, the amortisation's reference `xₖ − xⱼ` |
//! | `geometry/boundary_vector` | n × 3 | f64 | βᵇ |
//! | `geometry/boundary_area` | n | f64 | Aᵇ |
//! | `geometry/arcs` | n | u32 | arcs at the last evaluation |
//! | `geometry/ale_ref` | n × 3 or 0 × 3 | f64 | ALE reference offsets (none when shifting is off) |
//! | `geometry/held_velocity_gradient`, `geometry/held_moment_inverse` | n × 9 | f64 | multi-rate runs only: L̃ᵢ and Mᵢ⁻¹ of each row's last evaluation (column-major) |
//! | `geometry/held_stress_gradient` | n × 21 | f64 | multi-rate runs only: the seven stress gradients of each row's last evaluation |
//!
//! Version 2 added `void_volume` and books as eroded the whole mass of removed particles;
//! version 1 checkpoints (eroded mass as ρ × lost domain volume) are refused, not converted.
//!
//! The file is built as `<path>.tmp-<pid>`, `fsync`ed and renamed onto `path`
//! ([`super::atomic`]), so `checkpoint.h5` is always either the previous or the new complete
//! checkpoint. [`read_checkpoint`] validates everything it reads and never panics: a file that
//! is not HDF5 or is truncated, has a missing or different format/version, lacks a dataset or
//! has datasets of inconsistent length gives a [`CheckpointError`] displayed as `path: reason`.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::atomic::write_atomic_with;
use crate::math::Vec3;
use crate::particles::{Column, ColumnKind, Particles};
use crate::solver::{GeometryState, GeometryStateRef};
use hdf5::types::VarLenUnicode;
use hdf5::{File, Group, H5Type};
use std::path::Path;

/// Value of the root `format` attribute.
pub const CHECKPOINT_FORMAT: &str = "fvpm-checkpoint";
/// Layout version written, and the only one read.
pub const CHECKPOINT_VERSION: i64 = 2;

/// Why a checkpoint could not be written or read. Every variant names the file; `Display` is
/// `path: reason`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CheckpointError {
    /// Not an HDF5 file, a truncated one, or unreadable.
    #[error("{path}: cannot open as HDF5 (not an HDF5 file, or truncated): {reason}")]
    Open {
        /// The checkpoint file.
        path: String,
        /// The HDF5 library's message.
        reason: String,
    },
    /// HDF5, but the `format` attribute is missing or not `fvpm-checkpoint`.
    #[error("{path}: not an fvpm checkpoint: {reason}")]
    Format {
        /// The checkpoint file.
        path: String,
        /// What was found instead.
        reason: String,
    },
    /// The `version` attribute is missing or is not the one this build reads.
    #[error("{path}: checkpoint version {found}, this build reads version {expected}")]
    Version {
        /// The checkpoint file.
        path: String,
        /// Version found (`"missing"` when absent).
        found: String,
        /// [`CHECKPOINT_VERSION`].
        expected: i64,
    },
    /// A dataset is missing or cannot be read with the expected type.
    #[error("{path}: dataset {name}: {reason}")]
    Dataset {
        /// The checkpoint file.
        path: String,
        /// Dataset path inside the file.
        name: String,
        /// What went wrong.
        reason: String,
    },
    /// Datasets disagree on the number of particles or have the wrong width.
    #[error("{path}: dataset {name} has shape {found:?}, expected {expected:?}")]
    Shape {
        /// The checkpoint file.
        path: String,
        /// Dataset path inside the file.
        name: String,
        /// Shape found.
        found: Vec<usize>,
        /// Shape expected.
        expected: Vec<usize>,
    },
    /// Writing failed (the previous checkpoint, if any, is unchanged).
    #[error("{path}: cannot write checkpoint: {reason}")]
    Write {
        /// The checkpoint file.
        path: String,
        /// What went wrong.
        reason: String,
    },
}

impl CheckpointError {
    /// The file the error is about.
    pub fn path(&self) -> &str {
        match self {
            CheckpointError::Open { path, .. }
            | CheckpointError::Format { path, .. }
            | CheckpointError::Version { path, .. }
            | CheckpointError::Dataset { path, .. }
            | CheckpointError::Shape { path, .. }
            | CheckpointError::Write { path, .. } => path,
        }
    }
}

impl From<CheckpointError> for crate::error::FvpmError {
    fn from(e: CheckpointError) -> Self {
        let path = e.path().to_string();
        let full = e.to_string();
        let reason = full.strip_prefix(&format!("{path}: ")).unwrap_or(&full).to_string();
        crate::error::FvpmError::Io { path, reason }
    }
}

/// Writes `particles`, the caller's `state_json` and the solver's geometry history (when it has
/// one) to `path` atomically (module docs).
pub fn write_checkpoint(
    path: &Path,
    particles: &Particles,
    state_json: &str,
    geometry: Option<GeometryStateRef<'_>>,
) -> Result<(), CheckpointError> {
    let shown = path.display().to_string();
    let n = particles.len();
    if let Some((name, len)) = particles.field_lengths().into_iter().find(|(_, l)| *l != n) {
        return Err(CheckpointError::Write {
            path: shown,
            reason: format!("particle field {name} has {len} entries, position has {n}"),
        });
    }
    let state: VarLenUnicode = state_json.parse().map_err(|e| CheckpointError::Write {
        path: shown.clone(),
        reason: format!("state JSON is not storable as an HDF5 string: {e}"),
    })?;
    write_atomic_with(path, |tmp| -> Result<(), hdf5::Error> {
        let f = File::create(tmp)?;
        let fmt: VarLenUnicode = CHECKPOINT_FORMAT.parse().map_err(|e| hdf5::Error::from(format!("{e}").as_str()))?;
        f.new_attr::<VarLenUnicode>().create("format")?.write_scalar(&fmt)?;
        f.new_attr::<i64>().create("version")?.write_scalar(&CHECKPOINT_VERSION)?;
        let g = f.create_group("particles")?;
        for (name, column) in particles.columns() {
            write_column(&g, name, &column)?;
        }
        f.new_dataset::<VarLenUnicode>().create("state_json")?.write_scalar(&state)?;
        if let Some(gs) = geometry {
            let g = f.create_group("geometry")?;
            write_1d(&g, "ptr", gs.ptr)?;
            write_1d(&g, "index", gs.index)?;
            write_vec3(&g, "gamma_on", gs.gamma_on)?;
            write_vec3(&g, "rel_ref", gs.rel_ref)?;
            write_vec3(&g, "boundary_vector", gs.boundary_vector)?;
            write_1d(&g, "boundary_area", gs.boundary_area)?;
            write_1d(&g, "arcs", gs.arcs)?;
            write_vec3(&g, "ale_ref", gs.ale_ref)?;
            if !gs.held_gradient.is_empty() {
                write_rows(&g, "held_velocity_gradient", 9, gs.held_gradient.iter().flat_map(|m| m.iter().copied()))?;
                write_rows(
                    &g,
                    "held_moment_inverse",
                    9,
                    gs.held_moment_inverse.iter().flat_map(|m| m.iter().copied()),
                )?;
                let sg = gs.held_stress_gradient.iter().flat_map(|g| g.iter().flat_map(|v| [v.x, v.y, v.z]));
                write_rows(&g, "held_stress_gradient", 21, sg)?;
            }
        }
        f.close()
    })
    .map_err(|e| CheckpointError::Write { path: shown, reason: e.reason })
}

/// Reads a checkpoint written by [`write_checkpoint`]: the particles and the state JSON.
pub fn read_checkpoint(path: &Path) -> Result<(Particles, String), CheckpointError> {
    let shown = path.display().to_string();
    let f = File::open(path).map_err(|e| CheckpointError::Open { path: shown.clone(), reason: e.to_string() })?;
    let fmt = f.attr("format").and_then(|a| a.read_scalar::<VarLenUnicode>()).map_err(|e| CheckpointError::Format {
        path: shown.clone(),
        reason: format!("no readable `format` attribute ({e})"),
    })?;
    if fmt.as_str() != CHECKPOINT_FORMAT {
        return Err(CheckpointError::Format {
            path: shown,
            reason: format!("format attribute is {:?}, expected {CHECKPOINT_FORMAT:?}", fmt.as_str()),
        });
    }
    let version = f.attr("version").and_then(|a| a.read_scalar::<i64>()).map_err(|_| CheckpointError::Version {
        path: shown.clone(),
        found: "missing".into(),
        expected: CHECKPOINT_VERSION,
    })?;
    if version != CHECKPOINT_VERSION {
        return Err(CheckpointError::Version { path: shown, found: version.to_string(), expected: CHECKPOINT_VERSION });
    }
    let r = Reader { path: &shown, group: "particles" };
    let g = f.group("particles").map_err(|e| CheckpointError::Dataset {
        path: shown.clone(),
        name: "particles".into(),
        reason: format!("missing group ({e})"),
    })?;
    // The number of particles is the number of position rows; every field must have as many.
    let (n, _) = r.flat_rows(&g, "position", None, 3)?;
    let ps = Particles::from_columns(
        |name, kind| match kind {
            ColumnKind::U64 => r.column::<u64>(&g, name, n).map(Column::U64),
            ColumnKind::U8 => r.column::<u8>(&g, name, n).map(Column::U8),
            ColumnKind::F64(1) => r.column::<f64>(&g, name, n).map(|data| Column::F64 { width: 1, data }),
            ColumnKind::F64(width) => {
                r.flat_rows(&g, name, Some(n), width).map(|(_, data)| Column::F64 { width, data })
            }
        },
        |name| CheckpointError::Dataset {
            path: shown.clone(),
            name: format!("particles/{name}"),
            reason: "stored with a type other than the field's".into(),
        },
    )?;
    let state = f.dataset("state_json").and_then(|d| d.read_scalar::<VarLenUnicode>()).map_err(|e| {
        CheckpointError::Dataset { path: shown.clone(), name: "state_json".into(), reason: e.to_string() }
    })?;
    Ok((ps, state.as_str().to_string()))
}

/// Reads the geometry history of a checkpoint written by [`write_checkpoint`]: `None` when the
/// file has none (an exact-geometry run, or an older build's checkpoint). The lengths are
/// checked against each other here and against the world by the solver.
pub fn read_checkpoint_geometry(path: &Path) -> Result<Option<GeometryState>, CheckpointError> {
    let shown = path.display().to_string();
    let f = File::open(path).map_err(|e| CheckpointError::Open { path: shown.clone(), reason: e.to_string() })?;
    let Ok(g) = f.group("geometry") else { return Ok(None) };
    let r = Reader { path: &shown, group: "geometry" };
    let ptr: Vec<u32> = r.any_column(&g, "ptr")?;
    let n = ptr.len().saturating_sub(1);
    let m = ptr.last().copied().unwrap_or(0) as usize;
    let vec3 = |name: &str, rows: usize| -> Result<Vec<Vec3>, CheckpointError> {
        let (_, flat) = r.flat_rows(&g, name, Some(rows), 3)?;
        Ok(flat.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect())
    };
    let ale_rows = {
        let ds = r.open(&g, "ale_ref")?;
        ds.shape().first().copied().unwrap_or(0)
    };
    if ale_rows != 0 && ale_rows != n {
        return Err(r.shape_err("ale_ref", vec![ale_rows, 3], vec![n, 3]));
    }
    // The multi-rate rows (absent in single-rate checkpoints and older builds' files).
    let held = |name: &str, width: usize| -> Result<Vec<f64>, CheckpointError> {
        if g.dataset(name).is_err() {
            return Ok(Vec::new());
        }
        Ok(r.flat_rows(&g, name, Some(n), width)?.1)
    };
    let mat3 = |flat: Vec<f64>| flat.chunks_exact(9).map(crate::math::Mat3::from_column_slice).collect::<Vec<_>>();
    let held_gradient = mat3(held("held_velocity_gradient", 9)?);
    let held_moment_inverse = mat3(held("held_moment_inverse", 9)?);
    let held_stress_gradient = held("held_stress_gradient", 21)?
        .chunks_exact(21)
        .map(|c| std::array::from_fn(|q| Vec3::new(c[3 * q], c[3 * q + 1], c[3 * q + 2])))
        .collect();
    Ok(Some(GeometryState {
        held_gradient,
        held_moment_inverse,
        held_stress_gradient,
        index: r.column(&g, "index", m)?,
        gamma_on: vec3("gamma_on", m)?,
        rel_ref: vec3("rel_ref", m)?,
        boundary_vector: vec3("boundary_vector", n)?,
        boundary_area: r.column(&g, "boundary_area", n)?,
        arcs: r.column(&g, "arcs", n)?,
        ale_ref: vec3("ale_ref", ale_rows)?,
        ptr,
    }))
}

/// `rows × width` doubles from a row-major iterator.
fn write_rows(g: &Group, name: &str, width: usize, data: impl Iterator<Item = f64>) -> Result<(), hdf5::Error> {
    let flat: Vec<f64> = data.collect();
    g.new_dataset::<f64>().shape((flat.len() / width, width)).create(name)?.write_raw(&flat)
}

/// `n × 3` doubles, one row per vector.
fn write_vec3(g: &Group, name: &str, data: &[Vec3]) -> Result<(), hdf5::Error> {
    let flat: Vec<f64> = data.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    g.new_dataset::<f64>().shape((data.len(), 3)).create(name)?.write_raw(&flat)
}

fn write_1d<T: H5Type>(g: &Group, name: &str, data: &[T]) -> Result<(), hdf5::Error> {
    g.new_dataset::<T>().shape(data.len()).create(name)?.write_raw(data)
}

/// One field's dataset: `n` rows of its type, or `n × width` doubles.
fn write_column(g: &Group, name: &str, column: &Column) -> Result<(), hdf5::Error> {
    match column {
        Column::U64(v) => write_1d(g, name, v),
        Column::U8(v) => write_1d(g, name, v),
        Column::F64 { width: 1, data } => write_1d(g, name, data),
        Column::F64 { width, data } => {
            g.new_dataset::<f64>().shape((data.len() / width, *width)).create(name)?.write_raw(&data[..])
        }
    }
}

struct Reader<'a> {
    path: &'a str,
    /// The group the datasets are read from (for the messages).
    group: &'a str,
}

impl Reader<'_> {
    fn open(&self, g: &Group, name: &str) -> Result<hdf5::Dataset, CheckpointError> {
        g.dataset(name).map_err(|e| CheckpointError::Dataset {
            path: self.path.to_string(),
            name: format!("{}/{name}", self.group),
            reason: format!("missing ({e})"),
        })
    }

    fn shape_err(&self, name: &str, found: Vec<usize>, expected: Vec<usize>) -> CheckpointError {
        CheckpointError::Shape { path: self.path.to_string(), name: format!("{}/{name}", self.group), found, expected }
    }

    fn read_err(&self, name: &str, e: hdf5::Error) -> CheckpointError {
        CheckpointError::Dataset {
            path: self.path.to_string(),
            name: format!("{}/{name}", self.group),
            reason: e.to_string(),
        }
    }

    fn column<T: H5Type>(&self, g: &Group, name: &str, n: usize) -> Result<Vec<T>, CheckpointError> {
        let ds = self.open(g, name)?;
        let shape = ds.shape();
        if shape != [n] {
            return Err(self.shape_err(name, shape, vec![n]));
        }
        let v: Vec<T> = ds.read_raw().map_err(|e| self.read_err(name, e))?;
        if v.len() != n {
            return Err(self.shape_err(name, vec![v.len()], vec![n]));
        }
        Ok(v)
    }

    /// A one-dimensional dataset of any length.
    fn any_column<T: H5Type>(&self, g: &Group, name: &str) -> Result<Vec<T>, CheckpointError> {
        let ds = self.open(g, name)?;
        let shape = ds.shape();
        if shape.len() != 1 {
            return Err(self.shape_err(name, shape.clone(), vec![shape.first().copied().unwrap_or(0)]));
        }
        ds.read_raw().map_err(|e| self.read_err(name, e))
    }

    /// A dataset of `rows × width` doubles (`rows` from the file when `n` is `None`): the row
    /// count and the values, row-major.
    fn flat_rows(
        &self,
        g: &Group,
        name: &str,
        n: Option<usize>,
        width: usize,
    ) -> Result<(usize, Vec<f64>), CheckpointError> {
        let ds = self.open(g, name)?;
        let shape = ds.shape();
        let rows = n.unwrap_or_else(|| shape.first().copied().unwrap_or(0));
        if shape != [rows, width] {
            return Err(self.shape_err(name, shape, vec![rows, width]));
        }
        let flat: Vec<f64> = ds.read_raw().map_err(|e| self.read_err(name, e))?;
        if flat.len() != rows * width {
            return Err(self.shape_err(name, vec![flat.len()], vec![rows * width]));
        }
        Ok((rows, flat))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::math::{SymTensor3, Vec3};
    use crate::particles::PlasticState;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("fvpm-ckpt-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// Random state with awkward bit patterns (subnormals, −0, NaN payload, huge ids).
    fn random_particles(n: usize, seed: u64) -> Particles {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut p = Particles::default();
        for i in 0..n {
            let x = Vec3::new(rng.random(), rng.random::<f64>() * 1e-300, -rng.random::<f64>());
            p.push(u64::MAX - i as u64, (i % 4) as u8, x, 1e-5, 1.3e-5);
            p.velocity[i] = Vec3::new(rng.random(), -0.0, 5e-324);
            p.volume[i] = rng.random();
            p.mass[i] = rng.random();
            p.void_volume[i] = -rng.random::<f64>() * 1e-20;
            p.density[i] = 4430.0 * (1.0 + rng.random::<f64>());
            p.pressure[i] = f64::from_bits(0x7ff8_0000_dead_beef); // NaN with a payload
            p.stress_dev[i] = SymTensor3(std::array::from_fn(|_| rng.random::<f64>() * 1e9));
            p.plastic[i] = PlasticState {
                eqps: rng.random(),
                eqps_rate: rng.random::<f64>() * 1e5,
                damage: rng.random(),
                plastic_work: rng.random::<f64>() * 1e9,
                peak_von_mises: rng.random::<f64>() * 2e9,
            };
            p.fixed[i] = rng.random();
            p.damping[i] = rng.random();
        }
        p
    }

    fn bits(p: &Particles) -> Vec<u64> {
        let mut b: Vec<u64> = p.id.clone();
        b.extend(p.level.iter().map(|v| u64::from(*v)));
        for v in p.position.iter().chain(&p.velocity) {
            b.extend(v.iter().map(|c| c.to_bits()));
        }
        for f in
            [&p.spacing, &p.support_radius, &p.volume, &p.mass, &p.void_volume, &p.density, &p.pressure, &p.damping]
        {
            b.extend(f.iter().map(|c| c.to_bits()));
        }
        for s in &p.stress_dev {
            b.extend(s.0.iter().map(|c| c.to_bits()));
        }
        for h in &p.plastic {
            b.extend([h.eqps, h.eqps_rate, h.damage, h.plastic_work, h.peak_von_mises].map(f64::to_bits));
        }
        b.extend(p.fixed.iter().map(|f| u64::from(*f)));
        b
    }

    #[test]
    fn round_trip_is_bitwise_identical() {
        let d = scratch("roundtrip");
        let path = d.join("checkpoint.h5");
        let p = random_particles(257, 42);
        let state = r#"{"impact": 17, "time_s": 1.25e-6, "rng": [1, 2, 3], "name": "Ti-6Al-4V µ"}"#;
        write_checkpoint(&path, &p, state, None).unwrap();
        let (q, s) = read_checkpoint(&path).unwrap();
        assert_eq!(s, state);
        assert_eq!(q.len(), 257);
        assert_eq!(bits(&q), bits(&p));
        // Overwrite with a smaller state: still only the final file in the folder.
        write_checkpoint(&path, &random_particles(3, 1), "{}", None).unwrap();
        let (q, _) = read_checkpoint(&path).unwrap();
        assert_eq!(q.len(), 3);
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn the_geometry_history_round_trips_bitwise_and_is_absent_when_not_written() {
        let d = scratch("geometry");
        let path = d.join("checkpoint.h5");
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut v =
            |k: usize| -> Vec<Vec3> { (0..k).map(|_| Vec3::new(rng.random(), rng.random(), rng.random())).collect() };
        let st = GeometryState {
            ptr: vec![0, 2, 3, 5],
            index: vec![1, 2, 0, 0, 1],
            gamma_on: v(5),
            rel_ref: v(5),
            boundary_vector: v(3),
            boundary_area: vec![0.0, 1.5e-11, f64::MIN_POSITIVE],
            arcs: vec![7, 0, 12],
            ale_ref: Vec::new(),
            ..Default::default()
        };
        write_checkpoint(&path, &random_particles(3, 2), "{}", Some(st.as_ref())).unwrap();
        let back = read_checkpoint_geometry(&path).unwrap().expect("a geometry group");
        assert_eq!(back, st);
        let bits =
            |v: &[Vec3]| v.iter().flat_map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()]).collect::<Vec<_>>();
        assert_eq!(bits(&back.gamma_on), bits(&st.gamma_on));
        write_checkpoint(&path, &random_particles(3, 2), "{}", None).unwrap();
        assert_eq!(read_checkpoint_geometry(&path).unwrap(), None);
    }

    #[test]
    fn empty_particle_set_round_trips() {
        let d = scratch("empty");
        let path = d.join("checkpoint.h5");
        write_checkpoint(&path, &Particles::default(), "{}", None).unwrap();
        let (q, s) = read_checkpoint(&path).unwrap();
        assert!(q.is_empty());
        assert_eq!(s, "{}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn truncated_file_is_an_open_error() {
        let d = scratch("trunc");
        let path = d.join("checkpoint.h5");
        write_checkpoint(&path, &random_particles(500, 3), "{}", None).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        for keep in [bytes.len() / 2, 100, 0] {
            std::fs::write(&path, &bytes[..keep]).unwrap();
            let e = read_checkpoint(&path).expect_err("truncated must fail");
            assert!(e.to_string().starts_with(&format!("{}: ", path.display())), "{e}");
            assert!(matches!(e, CheckpointError::Open { .. } | CheckpointError::Dataset { .. }), "{keep}: {e}");
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn random_bytes_are_an_open_error() {
        let d = scratch("random");
        let path = d.join("checkpoint.h5");
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let junk: Vec<u8> = (0..4096).map(|_| rng.random()).collect();
        std::fs::write(&path, junk).unwrap();
        let e = read_checkpoint(&path).expect_err("must fail");
        assert!(matches!(e, CheckpointError::Open { .. }), "{e}");
        let e = read_checkpoint(&d.join("nope.h5")).expect_err("must fail");
        assert!(e.to_string().contains("nope.h5"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn hdf5_without_the_format_attribute_is_rejected() {
        let d = scratch("noattr");
        let path = d.join("checkpoint.h5");
        {
            let f = File::create(&path).unwrap();
            f.new_dataset::<f64>().shape(3).create("x").unwrap();
        }
        let e = read_checkpoint(&path).expect_err("must fail");
        assert!(matches!(e, CheckpointError::Format { .. }), "{e}");
        // Right format, wrong version.
        {
            let f = File::open_rw(&path).unwrap();
            let fmt: VarLenUnicode = CHECKPOINT_FORMAT.parse().unwrap();
            f.new_attr::<VarLenUnicode>().create("format").unwrap().write_scalar(&fmt).unwrap();
            f.new_attr::<i64>().create("version").unwrap().write_scalar(&1i64).unwrap();
        }
        let e = read_checkpoint(&path).expect_err("must fail");
        assert!(matches!(e, CheckpointError::Version { .. }), "{e}");
        assert!(e.to_string().contains("version 1"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn missing_dataset_and_inconsistent_lengths_are_rejected() {
        let d = scratch("shape");
        let path = d.join("checkpoint.h5");
        write_checkpoint(&path, &random_particles(10, 5), "{}", None).unwrap();
        {
            let f = File::open_rw(&path).unwrap();
            let g = f.group("particles").unwrap();
            g.unlink("mass").unwrap();
        }
        let e = read_checkpoint(&path).expect_err("must fail");
        assert!(matches!(&e, CheckpointError::Dataset { name, .. } if name == "particles/mass"), "{e}");
        {
            let f = File::open_rw(&path).unwrap();
            let g = f.group("particles").unwrap();
            write_1d(&g, "mass", &[1.0f64; 9]).unwrap();
        }
        let e = read_checkpoint(&path).expect_err("must fail");
        assert!(matches!(&e, CheckpointError::Shape { name, .. } if name == "particles/mass"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn inconsistent_particles_are_not_written_and_old_file_survives() {
        let d = scratch("badwrite");
        let path = d.join("checkpoint.h5");
        write_checkpoint(&path, &random_particles(4, 5), "{\"a\":1}", None).unwrap();
        let mut p = random_particles(4, 6);
        p.damping.pop();
        let e = write_checkpoint(&path, &p, "{}", None).expect_err("must fail");
        assert!(e.to_string().contains("damping"), "{e}");
        let (_, s) = read_checkpoint(&path).unwrap();
        assert_eq!(s, "{\"a\":1}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn the_layout_table_names_every_particle_field() {
        let docs: String = include_str!("checkpoint.rs").lines().take_while(|l| l.starts_with("//!")).collect();
        for name in Particles::FIELD_NAMES {
            let listed = docs.contains(&format!("`{name}`")) || docs.contains(&format!("`particles/{name}`"));
            assert!(listed, "the checkpoint layout docs do not list the field {name}");
        }
    }
}
