//! [`ResultWriter`]: streams one run into an HDF5 file of schema
//! `spp-result/2` (layout in [`super::schema`] and `docs/results.md`).
//!
//! Every increment appends one row to each `/history` dataset and its
//! contact points to `/patch` (increment i owns rows
//! `offsets[i]..offsets[i + 1]`); when due, one displacement frame goes to
//! `/VTKHDF/PointData/displacement` with its entry in `/VTKHDF/Steps` and
//! its increment in `/mesh/displacement_increment`. All growing datasets
//! are chunked along their first axis and compressed with shuffle +
//! deflate. `/VTKHDF` is a VTKHDF 2.0 UnstructuredGrid: the reference mesh,
//! static, with the frames as transient point data ([`super::steps`]).
//!
//! Displacement frames: the writer decides. The caller passes the nodal
//! displacement (3 n_nodes values, mm, node-major) whenever it has it,
//! ideally every increment; increment i (0-based) is stored when
//! `(i + 1) % stride == 0`, and the last increment that came with a
//! displacement is always stored, by `finish`. Stride 0 stores only that
//! last one. The writer keeps a copy of the latest displacement for this.
//!
//! Crash safety: everything goes to `<final>.partial`; `finish` closes it,
//! syncs it to disk and renames it to the final name, atomically replacing
//! any file there. Dropping an unfinished writer closes the `.partial` file
//! and leaves it for post-mortem; the final name is never touched.

use super::h5::{extend, growing, string_attr, write_vtkhdf};
use super::schema::{self, attr};
use super::steps::Steps;
use super::timestamp::rfc3339_utc;
use super::{Result, ResultError};
use hdf5::{Dataset, Group};
use ndarray::{Array1, ArrayView1, ArrayView2};
use spp_solver::mesh::Mesh;
use spp_solver::spp::record::{ContactPointRecord, IncrementRecord};
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

/// Rows per chunk of the `/history` datasets (a run has 10^2 - 10^4 rows).
const HISTORY_CHUNK: usize = 256;
/// Rows per chunk of the `/patch` datasets.
const PATCH_CHUNK: usize = 4096;

/// Writes one run; see the module docs. Use it from one thread: HDF5
/// serializes all calls anyway.
pub struct ResultWriter {
    final_path: PathBuf,
    partial_path: PathBuf,
    file: hdf5::File,
    ds: Datasets,
    n_nodes: usize,
    stride: usize,
    n_increments: usize,
    n_points: u64,
    /// The latest displacement passed to `append`, and whether it is
    /// already a stored frame.
    latest: Option<(Frame, bool)>,
}

/// A displacement and the increment it is of.
struct Frame {
    increment: usize,
    time: f64,
    u: Vec<f64>,
}

/// Open handles of the growing datasets; dropped before the file closes.
struct Datasets {
    history_f64: Vec<Dataset>,
    n_contact: Dataset,
    newton_iterations: Dataset,
    reaction: Dataset,
    patch: PatchDatasets,
    /// The frames, from the first one on.
    steps: Option<Steps>,
    displacement_increment: Dataset,
}

struct PatchDatasets {
    offsets: Dataset,
    pillar: Dataset,
    node: Dataset,
    position: Dataset,
    weight: Dataset,
    pressure: Dataset,
    normal_traction: Dataset,
    normal: Dataset,
    traction: Dataset,
    slip: Dataset,
    state: Dataset,
}

impl ResultWriter {
    /// Opens `<final_path>.partial` (truncating a stale one), writes the
    /// root attributes, the reference mesh, and empty growing datasets.
    /// `params_json` must be valid JSON; it is stored verbatim.
    pub fn create(
        final_path: &Path,
        params_json: &str,
        mesh: &Mesh,
        displacement_stride: usize,
    ) -> Result<Self> {
        let partial_path = partial_path(final_path);
        let err = |source| ResultError::Hdf5 {
            path: partial_path.clone(),
            source,
        };
        serde_json::from_str::<serde_json::Value>(params_json).map_err(|source| {
            ResultError::Params {
                path: partial_path.clone(),
                source,
            }
        })?;
        if mesh.element_body.len() != mesh.n_elements() {
            return Err(ResultError::MeshBody {
                path: partial_path.clone(),
                n_elements: mesh.n_elements(),
                n_body: mesh.element_body.len(),
            });
        }
        let file = hdf5::File::create(&partial_path).map_err(err)?;
        let build = || -> hdf5::Result<Self> {
            write_root_attributes(&file, params_json)?;
            write_vtkhdf(&file.create_group(schema::VTKHDF)?, mesh)?;
            let history = file.create_group(schema::HISTORY)?;
            let history_f64 = schema::HISTORY_F64
                .iter()
                .map(|c| growing::<f64>(&history, c.spec(), &[], HISTORY_CHUNK))
                .collect::<hdf5::Result<_>>()?;
            let n_contact = growing::<u32>(&history, schema::N_CONTACT, &[], HISTORY_CHUNK)?;
            let newton_iterations =
                growing::<u32>(&history, schema::NEWTON_ITERATIONS, &[], HISTORY_CHUNK)?;
            let reaction = growing::<f64>(&history, schema::REACTION, &[3], HISTORY_CHUNK)?;
            let patch = PatchDatasets::create(&file.create_group(schema::PATCH)?)?;
            let mesh_group = file.create_group(schema::MESH)?;
            string_attr(
                &mesh_group,
                attr::REFERENCE_MESH,
                &format!("/{}", schema::VTKHDF),
            )?;
            let displacement_increment = growing::<u64>(
                &mesh_group,
                schema::mesh::DISPLACEMENT_INCREMENT,
                &[],
                HISTORY_CHUNK,
            )?;
            displacement_increment
                .new_attr::<u64>()
                .create(attr::DISPLACEMENT_STRIDE)?
                .write_scalar(&(displacement_stride as u64))?;
            Ok(Self {
                final_path: final_path.to_path_buf(),
                partial_path: partial_path.clone(),
                file: file.clone(),
                ds: Datasets {
                    history_f64,
                    n_contact,
                    newton_iterations,
                    reaction,
                    patch,
                    steps: None,
                    displacement_increment,
                },
                n_nodes: mesh.n_nodes(),
                stride: displacement_stride,
                n_increments: 0,
                n_points: 0,
                latest: None,
            })
        };
        build().map_err(err)
    }

