//! `fields.xdmf`: an XDMF 2 sidecar of `fields.vtkhdf` for readers without VTKHDF PolyData
//! (ParaView 5.9–5.11, VisIt): one `Polyvertex` grid per step in a temporal collection, every
//! array a hyperslab of the same HDF5 datasets (nothing is copied).
//!
//! Step `k` with `n` points starting at row `o = Steps/PointOffsets[k]`:
//!
//! ```text
//! Geometry XYZ        Points[o .. o+n, 0..3]
//! Topology Polyvertex Vertices/Connectivity[o .. o+n]   (local ids 0..n)
//! Attribute <name>    PointData/<name>[o .. o+n(, comps)]   Scalar, Vector or Tensor6
//! Time                Steps/Values[k]
//! ```
//!
//! The writer ([`super::vtkhdf::VtkHdfWriter`]) rewrites the sidecar atomically after every
//! committed step and after a truncation, so it always lists exactly the committed steps.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::vtkhdf::{ArrayKind, POINT_ARRAYS};
use super::IoError;
use crate::io::atomic::write_atomic;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One committed step: time (s), point count and first row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRows {
    /// Time of the step (s).
    pub time: f64,
    /// Points of the step.
    pub n: u64,
    /// First row of the step in `Points` and the point arrays.
    pub offset: u64,
}

/// The sidecar's path for a `fields.vtkhdf` path (`fields.xdmf` beside it).
pub fn sidecar_path(vtkhdf: &Path) -> PathBuf {
    vtkhdf.with_extension("xdmf")
}

/// `(XDMF NumberType, Precision, components, AttributeType)` of a point array.
fn xdmf_type(kind: ArrayKind) -> (&'static str, u8, usize, &'static str) {
    match kind {
        ArrayKind::Scalar => ("Float", 8, 1, "Scalar"),
        ArrayKind::Vector3 => ("Float", 8, 3, "Vector"),
        ArrayKind::SymTensor => ("Float", 8, 6, "Tensor6"),
        ArrayKind::Int64 => ("Int", 8, 1, "Scalar"),
        ArrayKind::Int32 => ("Int", 4, 1, "Scalar"),
        ArrayKind::UInt8 => ("UChar", 1, 1, "Scalar"),
    }
}

/// A hyperslab of rows `offset .. offset + n` of the dataset `path` (total rows `total`,
/// `comps` columns; `comps = 1` is a 1-D dataset).
fn slab(out: &mut String, file: &str, path: &str, s: &StepRows, total: u64, comps: usize, ty: (&str, u8)) {
    let (dims, sel, full) = if comps == 1 {
        (format!("{}", s.n), format!("{} 1 {}", s.offset, s.n), format!("{total}"))
    } else {
        (format!("{} {comps}", s.n), format!("{} 0 1 1 {} {comps}", s.offset, s.n), format!("{total} {comps}"))
    };
    let sel_dims = if comps == 1 { "3 1" } else { "3 2" };
    let _ = write!(
        out,
        "<DataItem ItemType=\"HyperSlab\" Dimensions=\"{dims}\" Type=\"HyperSlab\">\
         <DataItem Dimensions=\"{sel_dims}\" Format=\"XML\">{sel}</DataItem>\
         <DataItem Dimensions=\"{full}\" NumberType=\"{}\" Precision=\"{}\" Format=\"HDF\">{file}:{path}</DataItem>\
         </DataItem>",
        ty.0, ty.1
    );
}

/// The sidecar's text for the steps `steps` of the VTKHDF file named `file` (relative to the
/// sidecar's folder).
pub fn sidecar_text(file: &str, steps: &[StepRows]) -> String {
    let total = steps.last().map_or(0, |s| s.offset + s.n);
    let mut out = String::from(
        "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"2.0\">\n<Domain>\n\
         <Grid Name=\"fvpm\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
    );
    for (k, s) in steps.iter().enumerate() {
        let _ = write!(out, "<Grid Name=\"step{k}\" GridType=\"Uniform\">\n<Time Value=\"{:e}\"/>\n", s.time);
        let _ =
            write!(out, "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" NodesPerElement=\"1\">", s.n);
        slab(&mut out, file, "/VTKHDF/Vertices/Connectivity", s, total, 1, ("Int", 8));
        out.push_str("</Topology>\n<Geometry GeometryType=\"XYZ\">");
        slab(&mut out, file, "/VTKHDF/Points", s, total, 3, ("Float", 8));
        out.push_str("</Geometry>\n");
        for (name, kind) in POINT_ARRAYS {
            let (nt, prec, comps, at) = xdmf_type(kind);
            let _ = write!(out, "<Attribute Name=\"{name}\" AttributeType=\"{at}\" Center=\"Node\">");
            slab(&mut out, file, &format!("/VTKHDF/PointData/{name}"), s, total, comps, (nt, prec));
            out.push_str("</Attribute>\n");
        }
        out.push_str("</Grid>\n");
    }
    out.push_str("</Grid>\n</Domain>\n</Xdmf>\n");
    out
}

/// Writes the sidecar of `vtkhdf` for its committed `steps`, atomically.
pub fn write_sidecar(vtkhdf: &Path, steps: &[StepRows]) -> Result<(), IoError> {
    let name = vtkhdf.file_name().map_or_else(|| "fields.vtkhdf".into(), |n| n.to_string_lossy().into_owned());
    write_atomic(&sidecar_path(vtkhdf), sidecar_text(&name, steps).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_step_selects_its_own_rows_of_the_shared_datasets() {
        let steps = [StepRows { time: 0.0, n: 4, offset: 0 }, StepRows { time: 1e-7, n: 3, offset: 4 }];
        let t = sidecar_text("fields.vtkhdf", &steps);
        assert_eq!(t.matches("<Grid Name=\"step").count(), 2);
        // Step 1: rows 4..7 of the 7-row Points (3 columns) and of a 1-D array.
        assert!(t.contains("<DataItem Dimensions=\"3 2\" Format=\"XML\">4 0 1 1 3 3</DataItem>"), "{t}");
        assert!(t.contains("<DataItem Dimensions=\"7 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">fields.vtkhdf:/VTKHDF/Points"));
        assert!(t.contains("<DataItem Dimensions=\"3 1\" Format=\"XML\">4 1 3</DataItem>"));
        assert!(t.contains("AttributeType=\"Tensor6\""));
        assert_eq!(t.matches("<Attribute ").count(), 2 * POINT_ARRAYS.len());
    }
}
