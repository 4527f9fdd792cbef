//! Tests of the result file: a synthetic five-increment run on a two-hex
//! block is written, finished, and read back with the hdf5 crate, checking
//! every dataset's shape, values and units against the records. Values are
//! stored as f64/u32/u8 and read back bit for bit, so comparisons are exact.
//!
//! `layout.rs` checks `/patch`, `/VTKHDF`, `/mesh` and `h5dump`; this file
//! holds the synthetic run and checks the root attributes, `/history`, the
//! crash-safety rule and the errors.

mod layout;

use super::reader::read_history;
use super::reader::read_string_attr;
use super::schema::{self, attr};
use super::writer::ResultWriter;
use super::ResultError;
use hdf5::File;
use spp_solver::mesh::{block, Mesh};
use spp_solver::spp::record::{ContactPointRecord, IncrementRecord, PointState};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

const PARAMS: &str = r#"{"lx":1.0,"hc":2.8,"mu":0.5}"#;
/// Contact points per increment of the synthetic run.
const N_POINTS: [usize; 5] = [0, 1, 3, 2, 1];

/// Serializes the tests of this module. HDF5 opens files without
/// `O_CLOEXEC` and locks them (HDF5 >= 1.10), so an `h5dump` spawned by one
/// test inherits the descriptors of files other tests are writing and
/// keeps their locks until it exits: a later open fails with EAGAIN.
fn serial() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A fresh empty directory for one test.
fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("spp-results-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn mesh() -> Mesh {
    let mut mesh = block([0.0; 3], [1.0, 1.0, 2.0], [1, 1, 2]);
    mesh.element_body = vec![0, 1];
    mesh
}

fn point(i: usize, j: usize) -> ContactPointRecord {
    let (x, y) = (i as f64, j as f64);
    ContactPointRecord {
        pillar: (j % 2) as u8,
        node: (10 * i + j) as u32,
        position: [x, y, 0.5],
        weight: 0.01 * (x + 1.0),
        pressure: 0.1 * (y + 1.0),
        normal_traction: 0.1 * (y + 1.0) - 0.05,
        normal: [0.0, 0.0, 1.0],
        traction: [y, x, -0.25],
        slip: [0.0, 1e-3 * x, 1e-4 * y],
        state: [PointState::Open, PointState::Stick, PointState::Slip][j % 3],
    }
}

fn record(i: usize) -> IncrementRecord {
    let x = i as f64;
    IncrementRecord {
        time: 0.1 * x,
        u: 0.01 * x,
        u_contact: if i == 0 { f64::NAN } else { 0.01 * (x - 1.0) },
        reaction: [0.1 * x, 1.0 + x, -2.0 - x],
        contact_normal_force: if i == 0 { 0.0 } else { 2.0 + x },
        contact_shear_force: if i == 0 { 0.0 } else { 1.0 + x },
        contact_area: 0.05 * x,
        n_contact: N_POINTS[i] as u32,
        stick_fraction: 0.2 * x,
        newton_iterations: 3 + i as u32,
        kinetic_energy: 1e-9 * x,
        damping_energy: 1e-8 * x,
        driver_work: 0.5 * x,
        strain_energy: 0.4 * x,
        contact_energy: 1e-3 * x,
        friction_energy: 0.09 * x,
        integrator_energy: 1e-7 * x,
        max_penetration: 1e-3 * x,
        patch: (0..N_POINTS[i]).map(|j| point(i, j)).collect(),
    }
}

/// Nodal displacement of increment i, node-major.
fn displacement(i: usize, n_nodes: usize) -> Vec<f64> {
    (0..3 * n_nodes)
        .map(|k| 1e-3 * (i + 1) as f64 + 1e-6 * k as f64)
        .collect()
}

/// Writes the synthetic run with stride 2, checking that the final name
/// appears only at `finish`.
fn write_run(dir: &Path) -> PathBuf {
    let mesh = mesh();
    let final_path = dir.join("run.h5");
    let mut w = ResultWriter::create(&final_path, PARAMS, &mesh, 2).unwrap();
    for i in 0..5 {
        let u = displacement(i, mesh.n_nodes());
        w.append(&record(i), Some(&u)).unwrap();
    }
    assert_eq!(w.n_increments(), 5);
    assert!(w.partial_path().exists());
    assert!(
        !final_path.exists(),
        "final name must not exist before finish"
    );
    let partial = w.partial_path().to_path_buf();
    assert_eq!(w.finish().unwrap(), final_path);
    assert!(final_path.exists() && !partial.exists());
    final_path
}

fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn units(file: &File, path: &str) -> String {
    read_string_attr(&file.dataset(path).unwrap(), attr::DATASET_UNITS).unwrap()
}

#[test]
fn results_round_trip_root_attributes_and_history() {
    let _serial = serial();
    let dir = scratch("history");
    let path = write_run(&dir);
    let file = File::open(&path).unwrap();
    let root = |name| read_string_attr(&file, name).unwrap();
    assert_eq!(root(attr::SCHEMA), "spp-result/2");
    assert_eq!(root(attr::SOLVER_VERSION), env!("CARGO_PKG_VERSION"));
    assert!(!root(attr::GIT_COMMIT).is_empty());
    let created = root(attr::CREATED);
    assert!(created.len() == 20 && created.ends_with('Z') && created.starts_with("20"));
    assert_eq!(root(attr::PARAMS), PARAMS);
    let units_map: serde_json::Value = serde_json::from_str(&root(attr::UNITS)).unwrap();
    assert_eq!(units_map["length"], "mm");
    assert_eq!(units_map["force"], "N");
    assert_eq!(units_map["stress"], "MPa");
    assert_eq!(units_map["time"], "s");

    let records: Vec<_> = (0..5).map(record).collect();
    for c in &schema::HISTORY_F64 {
        let name = format!("history/{}", c.name);
        let ds = file.dataset(&name).unwrap();
        assert_eq!(ds.shape(), vec![5], "{name}");
        assert!(ds.is_chunked() && ds.is_resizable(), "{name}");
        let filters = format!("{:?}", ds.filters());
        assert!(
            filters.contains("Shuffle") && filters.contains("Deflate"),
            "{filters}"
        );
        let expected: Vec<f64> = records.iter().map(c.value).collect();
        assert!(same(&ds.read_raw::<f64>().unwrap(), &expected), "{name}");
        assert_eq!(units(&file, &name), c.units);
    }
    let u32s = |name: &str| file.dataset(name).unwrap().read_raw::<u32>().unwrap();
    assert_eq!(u32s("history/n_contact"), [0, 1, 3, 2, 1]);
    assert_eq!(u32s("history/newton_iterations"), [3, 4, 5, 6, 7]);
    assert_eq!(units(&file, "history/n_contact"), "-");
    let reaction = file.dataset("history/reaction").unwrap();
    assert_eq!(reaction.shape(), vec![5, 3]);
    assert_eq!(
        reaction.read_2d::<f64>().unwrap().row(3).to_vec(),
        record(3).reaction
    );
    assert_eq!(units(&file, "history/reaction"), "N");
    // CS/CN is NaN without contact force, u_contact NaN before contact.
    let history = read_history(&path).unwrap();
    assert_eq!(history.n_increments(), 5);
    assert!(history.column("CS_CN").unwrap()[0].is_nan());
    assert_eq!(history.column("CS_CN").unwrap()[2], 3.0 / 4.0);
    assert_eq!(
        history.column("shear_force").unwrap(),
        [1.0, 2.0, 3.0, 4.0, 5.0]
    );
    // normal_force = -reaction z (compressive positive), reaction z = -2 - i.
    assert_eq!(
        history.column("normal_force").unwrap(),
        [2.0, 3.0, 4.0, 5.0, 6.0]
    );
    assert_eq!(history.columns[0].units, "s");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn results_unfinished_writer_never_leaves_the_final_name() {
    let _serial = serial();
    let dir = scratch("unfinished");
    let mesh = mesh();
    let final_path = dir.join("run.h5");
    let mut w = ResultWriter::create(&final_path, PARAMS, &mesh, 0).unwrap();
    w.append(&record(0), None).unwrap();
    let partial = w.partial_path().to_path_buf();
    drop(w);
    assert!(!final_path.exists());
    // The partial file is closed and readable for post-mortem.
    assert_eq!(read_history(&partial).unwrap().n_increments(), 1);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn results_without_displacements_store_no_frames() {
    let _serial = serial();
    let dir = scratch("noframes");
    let mesh = mesh();
    let mut w = ResultWriter::create(&dir.join("run.h5"), "{}", &mesh, 0).unwrap();
    for i in 0..3 {
        w.append(&record(i), None).unwrap();
    }
    let file = File::open(w.finish().unwrap()).unwrap();
    assert_eq!(
        file.dataset("mesh/displacement_increment").unwrap().shape(),
        vec![0]
    );
    assert!(file.dataset("VTKHDF/PointData/displacement").is_err());
    assert!(file.group("VTKHDF/Steps").is_err());
    assert_eq!(
        file.dataset("patch/offsets")
            .unwrap()
            .read_raw::<u64>()
            .unwrap(),
        [0, 0, 1, 4]
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn results_errors_name_the_file_and_the_numbers() {
    let _serial = serial();
    let dir = scratch("errors");
    let mesh = mesh();
    let final_path = dir.join("run.h5");
    let e = ResultWriter::create(&final_path, "{not json", &mesh, 1)
        .err()
        .unwrap();
    assert!(matches!(e, ResultError::Params { .. }), "{e}");
    assert!(e.to_string().contains("run.h5.partial"), "{e}");
    let mut w = ResultWriter::create(&final_path, PARAMS, &mesh, 1).unwrap();
    let e = w.append(&record(0), Some(&[0.0; 5])).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("run.h5.partial") && text.contains("5 values"),
        "{text}"
    );
    assert!(
        text.contains(&format!("3 x {} nodes", mesh.n_nodes())),
        "{text}"
    );
    assert_eq!(w.n_increments(), 0, "a rejected append writes nothing");
    drop(w);
    // Another schema is refused by the reader.
    let other = dir.join("other.h5");
    let f = File::create(&other).unwrap();
    let v: hdf5::types::VarLenUnicode = "something-else/3".parse().unwrap();
    f.new_attr::<hdf5::types::VarLenUnicode>()
        .create("schema")
        .unwrap()
        .write_scalar(&v)
        .unwrap();
    drop(f);
    let e = read_history(&other).unwrap_err();
    assert!(matches!(e, ResultError::Schema { .. }), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

// The sweep file lists its jobs in job order when read by name (h5py,
// h5ls), ids 9 and 10 included, each with every /history dataset.
#[test]
fn results_sweep_file_lists_jobs_in_order_with_every_history_dataset() {
    use super::bundle::{BundleJob, BundleSweep, SweepBundle};
    let _serial = serial();
    let dir = scratch("bundle");
    let history = read_history(&write_run(&dir)).unwrap();
    let path = dir.join("sweep.h5");
    let spec = r#"{"name":"s","base":{}}"#;
    let sweep = BundleSweep {
        id: 4,
        name: "s",
        spec,
        last_job_id: 102,
    };
    let mut bundle = SweepBundle::create(&path, &sweep).unwrap();
    let ids = [2, 9, 10, 11, 102];
    for id in ids {
        let job = BundleJob {
            job_id: id,
            params_json: r#"{"lx":1.0,"hc":2.8}"#,
            history: &history,
        };
        bundle.add(&job).unwrap();
    }
    bundle.finish().unwrap();
    let file = File::open(&path).unwrap();
    assert_eq!(read_string_attr(&file, "spec").unwrap(), spec);
    let jobs = file.group("jobs").unwrap();
    let listed: Vec<i64> = jobs
        .member_names()
        .unwrap()
        .iter()
        .map(|n| n.parse().unwrap())
        .collect();
    assert_eq!(listed, ids);
    assert_eq!(jobs.member_names().unwrap()[0], "002");
    let run = File::open(dir.join("run.h5")).unwrap();
    let g = jobs.group("010").unwrap();
    assert_eq!(g.attr("job_id").unwrap().read_scalar::<i64>().unwrap(), 10);
    for name in run.group("history").unwrap().member_names().unwrap() {
        let (a, b) = (
            run.dataset(&format!("history/{name}")).unwrap(),
            g.dataset(&name).unwrap(),
        );
        assert_eq!(a.shape(), b.shape(), "{name}");
        assert_eq!(
            a.dtype().unwrap().size(),
            b.dtype().unwrap().size(),
            "{name}"
        );
        assert_eq!(
            read_string_attr(&b, attr::DATASET_UNITS).unwrap(),
            read_string_attr(&a, attr::DATASET_UNITS).unwrap()
        );
        // Bitwise: NaN where the file has NaN.
        let bytes = |d: &hdf5::Dataset| match name.as_str() {
            "n_contact" | "newton_iterations" => d
                .read_raw::<u32>()
                .unwrap()
                .iter()
                .map(|&v| v as u64)
                .collect::<Vec<_>>(),
            _ => d
                .read_raw::<f64>()
                .unwrap()
                .iter()
                .map(|v| v.to_bits())
                .collect(),
        };
        assert_eq!(bytes(&a), bytes(&b), "{name}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}
