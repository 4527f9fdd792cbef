//! The result-file schema `spp-result/2`, in one place: group and dataset
//! names, the unit of every dataset, the root attribute names, and how each
//! history column is derived from an [`IncrementRecord`]. The writer, the
//! reader and `docs/results.md` follow this file; change the schema here
//! and bump [`SCHEMA`] when a change breaks readers.
//!
//! Units: length mm, force N, stress MPa (= N/mm^2), time s, area mm^2.
//! Axes: x lateral, y shear (sliding direction), z normal (vertical).
//! Signs: `reaction` is the force the driver applies to the top body through
//! the driven (top) face, [x, y, z]; `shear_force` = reaction y (> 0 while
//! the driver pushes the top pillar against the bottom one), `normal_force`
//! = -reaction z (> 0 compressive, < 0 tensile), `lateral_force` =
//! reaction x, exactly as `IncrementRecord`'s accessors define them;
//! `CN` and `CS` are magnitudes (>= 0) of the resultant contact force on the
//! lower pillar.

use spp_solver::spp::record::IncrementRecord;

/// Value of the root attribute [`attr::SCHEMA`].
pub const SCHEMA: &str = "spp-result/2";
/// Earlier schemas whose `/history` reads as this one's: `spp-result/1`
/// differs in the displacement frames only (`/mesh/displacement`, F x N x
/// 3, and the last frame alone in the static VTKHDF 1.0 group).
pub const HISTORY_COMPATIBLE: [&str; 1] = ["spp-result/1"];

/// Root attribute names.
pub mod attr {
    /// The schema id, [`super::SCHEMA`].
    pub const SCHEMA: &str = "schema";
    /// `CARGO_PKG_VERSION` of the `spp` crate that wrote the file.
    pub const SOLVER_VERSION: &str = "solver_version";
    /// `git rev-parse --short HEAD` at build time, or `unknown`.
    pub const GIT_COMMIT: &str = "git_commit";
    /// Creation time, RFC 3339 UTC (`2024-05-01T12:00:00Z`).
    pub const CREATED: &str = "created";
    /// The run parameters, a JSON document as given by the caller.
    pub const PARAMS: &str = "params";
    /// JSON object quantity -> unit, [`super::UNITS_JSON`].
    pub const UNITS: &str = "units";
    /// On every dataset of `/history`, `/patch` and `/mesh`: its unit
    /// (`"1"` for dimensionless, `"-"` for counts, codes and indices).
    pub const DATASET_UNITS: &str = "units";
    /// On `/patch/state`: the meaning of its codes.
    pub const STATE_CODES: &str = "codes";
    /// On `/mesh`: where the reference mesh is, `/VTKHDF`.
    pub const REFERENCE_MESH: &str = "reference_mesh";
    /// On `/mesh/displacement_increment`: the stride the frames were
    /// taken with.
    pub const DISPLACEMENT_STRIDE: &str = "stride";
}

/// The root `units` attribute: quantity -> unit.
pub const UNITS_JSON: &str =
    r#"{"length":"mm","force":"N","stress":"MPa","time":"s","area":"mm^2"}"#;

/// Value of [`attr::STATE_CODES`] on `/patch/state` (`PointState` as u8).
pub const STATE_CODES: &str = "0 open, 1 stick, 2 slip";

/// Group of the per-increment history: one row per converged increment.
pub const HISTORY: &str = "history";
/// Group of the contact-point records, rows of all increments concatenated.
pub const PATCH: &str = "patch";
/// Group of the displacement frames (the reference mesh is in [`VTKHDF`]).
pub const MESH: &str = "mesh";
/// Root group of the reference mesh and its displacement frames, a VTKHDF
/// 2.0 UnstructuredGrid with transient point data, which ParaView and VTK
/// open directly (it must sit at the file root).
pub const VTKHDF: &str = "VTKHDF";

/// A dataset: its name in its group and the value of its `units` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DatasetSpec {
    pub name: &'static str,
    pub units: &'static str,
}

const fn spec(name: &'static str, units: &'static str) -> DatasetSpec {
    DatasetSpec { name, units }
}

/// One f64 column of `/history`.
pub struct Column {
    pub name: &'static str,
    pub units: &'static str,
    pub meaning: &'static str,
    pub value: fn(&IncrementRecord) -> f64,
}

