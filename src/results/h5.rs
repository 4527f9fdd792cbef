//! HDF5 building blocks of the result file: growing datasets (chunked along
//! the first axis, shuffle + deflate, a `units` string attribute), fixed
//! compressed datasets, string attributes, and the reference mesh as a
//! VTKHDF 2.0 UnstructuredGrid (one partition, int64 ids, VTK hexahedra,
//! `CellData/body`), the layout ParaView's VTKHDF reader opens.

use super::schema::{attr, vtkhdf, DatasetSpec};
use hdf5::types::{FixedAscii, VarLenUnicode};
use hdf5::{
    Dataset, Extent, Extents, Group, H5Type, Hyperslab, Location, SimpleExtents, SliceOrIndex,
};
use ndarray::{Array1, ArrayView, ArrayView1, ArrayView2, Dimension};
use spp_solver::mesh::Mesh;

/// Deflate level: 4 is near the best ratio for f64 columns at a fraction
/// of the cost of 9.
const DEFLATE: u8 = 4;
/// Nodes per chunk of a displacement frame (1.5 MiB of f64 at most).
pub(super) const FRAME_CHUNK_NODES: usize = 65_536;

/// The VTKHDF 2.0 UnstructuredGrid of the reference mesh: one partition,
/// int64 ids, hexahedra (VTK type 12), `CellData/body`; the frames are
/// added as transient point data ([`super::steps`]).
pub(super) fn write_vtkhdf(g: &Group, mesh: &Mesh) -> hdf5::Result<()> {
    let version = ArrayView1::from(&[2i64, 0]);
    g.new_attr_builder()
        .with_data(version)
        .create(vtkhdf::VERSION)?;
    // Fixed-length, null-padded ASCII, as VTK itself writes `Type`.
    let kind = FixedAscii::<16>::from_ascii(vtkhdf::UNSTRUCTURED_GRID)
        .map_err(|e| hdf5::Error::from(e.to_string()))?;
    g.new_attr::<FixedAscii<16>>()
        .create(vtkhdf::TYPE)?
        .write_scalar(&kind)?;
    let (n, m) = (mesh.n_nodes() as i64, mesh.n_elements() as i64);
    for (name, count) in [
        (vtkhdf::NUMBER_OF_POINTS, n),
        (vtkhdf::NUMBER_OF_CELLS, m),
        (vtkhdf::NUMBER_OF_CONNECTIVITY_IDS, 8 * m),
    ] {
        g.new_dataset_builder().with_data(&[count]).create(name)?;
    }
    compressed(g, vtkhdf::POINTS, ArrayView2::from(mesh.nodes.as_slice()))?;
    let connectivity: Array1<i64> = mesh.elements.iter().flatten().map(|&a| a as i64).collect();
    compressed(g, vtkhdf::CONNECTIVITY, connectivity.view())?;
    let offsets: Array1<i64> = (0..=m).map(|k| 8 * k).collect();
    compressed(g, vtkhdf::OFFSETS, offsets.view())?;
    let types = Array1::from_elem(mesh.n_elements(), vtkhdf::HEXAHEDRON);
    compressed(g, vtkhdf::TYPES, types.view())?;
    let cell_data = g.create_group(vtkhdf::CELL_DATA)?;
    let body = ArrayView1::from(mesh.element_body.as_slice());
    compressed(&cell_data, vtkhdf::BODY, body)?;
    g.create_group(vtkhdf::POINT_DATA)?;
    Ok(())
}

/// An empty dataset `spec` of rows of shape `row`, growing along its first
/// axis, chunked `chunk_rows` rows at a time, shuffle + deflate, with the
/// `units` attribute of `spec`.
pub(super) fn growing<T: H5Type>(
    g: &Group,
    spec: DatasetSpec,
    row: &[usize],
    chunk_rows: usize,
) -> hdf5::Result<Dataset> {
    let mut extents = vec![Extent::resizable(0)];
    extents.extend(row.iter().map(|&d| Extent::fixed(d)));
    let mut chunk = vec![chunk_rows];
    // One frame of a big mesh is split along the nodes; chunk dims >= 1.
    chunk.extend(row.iter().map(|&d| d.clamp(1, FRAME_CHUNK_NODES)));
    let ds = g
        .new_dataset::<T>()
        .chunk(chunk)
        .shuffle()
        .deflate(DEFLATE)
        .shape(Extents::Simple(SimpleExtents::from_vec(extents)))
        .create(spec.name)?;
    string_attr(&ds, attr::DATASET_UNITS, spec.units)?;
    Ok(ds)
}

/// A fixed-size compressed dataset `spec` holding `data`.
pub(super) fn compressed<T: H5Type, D: Dimension>(
    g: &Group,
    spec: DatasetSpec,
    data: ArrayView<T, D>,
) -> hdf5::Result<Dataset> {
    let ds = if data.is_empty() {
        // Zero-sized chunks are invalid: store an empty array contiguously.
        g.new_dataset_builder().with_data(data).create(spec.name)?
    } else {
        let chunk: Vec<usize> = data
            .shape()
            .iter()
            .map(|&d| d.min(FRAME_CHUNK_NODES))
            .collect();
        g.new_dataset_builder()
            .with_data(data)
            .chunk(chunk)
            .shuffle()
            .deflate(DEFLATE)
            .create(spec.name)?
    };
    string_attr(&ds, attr::DATASET_UNITS, spec.units)?;
    Ok(ds)
}

/// Appends `block` (rows along axis 0) to the growing dataset `ds`.
pub(super) fn extend<T: H5Type, D: Dimension>(
    ds: &Dataset,
    block: ArrayView<T, D>,
) -> hdf5::Result<()> {
    let k = block.shape()[0];
    if k == 0 {
        return Ok(());
    }
    let mut shape = ds.shape();
    let n0 = shape[0];
    shape[0] += k;
    ds.resize(&shape)?;
    let mut rows: Vec<SliceOrIndex> = vec![(n0..n0 + k).into()];
    rows.extend(shape[1..].iter().map(|_| SliceOrIndex::from(..)));
    ds.write_slice(block, Hyperslab::from(rows))
}

pub(super) fn string_attr(loc: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    let value: VarLenUnicode = value
        .parse()
        .map_err(|e| hdf5::Error::from(format!("attribute {name}: {e}")))?;
    loc.new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&value)
}
