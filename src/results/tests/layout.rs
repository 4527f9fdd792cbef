//! Layout tests of the synthetic run of `super`: the patch offsets rule,
//! the VTKHDF reference mesh, the displacement frames, and `h5dump`.

use super::*;
use crate::results::schema::vtkhdf;
use hdf5::types::FixedAscii;

#[test]
fn results_patch_offsets_select_each_increments_points() {
    let _serial = serial();
    let dir = scratch("patch");
    let file = File::open(write_run(&dir)).unwrap();
    let offsets = file
        .dataset("patch/offsets")
        .unwrap()
        .read_raw::<u64>()
        .unwrap();
    assert_eq!(offsets, [0, 0, 1, 4, 6, 7]);
    let k = 7;
    for (name, shape, unit) in [
        ("pillar", vec![k], "-"),
        ("node", vec![k], "-"),
        ("position", vec![k, 3], "mm"),
        ("weight", vec![k], "mm^2"),
        ("pressure", vec![k], "MPa"),
        ("normal_traction", vec![k], "MPa"),
        ("normal", vec![k, 3], "1"),
        ("traction", vec![k, 3], "MPa"),
        ("slip", vec![k, 3], "mm"),
        ("state", vec![k], "-"),
    ] {
        let path = format!("patch/{name}");
        assert_eq!(file.dataset(&path).unwrap().shape(), shape, "{path}");
        assert_eq!(units(&file, &path), unit, "{path}");
    }
    let state = file.dataset("patch/state").unwrap();
    assert_eq!(
        read_string_attr(&state, attr::STATE_CODES).unwrap(),
        "0 open, 1 stick, 2 slip"
    );
    let (node, state) = (
        file.dataset("patch/node")
            .unwrap()
            .read_raw::<u32>()
            .unwrap(),
        state.read_raw::<u8>().unwrap(),
    );
    let pressure = file
        .dataset("patch/pressure")
        .unwrap()
        .read_raw::<f64>()
        .unwrap();
    let traction = file
        .dataset("patch/traction")
        .unwrap()
        .read_2d::<f64>()
        .unwrap();
    let position = file
        .dataset("patch/position")
        .unwrap()
        .read_2d::<f64>()
        .unwrap();
    let slip = file
        .dataset("patch/slip")
        .unwrap()
        .read_2d::<f64>()
        .unwrap();
    for i in 0..5 {
        let rows = offsets[i] as usize..offsets[i + 1] as usize;
        assert_eq!(rows.len(), N_POINTS[i]);
        for (j, row) in rows.enumerate() {
            let p = point(i, j);
            assert_eq!(node[row], p.node);
            assert_eq!(state[row], p.state as u8);
            assert_eq!(pressure[row], p.pressure);
            assert_eq!(position.row(row).to_vec(), p.position);
            assert_eq!(traction.row(row).to_vec(), p.traction);
            assert_eq!(slip.row(row).to_vec(), p.slip);
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn results_mesh_is_vtkhdf_and_frames_follow_the_stride() {
    let _serial = serial();
    let dir = scratch("mesh");
    let file = File::open(write_run(&dir)).unwrap();
    let mesh = mesh();
    let (n, m) = (mesh.n_nodes(), mesh.n_elements());
    let g = file.group("VTKHDF").unwrap();
    let version = g.attr("Version").unwrap().read_raw::<i64>().unwrap();
    assert_eq!(version, [2, 0]);
    let kind = g
        .attr("Type")
        .unwrap()
        .read_scalar::<FixedAscii<16>>()
        .unwrap();
    assert_eq!(kind.as_str(), "UnstructuredGrid");
    let i64s = |name: &str| g.dataset(name).unwrap().read_raw::<i64>().unwrap();
    assert_eq!(i64s("NumberOfPoints"), [n as i64]);
    assert_eq!(i64s("NumberOfCells"), [m as i64]);
    assert_eq!(i64s("NumberOfConnectivityIds"), [8 * m as i64]);
    assert_eq!(i64s("Offsets"), [0, 8, 16]);
    let connectivity: Vec<i64> = mesh.elements.iter().flatten().map(|&a| a as i64).collect();
    assert_eq!(i64s("Connectivity"), connectivity);
    let points = g.dataset("Points").unwrap().read_2d::<f64>().unwrap();
    assert_eq!(points.shape(), [n, 3]);
    assert_eq!(points.row(n - 1).to_vec(), mesh.nodes[n - 1]);
    assert_eq!(
        g.dataset("Types").unwrap().read_raw::<u8>().unwrap(),
        [12, 12]
    );
    let body = g
        .dataset("CellData/body")
        .unwrap()
        .read_raw::<u8>()
        .unwrap();
    assert_eq!(body, [0, 1]);

    // Stride 2 stores increments 1 and 3; finish adds the last one, 4: as
    // VTKHDF 2.0 transient point data over the static mesh.
    let increments = file.dataset("mesh/displacement_increment").unwrap();
    assert_eq!(increments.read_raw::<u64>().unwrap(), [1, 3, 4]);
    let stride = increments
        .attr(attr::DISPLACEMENT_STRIDE)
        .unwrap()
        .read_scalar::<u64>();
    assert_eq!(stride.unwrap(), 2);
    let frames = g
        .dataset(&format!("PointData/{}", vtkhdf::DISPLACEMENT.name))
        .unwrap();
    assert_eq!(frames.shape(), vec![3 * n, 3]);
    assert_eq!(units(&file, "VTKHDF/PointData/displacement"), "mm");
    let frames = frames.read_raw::<f64>().unwrap();
    for (f, i) in [1, 3, 4].into_iter().enumerate() {
        assert!(same(
            &frames[3 * n * f..3 * n * (f + 1)],
            &displacement(i, n)
        ));
    }
    let steps = g.group("Steps").unwrap();
    let n_steps = steps.attr("NSteps").unwrap().read_scalar::<i64>().unwrap();
    assert_eq!(n_steps, 3);
    let times = steps.dataset("Values").unwrap().read_raw::<f64>().unwrap();
    let history_time = file
        .dataset("history/time")
        .unwrap()
        .read_raw::<f64>()
        .unwrap();
    assert_eq!(times, [1, 3, 4].map(|i| history_time[i]));
    let i64s = |name: &str| steps.dataset(name).unwrap().read_raw::<i64>().unwrap();
    let n = n as i64;
    assert_eq!(i64s("PointDataOffsets/displacement"), [0, n, 2 * n]);
    assert_eq!(i64s("NumberOfParts"), [1, 1, 1]);
    for static_offset in [
        "PartOffsets",
        "PointOffsets",
        "CellOffsets",
        "ConnectivityIdOffsets",
        "CellDataOffsets/body",
    ] {
        assert_eq!(i64s(static_offset), [0, 0, 0], "{static_offset}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// `h5dump` of HDF5 1.10 reads the file. `-H` prints the layout but no
/// attribute values, so the schema value is checked with `-a /schema`.
#[test]
fn results_h5dump_reads_the_file() {
    let _serial = serial();
    let dir = scratch("h5dump");
    let path = write_run(&dir);
    let h5dump = |args: &[&str]| {
        std::process::Command::new("h5dump")
            .args(args)
            .arg(&path)
            .output()
    };
    match h5dump(&["-H"]) {
        Ok(out) => {
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            let text = String::from_utf8_lossy(&out.stdout);
            for group in ["VTKHDF", "history", "patch", "mesh"] {
                assert!(text.contains(&format!(r#"GROUP "{group}""#)), "{text}");
            }
            let out = h5dump(&["-a", "/schema"]).unwrap();
            let text = String::from_utf8_lossy(&out.stdout);
            assert!(
                out.status.success() && text.contains(schema::SCHEMA),
                "{text}"
            );
        }
        Err(e) => eprintln!("h5dump not run ({e}); skipping the h5dump check"),
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// Every dataset path of `loc`, recursively, as `/group/.../name`.
fn dataset_paths(loc: &hdf5::Group, prefix: &str, out: &mut Vec<String>) {
    for name in loc.member_names().unwrap() {
        let path = format!("{prefix}/{name}");
        match loc.group(&name) {
            Ok(g) => dataset_paths(&g, &path, out),
            Err(_) => out.push(path),
        }
    }
}

/// The dataset paths of the table in docs/results.md: the first cell of
/// each row that starts with a path; "`/a/b`, `c`" names `/a/b` and `/a/c`.
fn documented_paths() -> Vec<String> {
    let doc = include_str!("../../../docs/results.md");
    let table = &doc[doc.find("## Datasets").unwrap()..doc.find("### Patch offsets").unwrap()];
    let mut out = Vec::new();
    for row in table.lines().filter(|l| l.starts_with("| `/")) {
        let cell = row.split('|').nth(1).unwrap();
        let names: Vec<&str> = cell.split('`').skip(1).step_by(2).collect();
        let first = names[0];
        let group = &first[..first.rfind('/').unwrap()];
        out.push(first.to_string());
        out.extend(names[1..].iter().map(|n| format!("{group}/{n}")));
    }
    out
}

// docs/results.md lists every dataset a file with frames holds, and none
// that it lacks.
#[test]
fn results_docs_list_exactly_the_datasets_of_a_file() {
    let _serial = serial();
    let dir = scratch("documented");
    let file = File::open(write_run(&dir)).unwrap();
    let mut found = Vec::new();
    dataset_paths(&file, "", &mut found);
    found.sort();
    let mut documented = documented_paths();
    documented.sort();
    assert_eq!(found, documented);
    std::fs::remove_dir_all(dir).unwrap();
}
