//! The displacement frames as VTKHDF 2.0 transient point data: frame f is
//! rows f n .. (f + 1) n of `/VTKHDF/PointData/displacement`, and
//! `/VTKHDF/Steps` says so, one entry per frame, over the static mesh (one
//! partition, all geometry offsets 0), with the frame's time in
//! `Steps/Values`. ParaView and VTK's `vtkHDFReader` then show every frame
//! on the time slider. The group is made at the first frame: a run without
//! frames keeps a static mesh.

use super::h5::{extend, growing, FRAME_CHUNK_NODES};
use super::schema::vtkhdf;
use hdf5::{Dataset, Group};
use ndarray::{ArrayView, ArrayView1};

/// Rows per chunk of the one-value-per-frame datasets.
const STEP_CHUNK: usize = 64;

/// Open handles of the frames and their `Steps` entries.
pub(super) struct Steps {
    group: Group,
    displacement: Dataset,
    values: Dataset,
    point_data_offset: Dataset,
    number_of_parts: Dataset,
    /// The geometry offsets and `CellDataOffsets/body`: 0 in every frame.
    zeros: Vec<Dataset>,
    n_nodes: usize,
    n_frames: i64,
}

impl Steps {
    /// Empty frames and `Steps` in the VTKHDF group `g` (`NSteps` 0).
    pub(super) fn create(g: &Group, n_nodes: usize) -> hdf5::Result<Steps> {
        let point_data = g.group(vtkhdf::POINT_DATA)?;
        let chunk = n_nodes.clamp(1, FRAME_CHUNK_NODES);
        let displacement = growing::<f64>(&point_data, vtkhdf::DISPLACEMENT, &[3], chunk)?;
        let group = g.create_group(vtkhdf::STEPS)?;
        group
            .new_attr::<i64>()
            .create(vtkhdf::N_STEPS)?
            .write_scalar(&0i64)?;
        let one = |g: &Group, spec| growing::<i64>(g, spec, &[], STEP_CHUNK);
        let mut zeros = vtkhdf::STATIC_OFFSETS
            .iter()
            .map(|&spec| one(&group, spec))
            .collect::<hdf5::Result<Vec<_>>>()?;
        let cell_offsets = group.create_group(vtkhdf::CELL_DATA_OFFSETS)?;
        zeros.push(one(&cell_offsets, vtkhdf::BODY)?);
        let point_offsets = group.create_group(vtkhdf::POINT_DATA_OFFSETS)?;
        Ok(Steps {
            values: growing::<f64>(&group, vtkhdf::STEP_VALUES, &[], STEP_CHUNK)?,
            point_data_offset: one(&point_offsets, vtkhdf::DISPLACEMENT)?,
            number_of_parts: one(&group, vtkhdf::NUMBER_OF_PARTS)?,
            group,
            displacement,
            zeros,
            n_nodes,
            n_frames: 0,
        })
    }

    /// Appends the frame `u` (3 n values, node-major, mm) at time `time`.
    pub(super) fn append(&mut self, time: f64, u: &[f64]) -> hdf5::Result<()> {
        let rows = ArrayView::from_shape((self.n_nodes, 3), u)?;
        extend(&self.displacement, rows)?;
        extend(&self.values, ArrayView1::from(&[time]))?;
        let offset = self.n_frames * self.n_nodes as i64;
        extend(&self.point_data_offset, ArrayView1::from(&[offset]))?;
        extend(&self.number_of_parts, ArrayView1::from(&[1i64]))?;
        for d in &self.zeros {
            extend(d, ArrayView1::from(&[0i64]))?;
        }
        self.n_frames += 1;
        // Last: a file cut short between two writes claims only whole frames.
        self.group
            .attr(vtkhdf::N_STEPS)?
            .write_scalar(&self.n_frames)
    }
}