impl Column {
    pub const fn spec(&self) -> DatasetSpec {
        spec(self.name, self.units)
    }
}

/// The f64 columns of `/history`, each a 1-D dataset of n_increments.
#[rustfmt::skip] // one column a line: the table reads like docs/results.md
pub const HISTORY_F64: [Column; 19] = [
    Column { name: "time", units: "s", meaning: "time = u / driving speed", value: |r| r.time },
    Column { name: "u", units: "mm", meaning: "driver displacement of the top face in y", value: |r| r.u },
    Column { name: "u_contact", units: "mm", meaning: "u from first contact; NaN before contact", value: |r| r.u_contact },
    Column { name: "shear_force", units: "N", meaning: "reaction y on the driven face", value: |r| r.shear_force() },
    Column { name: "normal_force", units: "N", meaning: "-reaction z on the driven face; > 0 compressive", value: |r| r.normal_force() },
    Column { name: "lateral_force", units: "N", meaning: "reaction x on the driven face", value: |r| r.lateral_force() },
    Column { name: "CN", units: "N", meaning: "magnitude of the resultant normal contact force on the lower pillar", value: |r| r.contact_normal_force },
    Column { name: "CS", units: "N", meaning: "magnitude of the resultant tangential contact force on the lower pillar", value: |r| r.contact_shear_force },
    Column { name: "CS_CN", units: "1", meaning: "CS / CN; NaN without contact force", value: |r| r.cs_over_cn() },
    Column { name: "contact_area", units: "mm^2", meaning: "contact area", value: |r| r.contact_area },
    Column { name: "stick_fraction", units: "1", meaning: "fraction of contact points that stick", value: |r| r.stick_fraction },
    Column { name: "kinetic_energy", units: "N mm", meaning: "kinetic energy at the increment end; ~0 when quasi-static", value: |r| r.kinetic_energy },
    Column { name: "damping_energy", units: "N mm", meaning: "work of the bodies against the snap damping since the start", value: |r| r.damping_energy },
    Column { name: "driver_work", units: "N mm", meaning: "work of the driver on the top face since the start", value: |r| r.driver_work },
    Column { name: "strain_energy", units: "N mm", meaning: "elastic energy stored in both bodies", value: |r| r.strain_energy },
    Column { name: "contact_energy", units: "N mm", meaning: "energy stored in the contact interfaces", value: |r| r.contact_energy },
    Column { name: "friction_energy", units: "N mm", meaning: "energy dissipated by friction since the start", value: |r| r.friction_energy },
    Column { name: "integrator_energy", units: "N mm", meaning: "energy dissipated by the time integrator since the start", value: |r| r.integrator_energy },
    Column { name: "max_penetration", units: "mm", meaning: "largest penetration left by the contact penalty", value: |r| r.max_penetration },
];

/// Columns added to `/history` after the first files: a reader accepts
/// files without them.
pub const ADDED_HISTORY_F64: [&str; 6] = [
    "damping_energy",
    "driver_work",
    "strain_energy",
    "contact_energy",
    "friction_energy",
    "integrator_energy",
];

/// `/history/n_contact` (u32, n_increments): points in stick or slip.
pub const N_CONTACT: DatasetSpec = spec("n_contact", "-");
/// `/history/newton_iterations` (u32, n_increments).
pub const NEWTON_ITERATIONS: DatasetSpec = spec("newton_iterations", "-");
/// `/history/reaction` (f64, n_increments x 3): [x, y, z] force the driver
/// applies to the top body through the driven face, N.
pub const REACTION: DatasetSpec = spec("reaction", "N");

/// Datasets of `/patch`. The contact points of increment i are rows
/// `offsets[i]..offsets[i + 1]` of every other dataset of the group.
pub mod patch {
    use super::{spec, DatasetSpec};