    /// The `.partial` file being written.
    pub fn partial_path(&self) -> &Path {
        &self.partial_path
    }

    /// Increments appended so far.
    pub fn n_increments(&self) -> usize {
        self.n_increments
    }

    /// Appends increment `self.n_increments()`: one history row, its patch,
    /// and its displacement frame if due (module docs). `displacement`, if
    /// given, must hold 3 values per node; a wrong length is refused before
    /// anything is written. After an HDF5 error the datasets may differ in
    /// length: drop the writer (the `.partial` file stays, never the final).
    pub fn append(&mut self, record: &IncrementRecord, displacement: Option<&[f64]>) -> Result<()> {
        let increment = self.n_increments;
        if let Some(u) = displacement {
            if u.len() != 3 * self.n_nodes {
                return Err(ResultError::DisplacementLength {
                    path: self.partial_path.clone(),
                    increment,
                    len: u.len(),
                    n_nodes: self.n_nodes,
                });
            }
        }
        self.append_h5(record, displacement)
            .map_err(|source| ResultError::Hdf5 {
                path: self.partial_path.clone(),
                source,
            })
    }

    fn append_h5(&mut self, r: &IncrementRecord, displacement: Option<&[f64]>) -> hdf5::Result<()> {
        let increment = self.n_increments;
        let ds = &self.ds;
        for (d, column) in ds.history_f64.iter().zip(&schema::HISTORY_F64) {
            extend(d, ArrayView1::from(&[(column.value)(r)]))?;
        }
        extend(&ds.n_contact, ArrayView1::from(&[r.n_contact]))?;
        extend(
            &ds.newton_iterations,
            ArrayView1::from(&[r.newton_iterations]),
        )?;
        extend(&ds.reaction, ArrayView2::from(&[r.reaction]))?;
        ds.patch.append(r)?;
        self.n_points += r.patch.len() as u64;
        extend(&ds.patch.offsets, ArrayView1::from(&[self.n_points]))?;
        self.n_increments += 1;
        if let Some(u) = displacement {
            // Stride 0: never due (n.is_multiple_of(0) is n == 0).
            let due = (increment + 1).is_multiple_of(self.stride);
            match &mut self.latest {
                Some((frame, written)) => {
                    frame.u.copy_from_slice(u);
                    (frame.increment, frame.time, *written) = (increment, r.time, due);
                }
                None => {
                    let frame = Frame {
                        increment,
                        time: r.time,
                        u: u.to_vec(),
                    };
                    self.latest = Some((frame, due));
                }
            }
            if due {
                self.write_latest()?;
            }
        }
        Ok(())
    }

    /// Stores the latest displacement as the next frame.
    fn write_latest(&mut self) -> hdf5::Result<()> {
        let Some((frame, _)) = &self.latest else {
            return Ok(());
        };
        let steps = match &mut self.ds.steps {
            Some(steps) => steps,
            None => {
                let vtk = self.file.group(schema::VTKHDF)?;
                self.ds.steps.insert(Steps::create(&vtk, self.n_nodes)?)
            }
        };
        steps.append(frame.time, &frame.u)?;
        extend(
            &self.ds.displacement_increment,
            ArrayView1::from(&[frame.increment as u64]),
        )
    }

