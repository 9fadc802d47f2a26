//! `fields.vtkhdf`: particle fields over time in VTK's HDF5 format (VTKHDF 2.2), `PolyData`
//! with one vertex cell per particle and a transient `Steps` group. `pyvista.read()`, VTK ≥ 9.3
//! (`vtkHDFReader`) and ParaView ≥ 5.12 open it directly; older ParaView (5.9–5.11) opens the
//! `fields.xdmf` sidecar written beside it after every step ([`super::xdmf`]).
//!
//! # Layout (VTKHDF specification, PolyData + transient data)
//!
//! ```text
//! /VTKHDF                      attrs Version = [2, 2] (i64), Type = "PolyData" (fixed ASCII)
//!   NumberOfPoints   (S)       points of each step (one part per step)
//!   Points           (P, 3)    all steps' positions, concatenated
//!   Vertices/NumberOfCells (S), NumberOfConnectivityIds (S)   = points of the step
//!   Vertices/Offsets (P + S)   0..=n for each step (n + 1 entries per part)
//!   Vertices/Connectivity (P)  0..n for each step (local point ids)
//!   Lines|Polygons|Strips/     the same four datasets with zero cells: counts 0, Offsets [0]
//!   PointData/<name> (P[, k])  per-point arrays (below), concatenated like Points
//!   Steps                      attr NSteps (i64)
//!     Values (S)               time of each step (s)
//!     PartOffsets (S)          = step index; NumberOfParts (S) = 1
//!     PointOffsets (S)         first row of the step in Points
//!     CellOffsets (S, 4), ConnectivityIdOffsets (S, 4)   per topology Vertices, Lines,
//!                              Polygons, Strips: cells / connectivity ids before the step
//!     PointDataOffsets/<name> (S)   first row of the step in PointData/<name>
//! ```
//!
//! `S` is the number of steps and `P` the total number of points over all steps; the point
//! count may change (shrink, as particles are removed) from step to step. Every dataset is
//! chunked and unlimited along its first axis and grows by one step per [`VtkHdfWriter::write_step`].
//! VTK adds the part index to `CellOffsets` when it reads `Offsets`, which is why `Offsets`
//! has `n + 1` entries per step while `CellOffsets` counts cells only.
//!
//! # Point arrays
//!
//! | name | comps | unit | from |
//! |---|---|---|---|
//! | `velocity` | 3 | m/s | `velocity` |
//! | `pressure` | 1 | Pa | `pressure` |
//! | `von_mises_stress` | 1 | Pa | `stress_dev.von_mises()` |
//! | `deviatoric_stress` | 6 | Pa | `stress_dev`, VTK symmetric order xx, yy, zz, xy, yz, xz |
//! | `equivalent_plastic_strain` | 1 | – | `plastic.eqps` |
//! | `equivalent_plastic_strain_rate` | 1 | 1/s | `plastic.eqps_rate` |
//! | `damage` | 1 | – | `plastic.damage` |
//! | `plastic_work_density` | 1 | J/m³ | `plastic.plastic_work` |
//! | `peak_von_mises_stress` | 1 | Pa | `plastic.peak_von_mises` |
//! | `refinement_level` | 1 (i32) | – | `level` |
//! | `particle_id` | 1 (i64) | – | `id` |
//! | `density` | 1 | kg/m³ | `density` |
//! | `volume` | 1 | m³ | `volume` |
//! | `mass` | 1 | kg | `mass` |
//! | `support_radius` | 1 | m | `support_radius` |
//! | `spacing` | 1 | m | `spacing` (level spacing Δx) |
//! | `fixed` | 1 (u8) | – | `fixed` |
//!
//! # Kill safety (what a killed run can lose)
//!
//! The writer keeps no HDF5 handle between steps: each `write_step` opens the file, appends,
//! and closes it, so between steps the file is complete and consistent on disk (and not locked:
//! post-processing can read it while the run goes on — `fvpm` turns HDF5's own flock() locking
//! off, `HDF5_USE_FILE_LOCKING=FALSE` in `main`, since a reader or a child process holding the
//! file open made the next append fail with "unable to lock file"). Within a step the order is: bulk data
//! (points, point arrays, cells), then the per-step counts, then the `Steps` offsets, and the
//! `NSteps` attribute last; `NSteps` is the commit mark. A run killed
//!
//! * between steps loses nothing;
//! * inside `write_step` loses that step: readers go by `NSteps`, and
//!   [`VtkHdfWriter::open_append`] (used on `--resume`) cuts every dataset back to the
//!   `NSteps` committed steps before appending.
//!
//! Residual risk: HDF5 1.10 has no metadata journaling, so a kill at the wrong instant inside
//! `write_step` can in principle leave the file's metadata unreadable; `open_append` then
//! returns an error naming the file, and the caller must start a new file. The cost of the
//! design is one open/close per output step (milliseconds), negligible at output intervals.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::IoError;
use crate::particles::Particles;
use hdf5::types::FixedAscii;
use hdf5::{Dataset, File, Group, H5Type};
use std::path::{Path, PathBuf};