    /// u64, n_increments + 1, `offsets[0] = 0`, non-decreasing.
    pub const OFFSETS: DatasetSpec = spec("offsets", "-");
    /// u8, k: the pillar whose surface the point is on, 0 lower, 1 upper.
    pub const PILLAR: DatasetSpec = spec("pillar", "-");
    /// u32, k: the slave-facet node nearest to the point.
    pub const NODE: DatasetSpec = spec("node", "-");
    /// f64, k x 3, mm: current position.
    pub const POSITION: DatasetSpec = spec("position", "mm");
    /// f64, k, mm^2: the area the point stands for (its force is weight x
    /// traction).
    pub const WEIGHT: DatasetSpec = spec("weight", "mm^2");
    /// f64, k, MPa: compressive contact pressure (>= 0).
    pub const PRESSURE: DatasetSpec = spec("pressure", "MPa");
    /// f64, k, MPa: net normal traction, the pressure less the adhesive
    /// traction (negative where adhesion pulls).
    pub const NORMAL_TRACTION: DatasetSpec = spec("normal_traction", "MPa");
    /// f64, k x 3: outward unit normal of the opposite surface.
    pub const NORMAL: DatasetSpec = spec("normal", "1");
    /// f64, k x 3, MPa: traction vector on the point's pillar.
    pub const TRACTION: DatasetSpec = spec("traction", "MPa");
    /// f64, k x 3, mm: slip increment, the opposite surface relative to the
    /// point's pillar.
    pub const SLIP: DatasetSpec = spec("slip", "mm");
    /// u8, k: [`super::STATE_CODES`].
    pub const STATE: DatasetSpec = spec("state", "-");
}

/// Datasets of `/mesh`.
pub mod mesh {
    use super::{spec, DatasetSpec};

    /// u64, n_frames: the increment (row of `/history`) of each frame of
    /// `/VTKHDF/PointData/displacement`.
    pub const DISPLACEMENT_INCREMENT: DatasetSpec = spec("displacement_increment", "-");
}

/// Names inside `/VTKHDF`.
pub mod vtkhdf {
    use super::{spec, DatasetSpec};

    /// NumberOf* datasets carry no `units` attribute.
    pub const VERSION: &str = "Version";
    pub const TYPE: &str = "Type";
    pub const UNSTRUCTURED_GRID: &str = "UnstructuredGrid";
    pub const NUMBER_OF_POINTS: &str = "NumberOfPoints";
    pub const NUMBER_OF_CELLS: &str = "NumberOfCells";
    pub const NUMBER_OF_CONNECTIVITY_IDS: &str = "NumberOfConnectivityIds";
    pub const POINTS: DatasetSpec = spec("Points", "mm");
    pub const CONNECTIVITY: DatasetSpec = spec("Connectivity", "-");
    pub const OFFSETS: DatasetSpec = spec("Offsets", "-");
    pub const TYPES: DatasetSpec = spec("Types", "-");
    pub const CELL_DATA: &str = "CellData";
    pub const POINT_DATA: &str = "PointData";
    /// `CellData/body` (u8): 0 bottom body, 1 top body.
    pub const BODY: DatasetSpec = spec("body", "-");
    /// `PointData/displacement` (f64, (n_frames n) x 3, mm): the frames one
    /// after the other, frame f in rows f n .. (f + 1) n.
    pub const DISPLACEMENT: DatasetSpec = spec("displacement", "mm");
    /// VTK_HEXAHEDRON.
    pub const HEXAHEDRON: u8 = 12;

    /// The transient part (VTKHDF 2.0), present once a frame is stored:
    /// one entry per frame in each dataset, attribute `NSteps`.
    pub const STEPS: &str = "Steps";
    pub const N_STEPS: &str = "NSteps";
    /// f64: the time of each frame (s, as `/history/time`).
    pub const STEP_VALUES: DatasetSpec = spec("Values", "s");
    /// i64: every frame shows the one partition of the static mesh
    /// (offsets 0, one part) and its row offset in `PointData/displacement`.
    pub const NUMBER_OF_PARTS: DatasetSpec = spec("NumberOfParts", "-");
    pub const STATIC_OFFSETS: [DatasetSpec; 4] = [
        spec("PartOffsets", "-"),
        spec("PointOffsets", "-"),
        spec("CellOffsets", "-"),
        spec("ConnectivityIdOffsets", "-"),
    ];
    pub const POINT_DATA_OFFSETS: &str = "PointDataOffsets";
    pub const CELL_DATA_OFFSETS: &str = "CellDataOffsets";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_schema_names_are_unique_and_units_json_parses() {
        let mut names: Vec<&str> = HISTORY_F64.iter().map(|c| c.name).collect();
        names.extend([N_CONTACT, NEWTON_ITERATIONS, REACTION].map(|d| d.name));
        let n = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), n);
        let units: serde_json::Value = serde_json::from_str(UNITS_JSON).unwrap();
        assert_eq!(units["stress"], "MPa");
    }
}
