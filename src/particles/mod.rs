//! Per-particle state of the target, struct-of-arrays.
//!
//! Index `i` is valid only until the next compaction (`removal`); anything that outlives a
//! step keys by the stable [`ParticleId`].

pub mod lattice;
pub mod ordering;

use crate::math::{SymTensor3, Vec3};
use serde::{Deserialize, Serialize};

/// Stable particle tag, unchanged by removal and reordering.
pub type ParticleId = u64;

/// History variables shared by every strength and damage model (deal.II `PointHistory`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlasticState {
    /// Equivalent plastic strain ε̄ᵖ (–).
    pub eqps: f64,
    /// Equivalent plastic strain rate ε̄̇ᵖ of the last step (1/s).
    pub eqps_rate: f64,
    /// Damage D = Σ Δε̄ᵖ/ε_f (–); the particle is removed at D ≥ 1.
    pub damage: f64,
    /// Accumulated plastic work density wᵖ = Σ σ_y Δε̄ᵖ (J/m³).
    pub plastic_work: f64,
    /// Peak von Mises stress seen so far (Pa).
    pub peak_von_mises: f64,
}

/// One per-particle value as stored column-wise (the checkpoint's datasets): a column of
/// `u64`, of `u8`, or `width` columns of `f64`, bit for bit.
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    /// Unsigned 64-bit integers.
    U64(Vec<u64>),
    /// Bytes (levels, flags as 0/1).
    U8(Vec<u8>),
    /// `width` doubles per particle, row-major (`width = 1`: a plain column).
    F64 {
        /// Doubles per particle.
        width: usize,
        /// `n × width` values.
        data: Vec<f64>,
    },
}

/// The storage type of a [`Column`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnKind {
    /// [`Column::U64`].
    U64,
    /// [`Column::U8`].
    U8,
    /// [`Column::F64`] with this width.
    F64(usize),
}

/// A type a per-particle field may have: how its values become a [`Column`] and back.
pub trait FieldValue: Copy {
    /// How the column is stored.
    const KIND: ColumnKind;
    /// The values as a column.
    fn encode(values: &[Self]) -> Column;
    /// The values of a column of [`FieldValue::KIND`] (`None` for another kind).
    fn decode(column: Column) -> Option<Vec<Self>>;
}

impl FieldValue for u64 {
    const KIND: ColumnKind = ColumnKind::U64;
    fn encode(values: &[Self]) -> Column {
        Column::U64(values.to_vec())
    }
    fn decode(column: Column) -> Option<Vec<Self>> {
        match column {
            Column::U64(v) => Some(v),
            _ => None,
        }
    }
}

impl FieldValue for u8 {
    const KIND: ColumnKind = ColumnKind::U8;
    fn encode(values: &[Self]) -> Column {
        Column::U8(values.to_vec())
    }
    fn decode(column: Column) -> Option<Vec<Self>> {
        match column {
            Column::U8(v) => Some(v),
            _ => None,
        }
    }
}

/// Flags are stored as bytes 0/1; any non-zero byte reads as `true`.
impl FieldValue for bool {
    const KIND: ColumnKind = ColumnKind::U8;
    fn encode(values: &[Self]) -> Column {
        Column::U8(values.iter().map(|b| u8::from(*b)).collect())
    }
    fn decode(column: Column) -> Option<Vec<Self>> {
        u8::decode(column).map(|v| v.into_iter().map(|b| b != 0).collect())
    }
}

/// A value of `N` doubles, its components in a fixed order.
trait Doubles<const N: usize>: Copy {
    fn to_row(&self) -> [f64; N];
    fn from_row(row: [f64; N]) -> Self;
}

impl Doubles<1> for f64 {
    fn to_row(&self) -> [f64; 1] {
        [*self]
    }
    fn from_row(row: [f64; 1]) -> Self {
        row[0]
    }
}