/// VTKHDF version written to `/VTKHDF@Version`.
pub const VTKHDF_VERSION: [i64; 2] = [2, 2];
/// The four PolyData cell topologies, in the order of `CellOffsets` columns.
pub const TOPOLOGIES: [&str; 4] = ["Vertices", "Lines", "Polygons", "Strips"];
/// Chunk length (rows) of the per-point datasets.
const POINT_CHUNK: usize = 4096;
/// Chunk length (rows) of the per-step datasets.
const STEP_CHUNK: usize = 64;

/// Storage kind of one point array.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArrayKind {
    /// One `f64` per point.
    Scalar,
    /// Three `f64` per point.
    Vector3,
    /// Six `f64` per point (symmetric tensor, VTK order xx, yy, zz, xy, yz, xz).
    SymTensor,
    /// One `i64` per point.
    Int64,
    /// One `i32` per point.
    Int32,
    /// One `u8` per point.
    UInt8,
}

/// Names and kinds of the point arrays written for every step (see the module table).
pub const POINT_ARRAYS: [(&str, ArrayKind); 17] = [
    ("velocity", ArrayKind::Vector3),
    ("pressure", ArrayKind::Scalar),
    ("von_mises_stress", ArrayKind::Scalar),
    ("deviatoric_stress", ArrayKind::SymTensor),
    ("equivalent_plastic_strain", ArrayKind::Scalar),
    ("equivalent_plastic_strain_rate", ArrayKind::Scalar),
    ("damage", ArrayKind::Scalar),
    ("plastic_work_density", ArrayKind::Scalar),
    ("peak_von_mises_stress", ArrayKind::Scalar),
    ("refinement_level", ArrayKind::Int32),
    ("particle_id", ArrayKind::Int64),
    ("density", ArrayKind::Scalar),
    ("volume", ArrayKind::Scalar),
    ("mass", ArrayKind::Scalar),
    ("support_radius", ArrayKind::Scalar),
    ("spacing", ArrayKind::Scalar),
    ("fixed", ArrayKind::UInt8),
];

/// Appends steps to a `fields.vtkhdf` file (see the module docs for layout and kill safety).
#[derive(Debug)]
pub struct VtkHdfWriter {
    path: PathBuf,
    n_steps: usize,
    /// Total points over the committed steps (rows of `Points`).
    n_points: u64,
}

fn h5err<'a>(path: &'a Path, what: &str) -> impl Fn(hdf5::Error) -> IoError + 'a {
    let what = what.to_string();
    move |e| IoError::new(path, format!("{what}: {e}"))
}