    /// Writes the pending last frame, closes the file, syncs it, and renames
    /// it to the final path, which it returns.
    pub fn finish(mut self) -> Result<PathBuf> {
        let partial = self.partial_path.clone();
        let h5 = |source| ResultError::Hdf5 {
            path: partial.clone(),
            source,
        };
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| ResultError::Io { path, source }
        };
        if matches!(self.latest, Some((_, false))) {
            self.write_latest().map_err(h5)?;
        }
        self.file.flush().map_err(h5)?;
        let Self {
            final_path,
            partial_path,
            file,
            ds,
            ..
        } = self;
        // Close every object of the file first, or H5Fclose only defers.
        drop(ds);
        file.close().map_err(|source| ResultError::Hdf5 {
            path: partial_path.clone(),
            source,
        })?;
        std::fs::File::open(&partial_path)
            .and_then(|f| f.sync_all())
            .map_err(io(&partial_path))?;
        std::fs::rename(&partial_path, &final_path).map_err(io(&final_path))?;
        // Make the rename itself durable; a failure here loses nothing.
        if let Some(dir) = final_path.parent().filter(|d| !d.as_os_str().is_empty()) {
            let _ = std::fs::File::open(dir).and_then(|d| d.sync_all());
        }
        Ok(final_path)
    }
}

impl PatchDatasets {
    fn create(g: &Group) -> hdf5::Result<Self> {
        use schema::patch as p;
        let offsets = growing::<u64>(g, p::OFFSETS, &[], HISTORY_CHUNK)?;
        extend(&offsets, ArrayView1::from(&[0u64]))?;
        let state = growing::<u8>(g, p::STATE, &[], PATCH_CHUNK)?;
        string_attr(&state, attr::STATE_CODES, schema::STATE_CODES)?;
        Ok(Self {
            offsets,
            pillar: growing::<u8>(g, p::PILLAR, &[], PATCH_CHUNK)?,
            node: growing::<u32>(g, p::NODE, &[], PATCH_CHUNK)?,
            position: growing::<f64>(g, p::POSITION, &[3], PATCH_CHUNK)?,
            weight: growing::<f64>(g, p::WEIGHT, &[], PATCH_CHUNK)?,
            pressure: growing::<f64>(g, p::PRESSURE, &[], PATCH_CHUNK)?,
            normal_traction: growing::<f64>(g, p::NORMAL_TRACTION, &[], PATCH_CHUNK)?,
            normal: growing::<f64>(g, p::NORMAL, &[3], PATCH_CHUNK)?,
            traction: growing::<f64>(g, p::TRACTION, &[3], PATCH_CHUNK)?,
            slip: growing::<f64>(g, p::SLIP, &[3], PATCH_CHUNK)?,
            state,
        })
    }

    /// Appends the patch of `r` (not the offset).
    fn append(&self, r: &IncrementRecord) -> hdf5::Result<()> {
        let pts = &r.patch;
        if pts.is_empty() {
            return Ok(());
        }
        let rows = |f: fn(&ContactPointRecord) -> [f64; 3]| pts.iter().map(f).collect::<Vec<_>>();
        let values = |f: fn(&ContactPointRecord) -> f64| pts.iter().map(f).collect::<Array1<_>>();
        let pillar: Array1<u8> = pts.iter().map(|p| p.pillar).collect();
        let node: Array1<u32> = pts.iter().map(|p| p.node).collect();
        let state: Array1<u8> = pts.iter().map(|p| p.state as u8).collect();
        extend(&self.pillar, pillar.view())?;
        extend(&self.node, node.view())?;
        for (ds, f) in [
            (
                &self.position,
                (|p| p.position) as fn(&ContactPointRecord) -> [f64; 3],
            ),
            (&self.normal, |p| p.normal),
            (&self.traction, |p| p.traction),
            (&self.slip, |p| p.slip),
        ] {
            extend(ds, ArrayView2::from(rows(f).as_slice()))?;
        }
        for (ds, f) in [
            (
                &self.weight,
                (|p| p.weight) as fn(&ContactPointRecord) -> f64,
            ),
            (&self.pressure, |p| p.pressure),
            (&self.normal_traction, |p| p.normal_traction),
        ] {
            extend(ds, values(f).view())?;
        }
        extend(&self.state, state.view())
    }
}

/// `<final>.partial`, in the same directory so that the rename is atomic.
fn partial_path(final_path: &Path) -> PathBuf {
    let mut name = OsString::from(final_path.as_os_str());
    name.push(".partial");
    PathBuf::from(name)
}

fn write_root_attributes(file: &hdf5::File, params_json: &str) -> hdf5::Result<()> {
    string_attr(file, attr::SCHEMA, schema::SCHEMA)?;
    string_attr(file, attr::SOLVER_VERSION, env!("CARGO_PKG_VERSION"))?;
    string_attr(file, attr::GIT_COMMIT, env!("SPP_GIT_COMMIT"))?;
    string_attr(file, attr::CREATED, &rfc3339_utc(SystemTime::now()))?;
    string_attr(file, attr::PARAMS, params_json)?;
    string_attr(file, attr::UNITS, schema::UNITS_JSON)
}