/// x, y, z.
impl Doubles<3> for Vec3 {
    fn to_row(&self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
    fn from_row(row: [f64; 3]) -> Self {
        Vec3::new(row[0], row[1], row[2])
    }
}

/// xx, yy, zz, xy, yz, xz.
impl Doubles<6> for SymTensor3 {
    fn to_row(&self) -> [f64; 6] {
        self.0
    }
    fn from_row(row: [f64; 6]) -> Self {
        SymTensor3(row)
    }
}

/// eqps, eqps_rate, damage, plastic_work, peak_von_mises.
impl Doubles<5> for PlasticState {
    fn to_row(&self) -> [f64; 5] {
        [self.eqps, self.eqps_rate, self.damage, self.plastic_work, self.peak_von_mises]
    }
    fn from_row(h: [f64; 5]) -> Self {
        PlasticState { eqps: h[0], eqps_rate: h[1], damage: h[2], plastic_work: h[3], peak_von_mises: h[4] }
    }
}

/// [`FieldValue`] for types of `N` doubles, through [`Doubles`].
macro_rules! doubles_field {
    ($($t:ty => $n:literal),*) => {$(
        impl FieldValue for $t {
            const KIND: ColumnKind = ColumnKind::F64($n);
            fn encode(values: &[Self]) -> Column {
                Column::F64 { width: $n, data: values.iter().flat_map(|v| Doubles::<$n>::to_row(v)).collect() }
            }
            fn decode(column: Column) -> Option<Vec<Self>> {
                match column {
                    Column::F64 { width: $n, data } => Some(
                        data.chunks_exact($n)
                            .map(|c| {
                                let mut row = [0.0; $n];
                                row.copy_from_slice(c);
                                <$t as Doubles<$n>>::from_row(row)
                            })
                            .collect(),
                    ),
                    _ => None,
                }
            }
        }
    )*};
}
doubles_field!(f64 => 1, Vec3 => 3, SymTensor3 => 6, PlasticState => 5);

/// Keeps the entries with `keep[i]` of a per-particle array, in order (the compaction of every
/// [`Particles`] field, and of the solver's per-particle arrays on removal).
pub fn retain_field<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
    let mut k = 0;
    for i in 0..v.len() {
        if keep[i] {
            v[k] = v[i];
            k += 1;
        }
    }
    v.truncate(k);
}

/// `new[k] = old[order[k]]`.
fn permute_field<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
    let old = std::mem::take(v);
    v.extend(order.iter().map(|&i| old[i]));
}