impl VtkHdfWriter {
    /// Creates (or truncates) `path` with the empty VTKHDF PolyData structure and zero steps.
    pub fn create(path: &Path) -> Result<Self, IoError> {
        let e = |w: &'static str| h5err(path, w);
        let file = File::create(path).map_err(e("cannot create HDF5 file"))?;
        let root = file.create_group("VTKHDF").map_err(e("create /VTKHDF"))?;
        root.new_attr_builder()
            .with_data(&VTKHDF_VERSION[..])
            .create("Version")
            .map_err(e("write Version attribute"))?;
        let ty = FixedAscii::<8>::from_ascii(b"PolyData").map_err(|x| IoError::new(path, x))?;
        root.new_attr::<FixedAscii<8>>()
            .create("Type")
            .and_then(|a| a.write_scalar(&ty))
            .map_err(e("write Type attribute"))?;
        new_1d::<i64>(&root, "NumberOfPoints", STEP_CHUNK, path)?;
        new_2d::<f64>(&root, "Points", 3, POINT_CHUNK, path)?;
        for topo in TOPOLOGIES {
            let g = root.create_group(topo).map_err(e("create topology group"))?;
            let chunk = if topo == "Vertices" { POINT_CHUNK } else { STEP_CHUNK };
            new_1d::<i64>(&g, "NumberOfCells", STEP_CHUNK, path)?;
            new_1d::<i64>(&g, "NumberOfConnectivityIds", STEP_CHUNK, path)?;
            new_1d::<i64>(&g, "Offsets", chunk, path)?;
            new_1d::<i64>(&g, "Connectivity", chunk, path)?;
        }
        let pd = root.create_group("PointData").map_err(e("create PointData"))?;
        for (name, kind) in POINT_ARRAYS {
            match kind {
                ArrayKind::Scalar => new_1d::<f64>(&pd, name, POINT_CHUNK, path)?,
                ArrayKind::Vector3 => new_2d::<f64>(&pd, name, 3, POINT_CHUNK, path)?,
                ArrayKind::SymTensor => new_2d::<f64>(&pd, name, 6, POINT_CHUNK, path)?,
                ArrayKind::Int64 => new_1d::<i64>(&pd, name, POINT_CHUNK, path)?,
                ArrayKind::Int32 => new_1d::<i32>(&pd, name, POINT_CHUNK, path)?,
                ArrayKind::UInt8 => new_1d::<u8>(&pd, name, POINT_CHUNK, path)?,
            };
        }
        let steps = root.create_group("Steps").map_err(e("create Steps"))?;
        steps.new_attr::<i64>().create("NSteps").and_then(|a| a.write_scalar(&0i64)).map_err(e("write NSteps"))?;
        new_1d::<f64>(&steps, "Values", STEP_CHUNK, path)?;
        for n in ["PartOffsets", "NumberOfParts", "PointOffsets"] {
            new_1d::<i64>(&steps, n, STEP_CHUNK, path)?;
        }
        for n in ["CellOffsets", "ConnectivityIdOffsets"] {
            new_2d::<i64>(&steps, n, 4, STEP_CHUNK, path)?;
        }
        let pdo = steps.create_group("PointDataOffsets").map_err(e("create PointDataOffsets"))?;
        for (name, _) in POINT_ARRAYS {
            new_1d::<i64>(&pdo, name, STEP_CHUNK, path)?;
        }
        file.close().map_err(e("close"))?;
        super::xdmf::write_sidecar(path, &[])?;
        Ok(VtkHdfWriter { path: path.to_path_buf(), n_steps: 0, n_points: 0 })
    }

    /// Opens an existing file to append steps (for `--resume`). Every dataset is cut back to the
    /// `NSteps` committed steps, which discards a step torn by a kill (module docs).
    pub fn open_append(path: &Path) -> Result<Self, IoError> {
        let file = File::open_rw(path).map_err(h5err(path, "cannot open HDF5 file for append"))?;
        let root = group(&file, "VTKHDF", path)?;
        check_layout(&root, path)?;
        let steps = group(&root, "Steps", path)?;
        let n_steps = read_nsteps(&steps, path)?;
        let n_points = truncate_to_steps(&root, n_steps, path)?;
        file.close().map_err(h5err(path, "close"))?;
        Ok(VtkHdfWriter { path: path.to_path_buf(), n_steps, n_points })
    }

    /// Drops the committed steps whose time is later than `time` (s) — e.g. the steps written
    /// after the checkpoint a run resumes from — and returns how many steps remain.
    pub fn truncate_after_time(&mut self, time: f64) -> Result<usize, IoError> {
        let path = self.path.clone();
        let file = File::open_rw(&path).map_err(h5err(&path, "cannot open HDF5 file"))?;
        let root = group(&file, "VTKHDF", &path)?;
        let steps = group(&root, "Steps", &path)?;
        let values: Vec<f64> =
            dataset(&steps, "Values", &path)?.read_raw().map_err(h5err(&path, "read Steps/Values"))?;
        let keep = values.iter().take(self.n_steps).take_while(|t| **t <= time).count();
        self.n_points = truncate_to_steps(&root, keep, &path)?;
        steps.attr("NSteps").and_then(|a| a.write_scalar(&(keep as i64))).map_err(h5err(&path, "write NSteps"))?;
        let rows = step_rows(&root, keep, &path)?;
        file.close().map_err(h5err(&path, "close"))?;
        super::xdmf::write_sidecar(&path, &rows)?;
        self.n_steps = keep;
        Ok(keep)
    }

    /// Path of the file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of committed steps.
    pub fn n_steps(&self) -> usize {
        self.n_steps
    }

