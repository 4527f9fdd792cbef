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
        ("node", vec![k], "-"),
        ("position", vec![k, 3], "mm"),
        ("pressure", vec![k], "MPa"),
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
    assert_eq!(version, [1, 0]);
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

    // Stride 2 stores increments 1 and 3; finish adds the last one, 4.
    let frames = file.dataset("mesh/displacement").unwrap();
    assert_eq!(frames.shape(), vec![3, n, 3]);
    assert_eq!(units(&file, "mesh/displacement"), "mm");
    let stride = frames
        .attr(attr::DISPLACEMENT_STRIDE)
        .unwrap()
        .read_scalar::<u64>();
    assert_eq!(stride.unwrap(), 2);
    let increments = file.dataset("mesh/displacement_increment").unwrap();
    assert_eq!(increments.read_raw::<u64>().unwrap(), [1, 3, 4]);
    let frames = frames.read_raw::<f64>().unwrap();
    for (f, i) in [1, 3, 4].into_iter().enumerate() {
        assert!(same(
            &frames[3 * n * f..3 * n * (f + 1)],
            &displacement(i, n)
        ));
    }
    let last = g
        .dataset(&format!("PointData/{}", vtkhdf::DISPLACEMENT.name))
        .unwrap();
    assert!(same(&last.read_raw::<f64>().unwrap(), &displacement(4, n)));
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
                out.status.success() && text.contains("spp-result/1"),
                "{text}"
            );
        }
        Err(e) => eprintln!("h5dump not run ({e}); skipping the h5dump check"),
    }
    std::fs::remove_dir_all(dir).unwrap();
}