/// Declares [`Particles`] from one row per field (`name: type = initial value`, under its doc)
/// and generates what must visit every field: appending a particle, compaction, reordering,
/// and the column view that the checkpoint writes and reads. Adding a per-particle field is
/// one row of the table below (its type must implement [`FieldValue`]).
macro_rules! particle_fields {
    ($(#[$smeta:meta])* pub struct Particles { $( $(#[$fmeta:meta])* $name:ident : $ty:ty = $init:expr ),* $(,)? }) => {
        $(#[$smeta])*
        pub struct Particles { $( $(#[$fmeta])* pub $name: Vec<$ty>, )* }

        impl Particles {
            /// The fields' names in declaration order (the checkpoint's dataset names).
            pub const FIELD_NAMES: &'static [&'static str] = &[$(stringify!($name)),*];

            /// Appends one particle with every field at its initial value.
            fn push_initial(&mut self) {
                $( self.$name.push($init); )*
            }

            /// Keeps only the particles with `keep[i]`, preserving order (stable compaction).
            pub fn retain(&mut self, keep: &[bool]) {
                $( retain_field(&mut self.$name, keep); )*
            }

            /// Reorders every field by `order` (`new[k] = old[order[k]]`); `order` must be a
            /// permutation of `0..len`.
            pub fn permute(&mut self, order: &[usize]) {
                $( permute_field(&mut self.$name, order); )*
            }

            /// Each field's name and number of entries (all equal in a consistent state).
            pub fn field_lengths(&self) -> Vec<(&'static str, usize)> {
                vec![$( (stringify!($name), self.$name.len()) ),*]
            }

            /// Every field as a named [`Column`], in declaration order.
            pub fn columns(&self) -> Vec<(&'static str, Column)> {
                vec![$( (stringify!($name), <$ty as FieldValue>::encode(&self.$name)) ),*]
            }

            /// Builds the particles from their columns: `get(name, kind)` returns the column of
            /// that name stored as `kind`, `mismatch(name)` the error for a column that does not
            /// decode as the field's type.
            pub fn from_columns<E>(
                mut get: impl FnMut(&'static str, ColumnKind) -> Result<Column, E>,
                mismatch: impl Fn(&'static str) -> E,
            ) -> Result<Self, E> {
                Ok(Particles {
                    $( $name: <$ty as FieldValue>::decode(get(stringify!($name), <$ty as FieldValue>::KIND)?)
                        .ok_or_else(|| mismatch(stringify!($name)))?, )*
                })
            }
        }
    };
}

particle_fields! {
    /// All per-particle state of the target, struct-of-arrays (one `Vec` per field).
    #[derive(Clone, Debug, Default, Serialize, Deserialize)]
    pub struct Particles {
        /// Stable tag.
        id: ParticleId = 0,
        /// Refinement level, 0 = finest.
        level: u8 = 0,
        /// Position x (m).
        position: Vec3 = Vec3::zeros(),
        /// Velocity u (m/s).
        velocity: Vec3 = Vec3::zeros(),
        /// Nominal spacing Δx of the particle's level (m).
        spacing: f64 = 0.0,
        /// Support radius h = κ Δx of the top-hat kernel (m).
        support_radius: f64 = 0.0,
        /// FVPM volume Vᵢ = ∫ψᵢ dx (m³).
        volume: f64 = 0.0,
        /// Mass mᵢ = ρ₀ Vᵢ(0) (kg), constant in the Lagrangian scheme.
        mass: f64 = 0.0,
        /// Void volume V̂ᵢ (m³): the part of the geometric volume Vᵢ that holds no material of
        /// particle i. When a neighbour is removed, Vᵢ jumps up by its share of the hole; when the
        /// exact geometry is re-evaluated, Vᵢ jumps by the amortisation drift. Both jumps are added
        /// here, so `ρᵢ = mᵢ/(Vᵢ − V̂ᵢ)` and the mass stay as they were (no pressure jump, no mass
        /// handed over). 0 for an intact target.
        #[serde(default)]
        void_volume: f64 = 0.0,
        /// Density ρᵢ = mᵢ / (Vᵢ − V̂ᵢ) (kg/m³).
        density: f64 = 0.0,
        /// Pressure p = a²(ρ − ρ₀) (Pa, positive in compression).
        pressure: f64 = 0.0,
        /// Deviatoric Cauchy stress s (Pa).
        stress_dev: SymTensor3 = SymTensor3::ZERO,
        /// Plastic history.
        plastic: PlasticState = PlasticState::default(),
        /// `true` for particles of the fixed bottom layer (prescribed zero velocity).
        fixed: bool = false,
        /// Damping coefficient of the absorbing outer layers (1/s), 0 in the interior.
        damping: f64 = 0.0,
    }
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// `true` when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Total mass Σ mᵢ (kg), summed in index order.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Material volume Vᵢ − V̂ᵢ of particle `i` (m³): the volume its mass fills.
    #[inline]
    pub fn material_volume(&self, i: usize) -> f64 {
        self.volume[i] - self.void_volume[i]
    }

    /// Total linear momentum Σ mᵢ uᵢ (kg m/s), summed in index order.
    pub fn total_momentum(&self) -> Vec3 {
        self.mass.iter().zip(&self.velocity).fold(Vec3::zeros(), |acc, (m, v)| acc + v * *m)
    }

    /// Appends one particle at rest with undeformed state.
    pub fn push(&mut self, id: ParticleId, level: u8, x: Vec3, spacing: f64, h: f64) {
        self.push_initial();
        let i = self.id.len() - 1;
        (self.id[i], self.level[i], self.position[i], self.spacing[i], self.support_radius[i]) =
            (id, level, x, spacing, h);
    }
}