    /// Appends one step at `time` (s) with the current particles, then closes the file
    /// (the step is committed when this returns `Ok`).
    pub fn write_step(&mut self, time: f64, particles: &Particles) -> Result<(), IoError> {
        let path = self.path.clone();
        let p = path.as_path();
        let e = |w: &'static str| h5err(p, w);
        let n = particles.len();
        check_lengths(particles, p)?;
        let file = File::open_rw(p).map_err(e("cannot open HDF5 file for append"))?;
        let root = group(&file, "VTKHDF", p)?;
        let step = self.n_steps;
        let n_i64 = n as i64;
        let p0 = self.n_points as i64; // points, vertex cells and vertex connectivity ids before

        // 1. Bulk data: points, point arrays, cells.
        let pts: Vec<[f64; 3]> = particles.position.iter().map(|x| [x[0], x[1], x[2]]).collect();
        append_2d(&dataset(&root, "Points", p)?, &pts, p)?;
        let pd = group(&root, "PointData", p)?;
        for (name, _) in POINT_ARRAYS {
            let ds = dataset(&pd, name, p)?;
            match name {
                "velocity" => {
                    let v: Vec<[f64; 3]> = particles.velocity.iter().map(|u| [u[0], u[1], u[2]]).collect();
                    append_2d(&ds, &v, p)?
                }
                "deviatoric_stress" => {
                    let v: Vec<[f64; 6]> = particles.stress_dev.iter().map(|s| s.0).collect();
                    append_2d(&ds, &v, p)?
                }
                "refinement_level" => {
                    let v: Vec<i32> = particles.level.iter().map(|l| i32::from(*l)).collect();
                    append_1d(&ds, &v, p)?
                }
                "particle_id" => {
                    let v: Vec<i64> = particles.id.iter().map(|i| *i as i64).collect();
                    append_1d(&ds, &v, p)?
                }
                "fixed" => {
                    let v: Vec<u8> = particles.fixed.iter().map(|f| u8::from(*f)).collect();
                    append_1d(&ds, &v, p)?
                }
                _ => {
                    // A field in POINT_ARRAYS without a writer is an error, not zero rows.
                    let v = scalar_field(particles, name)
                        .ok_or_else(|| IoError::new(p, format!("no writer for point array {name}")))?;
                    append_1d(&ds, &v, p)?
                }
            }
        }
        let verts = group(&root, "Vertices", p)?;
        let conn: Vec<i64> = (0..n_i64).collect();
        append_1d(&dataset(&verts, "Connectivity", p)?, &conn, p)?;
        let offs: Vec<i64> = (0..=n_i64).collect();
        append_1d(&dataset(&verts, "Offsets", p)?, &offs, p)?;
        for topo in &TOPOLOGIES[1..] {
            append_1d(&dataset(&group(&root, topo, p)?, "Offsets", p)?, &[0i64], p)?;
        }

        // 2. Per-step counts.
        append_1d(&dataset(&root, "NumberOfPoints", p)?, &[n_i64], p)?;
        for topo in TOPOLOGIES {
            let g = group(&root, topo, p)?;
            let count = if topo == "Vertices" { n_i64 } else { 0 };
            append_1d(&dataset(&g, "NumberOfCells", p)?, &[count], p)?;
            append_1d(&dataset(&g, "NumberOfConnectivityIds", p)?, &[count], p)?;
        }

        // 3. Step offsets.
        let steps = group(&root, "Steps", p)?;
        append_1d(&dataset(&steps, "Values", p)?, &[time], p)?;
        append_1d(&dataset(&steps, "PartOffsets", p)?, &[step as i64], p)?;
        append_1d(&dataset(&steps, "NumberOfParts", p)?, &[1i64], p)?;
        append_1d(&dataset(&steps, "PointOffsets", p)?, &[p0], p)?;
        append_2d(&dataset(&steps, "CellOffsets", p)?, &[[p0, 0, 0, 0]], p)?;
        append_2d(&dataset(&steps, "ConnectivityIdOffsets", p)?, &[[p0, 0, 0, 0]], p)?;
        let pdo = group(&steps, "PointDataOffsets", p)?;
        for (name, _) in POINT_ARRAYS {
            append_1d(&dataset(&pdo, name, p)?, &[p0], p)?;
        }

        // 4. Commit mark, then close (flushes everything to the OS).
        steps.attr("NSteps").and_then(|a| a.write_scalar(&((step + 1) as i64))).map_err(e("write NSteps"))?;
        let rows = step_rows(&root, step + 1, p)?;
        file.close().map_err(e("close"))?;
        // The XDMF sidecar for older readers (`io::xdmf`), after the commit.
        super::xdmf::write_sidecar(p, &rows)?;
        self.n_steps += 1;
        self.n_points += n as u64;
        Ok(())
    }
}

/// Time, point count and first row of the first `n_steps` steps (for the XDMF sidecar).
fn step_rows(root: &Group, n_steps: usize, path: &Path) -> Result<Vec<super::xdmf::StepRows>, IoError> {
    let steps = group(root, "Steps", path)?;
    let times: Vec<f64> = dataset(&steps, "Values", path)?.read_raw().map_err(h5err(path, "read Steps/Values"))?;
    let offs: Vec<i64> =
        dataset(&steps, "PointOffsets", path)?.read_raw().map_err(h5err(path, "read Steps/PointOffsets"))?;
    let counts: Vec<i64> =
        dataset(root, "NumberOfPoints", path)?.read_raw().map_err(h5err(path, "read NumberOfPoints"))?;
    Ok((0..n_steps.min(times.len()).min(offs.len()).min(counts.len()))
        .map(|k| super::xdmf::StepRows { time: times[k], n: counts[k] as u64, offset: offs[k] as u64 })
        .collect())
}

/// The scalar point array `name` of [`POINT_ARRAYS`] (`None` for a name without a writer).
fn scalar_field(ps: &Particles, name: &str) -> Option<Vec<f64>> {
    Some(match name {
        "pressure" => ps.pressure.clone(),
        "von_mises_stress" => ps.stress_dev.iter().map(|s| s.von_mises()).collect(),
        "equivalent_plastic_strain" => ps.plastic.iter().map(|h| h.eqps).collect(),
        "equivalent_plastic_strain_rate" => ps.plastic.iter().map(|h| h.eqps_rate).collect(),
        "damage" => ps.plastic.iter().map(|h| h.damage).collect(),
        "plastic_work_density" => ps.plastic.iter().map(|h| h.plastic_work).collect(),
        "peak_von_mises_stress" => ps.plastic.iter().map(|h| h.peak_von_mises).collect(),
        "density" => ps.density.clone(),
        "volume" => ps.volume.clone(),
        "mass" => ps.mass.clone(),
        "support_radius" => ps.support_radius.clone(),
        "spacing" => ps.spacing.clone(),
        _ => return None,
    })
}

fn check_lengths(ps: &Particles, path: &Path) -> Result<(), IoError> {
    let n = ps.len();
    let lens = [
        ("id", ps.id.len()),
        ("level", ps.level.len()),
        ("velocity", ps.velocity.len()),
        ("support_radius", ps.support_radius.len()),
        ("spacing", ps.spacing.len()),
        ("volume", ps.volume.len()),
        ("mass", ps.mass.len()),
        ("density", ps.density.len()),
        ("pressure", ps.pressure.len()),
        ("stress_dev", ps.stress_dev.len()),
        ("plastic", ps.plastic.len()),
        ("fixed", ps.fixed.len()),
    ];
    for (name, len) in lens {
        if len != n {
            return Err(IoError::new(path, format!("particle field {name} has {len} entries, position has {n}")));
        }
    }
    Ok(())
}

fn new_1d<T: H5Type>(g: &Group, name: &str, chunk: usize, path: &Path) -> Result<Dataset, IoError> {
    g.new_dataset::<T>()
        .chunk(chunk)
        .shape(0..)
        .create(name)
        .map_err(|e| IoError::new(path, format!("create dataset {name}: {e}")))
}

fn new_2d<T: H5Type>(g: &Group, name: &str, cols: usize, chunk: usize, path: &Path) -> Result<Dataset, IoError> {
    g.new_dataset::<T>()
        .chunk((chunk, cols))
        .shape((0.., cols))
        .create(name)
        .map_err(|e| IoError::new(path, format!("create dataset {name}: {e}")))
}

fn group(g: &Group, name: &str, path: &Path) -> Result<Group, IoError> {
    g.group(name).map_err(|e| IoError::new(path, format!("missing group {name}: {e}")))
}

fn dataset(g: &Group, name: &str, path: &Path) -> Result<Dataset, IoError> {
    g.dataset(name).map_err(|e| IoError::new(path, format!("missing dataset {}/{name}: {e}", g.name())))
}

fn append_1d<T: H5Type>(ds: &Dataset, data: &[T], path: &Path) -> Result<(), IoError> {
    let cur = ds.shape().first().copied().unwrap_or(0);
    let end = cur + data.len();
    ds.resize(end)
        .and_then(|_| ds.write_slice(data, cur..end))
        .map_err(|e| IoError::new(path, format!("append to {}: {e}", ds.name())))
}

fn append_2d<T: H5Type, const N: usize>(ds: &Dataset, data: &[[T; N]], path: &Path) -> Result<(), IoError> {
    let cur = ds.shape().first().copied().unwrap_or(0);
    let end = cur + data.len();
    ds.resize((end, N))
        .and_then(|_| ds.write_slice::<&[[T; N]], T, _, _>(data, (cur..end, ..)))
        .map_err(|e| IoError::new(path, format!("append to {}: {e}", ds.name())))
}

fn read_nsteps(steps: &Group, path: &Path) -> Result<usize, IoError> {
    let n: i64 = steps.attr("NSteps").and_then(|a| a.read_scalar()).map_err(h5err(path, "read Steps@NSteps"))?;
    usize::try_from(n).map_err(|_| IoError::new(path, format!("negative NSteps {n}")))
}

fn check_layout(root: &Group, path: &Path) -> Result<(), IoError> {
    let ty: FixedAscii<8> = root
        .attr("Type")
        .and_then(|a| a.read_scalar())
        .map_err(h5err(path, "not a VTKHDF PolyData file (Type attribute)"))?;
    if ty.as_str() != "PolyData" {
        return Err(IoError::new(path, format!("VTKHDF Type is {:?}, expected PolyData", ty.as_str())));
    }
    for (name, _) in POINT_ARRAYS {
        dataset(&group(root, "PointData", path)?, name, path)?;
    }
    Ok(())
}

/// Cuts every dataset back to the first `keep` steps; returns their total number of points.
/// Fails if a dataset is shorter than those steps need (a file that is not ours or is damaged).
fn truncate_to_steps(root: &Group, keep: usize, path: &Path) -> Result<u64, IoError> {
    let counts: Vec<i64> =
        dataset(root, "NumberOfPoints", path)?.read_raw().map_err(h5err(path, "read NumberOfPoints"))?;
    if counts.len() < keep {
        return Err(IoError::new(path, format!("NSteps is {keep} but NumberOfPoints has {} entries", counts.len())));
    }
    let pts: i64 = counts[..keep].iter().sum();
    let pts = usize::try_from(pts).map_err(|_| IoError::new(path, "negative point count"))?;
    let cut = |ds: Dataset, rows: usize| -> Result<(), IoError> {
        let mut shape = ds.shape();
        let have = shape.first().copied().unwrap_or(0);
        if have < rows {
            return Err(IoError::new(path, format!("dataset {} has {have} rows, {keep} steps need {rows}", ds.name())));
        }
        if have > rows {
            shape[0] = rows;
            ds.resize(shape).map_err(|e| IoError::new(path, format!("truncate {}: {e}", ds.name())))?;
        }
        Ok(())
    };
    cut(dataset(root, "NumberOfPoints", path)?, keep)?;
    cut(dataset(root, "Points", path)?, pts)?;
    for topo in TOPOLOGIES {
        let g = group(root, topo, path)?;
        let (cells, offsets) = if topo == "Vertices" { (pts, pts + keep) } else { (0, keep) };
        cut(dataset(&g, "NumberOfCells", path)?, keep)?;
        cut(dataset(&g, "NumberOfConnectivityIds", path)?, keep)?;
        cut(dataset(&g, "Offsets", path)?, offsets)?;
        cut(dataset(&g, "Connectivity", path)?, cells)?;
    }
    let pd = group(root, "PointData", path)?;
    let steps = group(root, "Steps", path)?;
    let pdo = group(&steps, "PointDataOffsets", path)?;
    for (name, _) in POINT_ARRAYS {
        cut(dataset(&pd, name, path)?, pts)?;
        cut(dataset(&pdo, name, path)?, keep)?;
    }
    for n in ["Values", "PartOffsets", "NumberOfParts", "PointOffsets", "CellOffsets", "ConnectivityIdOffsets"] {
        cut(dataset(&steps, n, path)?, keep)?;
    }
    Ok(pts as u64)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::math::{SymTensor3, Vec3};

    #[test]
    fn every_scalar_point_array_has_a_writer() {
        let p = Particles::default();
        for (name, kind) in POINT_ARRAYS {
            if kind == ArrayKind::Scalar {
                assert!(scalar_field(&p, name).is_some(), "{name} has no writer: it would be written as no rows");
            }
        }
    }

    pub(crate) fn block(n: usize, id0: u64) -> Particles {
        let mut p = Particles::default();
        for i in 0..n {
            let x = Vec3::new(i as f64 * 1e-5, (i % 3) as f64 * 1e-5, -((i / 3) as f64) * 1e-5);
            p.push(id0 + i as u64, (i % 2) as u8, x, 1e-5, 1.5e-5);
            p.velocity[i] = Vec3::new(i as f64, -1.0, 0.5);
            p.stress_dev[i] = SymTensor3([i as f64 * 1e6, 0.0, -(i as f64) * 1e6, 1e5, 0.0, 0.0]);
            p.plastic[i].damage = i as f64 / n as f64;
            p.plastic[i].eqps = 0.01 * i as f64;
            p.pressure[i] = 1e8 + i as f64;
            p.fixed[i] = i == 0;
        }
        p
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fvpm-vtkhdf-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn read_i64(g: &Group, name: &str) -> Vec<i64> {
        g.dataset(name).unwrap().read_raw().unwrap()
    }

    #[test]
    fn three_shrinking_steps_have_consistent_shapes_and_offsets() {
        let d = scratch("three");
        let path = d.join("fields.vtkhdf");
        let mut w = VtkHdfWriter::create(&path).unwrap();
        let counts = [10usize, 7, 4];
        for (k, n) in counts.iter().enumerate() {
            w.write_step(k as f64 * 1e-6, &block(*n, 100 * k as u64)).unwrap();
        }
        assert_eq!(w.n_steps(), 3);
        let f = File::open(&path).unwrap();
        let root = f.group("VTKHDF").unwrap();
        let version: Vec<i64> = root.attr("Version").unwrap().read_raw().unwrap();
        assert_eq!(version, vec![2, 2]);
        let ty: FixedAscii<8> = root.attr("Type").unwrap().read_scalar().unwrap();
        assert_eq!(ty.as_str(), "PolyData");
        let total: usize = counts.iter().sum();
        assert_eq!(read_i64(&root, "NumberOfPoints"), vec![10, 7, 4]);
        assert_eq!(root.dataset("Points").unwrap().shape(), vec![total, 3]);
        let verts = root.group("Vertices").unwrap();
        assert_eq!(read_i64(&verts, "NumberOfCells"), vec![10, 7, 4]);
        assert_eq!(read_i64(&verts, "NumberOfConnectivityIds"), vec![10, 7, 4]);
        let offs = read_i64(&verts, "Offsets");
        assert_eq!(offs.len(), total + 3);
        let expected_offs: Vec<i64> = counts.iter().flat_map(|n| 0..=(*n as i64)).collect();
        assert_eq!(offs, expected_offs);
        let conn = read_i64(&verts, "Connectivity");
        let expected_conn: Vec<i64> = counts.iter().flat_map(|n| 0..(*n as i64)).collect();
        assert_eq!(conn, expected_conn);
        for topo in &TOPOLOGIES[1..] {
            let g = root.group(topo).unwrap();
            assert_eq!(read_i64(&g, "NumberOfCells"), vec![0, 0, 0], "{topo}");
            assert_eq!(read_i64(&g, "Offsets"), vec![0, 0, 0], "{topo}");
            assert!(read_i64(&g, "Connectivity").is_empty(), "{topo}");
        }
        let steps = root.group("Steps").unwrap();
        let nsteps: i64 = steps.attr("NSteps").unwrap().read_scalar().unwrap();
        assert_eq!(nsteps, 3);
        let values: Vec<f64> = steps.dataset("Values").unwrap().read_raw().unwrap();
        assert_eq!(values, vec![0.0, 1e-6, 2e-6]);
        assert_eq!(read_i64(&steps, "PartOffsets"), vec![0, 1, 2]);
        assert_eq!(read_i64(&steps, "NumberOfParts"), vec![1, 1, 1]);
        assert_eq!(read_i64(&steps, "PointOffsets"), vec![0, 10, 17]);
        assert_eq!(steps.dataset("CellOffsets").unwrap().shape(), vec![3, 4]);
        assert_eq!(read_i64(&steps, "CellOffsets"), vec![0, 0, 0, 0, 10, 0, 0, 0, 17, 0, 0, 0]);
        assert_eq!(read_i64(&steps, "ConnectivityIdOffsets"), read_i64(&steps, "CellOffsets"));
        let pdo = steps.group("PointDataOffsets").unwrap();
        let pd = root.group("PointData").unwrap();
        for (name, kind) in POINT_ARRAYS {
            assert_eq!(read_i64(&pdo, name), vec![0, 10, 17], "{name}");
            let shape = pd.dataset(name).unwrap().shape();
            let want = match kind {
                ArrayKind::Vector3 => vec![total, 3],
                ArrayKind::SymTensor => vec![total, 6],
                _ => vec![total],
            };
            assert_eq!(shape, want, "{name}");
        }
        // Values of the last step are where its offsets say.
        let ids: Vec<i64> = pd.dataset("particle_id").unwrap().read_raw().unwrap();
        assert_eq!(&ids[17..], &[200, 201, 202, 203]);
        let dmg: Vec<f64> = pd.dataset("damage").unwrap().read_raw().unwrap();
        assert_eq!(dmg[10 + 3], 3.0 / 7.0);
        let pts: Vec<f64> = root.dataset("Points").unwrap().read_raw().unwrap();
        assert_eq!(pts[3 * 17], 0.0);
        assert_eq!(pts[3 * 18], 1e-5);
        let vm: Vec<f64> = pd.dataset("von_mises_stress").unwrap().read_raw().unwrap();
        let expect = block(7, 0).stress_dev[2].von_mises();
        assert_eq!(vm[12], expect);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn open_append_continues_and_discards_a_torn_step() {
        let d = scratch("append");
        let path = d.join("fields.vtkhdf");
        let mut w = VtkHdfWriter::create(&path).unwrap();
        w.write_step(0.0, &block(5, 0)).unwrap();
        w.write_step(1.0, &block(4, 0)).unwrap();
        drop(w);
        // Simulate a kill inside write_step: bulk data of a third step appended, never committed.
        {
            let f = File::open_rw(&path).unwrap();
            let root = f.group("VTKHDF").unwrap();
            append_2d(&root.dataset("Points").unwrap(), &[[9.0, 9.0, 9.0]; 3], &path).unwrap();
            append_1d(&root.dataset("NumberOfPoints").unwrap(), &[3i64], &path).unwrap();
        }
        let mut w = VtkHdfWriter::open_append(&path).unwrap();
        assert_eq!(w.n_steps(), 2);
        w.write_step(2.0, &block(2, 50)).unwrap();
        {
            // Scoped: groups keep the file open, and HDF5 refuses a read-write open meanwhile.
            let f = File::open(&path).unwrap();
            let root = f.group("VTKHDF").unwrap();
            assert_eq!(read_i64(&root, "NumberOfPoints"), vec![5, 4, 2]);
            assert_eq!(root.dataset("Points").unwrap().shape(), vec![11, 3]);
            let steps = root.group("Steps").unwrap();
            assert_eq!(read_i64(&steps, "PointOffsets"), vec![0, 5, 9]);
            let pts: Vec<f64> = root.dataset("Points").unwrap().read_raw().unwrap();
            assert!(pts.iter().all(|v| *v != 9.0), "torn step's points must be gone");
        }
        assert_eq!(w.truncate_after_time(1.5).unwrap(), 2);
        let f = File::open(&path).unwrap();
        let root = f.group("VTKHDF").unwrap();
        assert_eq!(read_i64(&root, "NumberOfPoints"), vec![5, 4]);
        assert_eq!(root.group("Vertices").unwrap().dataset("Offsets").unwrap().shape(), vec![11]);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn open_append_of_a_non_vtkhdf_file_is_an_error_naming_it() {
        let d = scratch("bad");
        let path = d.join("fields.vtkhdf");
        std::fs::write(&path, b"not hdf5 at all").unwrap();
        let e = VtkHdfWriter::open_append(&path).expect_err("must fail");
        assert!(e.to_string().starts_with(&path.display().to_string()), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn inconsistent_particles_are_rejected_before_writing() {
        let d = scratch("inconsistent");
        let path = d.join("fields.vtkhdf");
        let mut w = VtkHdfWriter::create(&path).unwrap();
        let mut p = block(3, 0);
        p.pressure.pop();
        let e = w.write_step(0.0, &p).expect_err("must fail");
        assert!(e.to_string().contains("pressure"), "{e}");
        assert_eq!(w.n_steps(), 0);
        let _ = std::fs::remove_dir_all(&d);
    }
}
