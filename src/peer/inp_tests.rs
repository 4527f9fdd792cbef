use super::*;
use spp_solver::mesh::HEX_FACES;

/// The coarse mesh of the benchmarks (2512 nodes): quick to build.
fn coarse() -> JobParams {
    JobParams {
        mesh_size: 0.75,
        substrate_element: 2.0,
        ..JobParams::default()
    }
}

/// (keyword line, data lines) of every card of a deck; comments dropped.
fn cards(deck: &str) -> Vec<(String, Vec<String>)> {
    let mut out: Vec<(String, Vec<String>)> = Vec::new();
    for line in deck.lines() {
        if line.starts_with("**") {
            continue;
        }
        if line.starts_with('*') {
            out.push((line.to_string(), Vec::new()));
        } else if let Some(last) = out.last_mut() {
            last.1.push(line.to_string());
        }
    }
    out
}

fn card<'a>(cards: &'a [(String, Vec<String>)], keyword: &str) -> &'a [String] {
    &cards
        .iter()
        .find(|(k, _)| k == keyword)
        .unwrap_or_else(|| panic!("no card {keyword}"))
        .1
}

fn entries(lines: &[String]) -> Vec<String> {
    lines
        .iter()
        .flat_map(|l| l.split(',').map(|s| s.trim().to_string()))
        .collect()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Newell's normal of the polygon `p` (right-hand rule over its order).
fn polygon_normal(p: &[[f64; 3]]) -> [f64; 3] {
    let mut n = [0.0; 3];
    for i in 0..p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        n[0] += (a[1] - b[1]) * (a[2] + b[2]);
        n[1] += (a[2] - b[2]) * (a[0] + b[0]);
        n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    n
}

fn centroid(p: &[[f64; 3]]) -> [f64; 3] {
    let k = p.len() as f64;
    (0..3)
        .map(|c| p.iter().map(|q| q[c]).sum::<f64>() / k)
        .collect::<Vec<_>>()
        .try_into()
        .unwrap()
}

fn sorted(mut v: Vec<usize>) -> Vec<usize> {
    v.sort_unstable();
    v
}

#[test]
fn spp_local_faces_are_the_c3d8_labels_with_outward_normals_on_one_brick() {
    // One brick in C3D8 order (node 1 at (-1,-1,-1), ... see C3D8_FACES),
    // sheared and stretched so that no face is axis-aligned.
    let natural = [
        [-1.0, -1.0, -1.0],
        [1.0, -1.0, -1.0],
        [1.0, 1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
        [1.0, -1.0, 1.0],
        [1.0, 1.0, 1.0],
        [-1.0, 1.0, 1.0],
    ];
    let x: Vec<[f64; 3]> = natural
        .iter()
        .map(|&[a, b, c]| [2.0 * a + 0.3 * b, 0.7 * b + 0.2 * c, 1.5 * c + 0.1 * a])
        .collect();
    let centre = centroid(&x);
    // The label each face's natural normal must get: S1 zeta-, S2 zeta+,
    // S3 eta-, S4 xi+, S5 eta+, S6 xi- (the manuals' definition).
    let natural_normals = [
        [0.0, 0.0, -1.0],
        [0.0, 0.0, 1.0],
        [0.0, -1.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
    ];
    for local in 0..6u8 {
        let k = local as usize;
        let label = face_label(local);
        assert_eq!(label, format!("S{}", k + 1));
        // Same four nodes as the manual's face of that label.
        let abaqus: Vec<usize> = C3D8_FACES[k].iter().map(|n| n - 1).collect();
        assert_eq!(
            sorted(HEX_FACES[k].to_vec()),
            sorted(abaqus.clone()),
            "{label}"
        );
        // ... which is the face of the expected natural normal.
        for &n in &abaqus {
            assert_eq!(dot(natural[n], natural_normals[k]), 1.0, "{label} node {n}");
        }
        // spp's order gives the outward normal on the distorted brick.
        let face: Vec<[f64; 3]> = HEX_FACES[k].iter().map(|&n| x[n]).collect();
        let outward = sub(centroid(&face), centre);
        assert!(
            dot(polygon_normal(&face), outward) > 0.0,
            "{label} not outward"
        );
        // The manual lists its faces the other way round (inward by the
        // right-hand rule); the label, not the order, is what the deck uses.
        let face: Vec<[f64; 3]> = abaqus.iter().map(|&n| x[n]).collect();
        assert!(dot(polygon_normal(&face), outward) < 0.0, "{label}");
    }
}

#[test]
fn pillar_surfaces_of_the_spp_mesh_point_away_from_the_pillar_axes() {
    let spp = coarse().to_spp(1);
    let mesh = spp_mesh(&spp.geometry).unwrap();
    let dx = spp.geometry.lateral_offset();
    let y0 = spp.geometry.initial_offset();
    // Body 0 axis (x, y) = (-dx/2, 0), tip faces up (+z); body 1 axis
    // (dx/2, y0), tip faces down (mirrored body: local faces renumbered).
    let cases = [
        ("pillar0_lateral", [-0.5 * dx, 0.0], None),
        ("pillar1_lateral", [0.5 * dx, y0], None),
        ("pillar0_tip", [-0.5 * dx, 0.0], Some(1.0)),
        ("pillar1_tip", [0.5 * dx, y0], Some(-1.0)),
    ];
    for (name, axis, up) in cases {
        let faces = &mesh.face_sets[name];
        assert!(!faces.is_empty(), "{name}");
        for f in faces {
            // The face the deck's label names, from the element's nodes.
            let conn = mesh.elements[f.element];
            let k = label_index(face_label(f.local));
            let nodes: Vec<usize> = C3D8_FACES[k].iter().map(|&n| conn[n - 1]).collect();
            assert_eq!(sorted(nodes), sorted(f.nodes.to_vec()), "{name}");
            let p: Vec<[f64; 3]> = f.nodes.iter().map(|&n| mesh.nodes[n]).collect();
            let (n, c) = (polygon_normal(&p), centroid(&p));
            let away = match up {
                None => [c[0] - axis[0], c[1] - axis[1], 0.0],
                Some(z) => [0.0, 0.0, z],
            };
            assert!(
                dot(n, away) > 0.0,
                "{name} element {} not outward",
                f.element
            );
        }
    }
}

fn label_index(label: &str) -> usize {
    label[1..].parse::<usize>().unwrap() - 1
}

#[test]
fn deck_holds_the_exact_mesh_and_non_empty_sets() {
    let params = coarse();
    let deck = job_deck(&params, &DeckOptions::default()).unwrap();
    let spp = params.to_spp(1);
    let mesh = spp_mesh(&spp.geometry).unwrap();
    let c = cards(&deck);

    let nodes = card(&c, "*NODE, NSET=NALL");
    assert_eq!(nodes.len(), mesh.n_nodes());
    for (i, line) in nodes.iter().enumerate() {
        let v: Vec<f64> = line.split(',').map(|s| s.trim().parse().unwrap()).collect();
        assert_eq!(v[0] as usize, i + 1);
        for a in 0..3 {
            assert!((v[a + 1] - mesh.nodes[i][a]).abs() < 1e-11, "node {i}");
        }
    }
    let mut n_elements = 0;
    for body in 0..=1u8 {
        let lines = card(&c, &format!("*ELEMENT, TYPE=C3D8I, ELSET=BODY{body}"));
        let expected = mesh.element_body.iter().filter(|&&b| b == body).count();
        assert!(expected > 0);
        assert_eq!(lines.len(), expected, "body {body}");
        for line in lines {
            let v: Vec<usize> = line.split(',').map(|s| s.trim().parse().unwrap()).collect();
            let e = v[0] - 1;
            assert_eq!(mesh.element_body[e], body);
            let conn: Vec<usize> = mesh.elements[e].iter().map(|n| n + 1).collect();
            assert_eq!(&v[1..], &conn[..], "element {e}");
        }
        n_elements += lines.len();
    }
    assert_eq!(n_elements, mesh.n_elements());

    for (set, name) in [
        ("BOTTOM_FIXED", "bottom_fixed"),
        ("TOP_DRIVEN", "top_driven"),
    ] {
        let ids = entries(card(&c, &format!("*NSET, NSET={set}")));
        let expected: Vec<String> = mesh.node_sets[name]
            .iter()
            .map(|n| (n + 1).to_string())
            .collect();
        assert!(!ids.is_empty(), "{set}");
        assert_eq!(ids, expected, "{set}");
    }
    assert_eq!(entries(card(&c, "*NSET, NSET=DRIVER")).len(), 1);
    for i in 0..=1 {
        let lines = card(&c, &format!("*SURFACE, NAME=PILLAR{i}, TYPE=ELEMENT"));
        let expected = mesh.face_sets[&format!("pillar{i}_lateral")].len()
            + mesh.face_sets[&format!("pillar{i}_tip")].len();
        assert!(expected > 0);
        assert_eq!(lines.len(), expected);
    }
    // Data lines stay within the manuals' 16 entries, every line within
    // 256 characters; the job's parameters are in the comments.
    for (_, lines) in &c {
        for l in lines {
            assert!(l.split(',').count() <= 16, "{l}");
        }
    }
    assert!(deck.lines().all(|l| l.len() <= 256));
    assert!(
        deck.contains("** params: \"lx\":1.0, \"hc\":2.8"),
        "{}",
        &deck[..600]
    );
}

#[test]
fn material_contact_and_step_carry_the_job_constants() {
    let params = JobParams {
        mu: 0.5,
        u_max: Some(4.0),
        ..coarse()
    };
    let deck = job_deck(&params, &DeckOptions::default()).unwrap();
    let c = cards(&deck);
    let v: Vec<f64> = entries(card(&c, "*HYPERELASTIC, NEO HOOKE"))
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    // C10 = G/2, D1 = 2/K with G = 0.65 MPa, K = 100 G.
    assert!((v[0] - 0.325).abs() < 1e-12);
    assert!((v[1] - 2.0 / 65.0).abs() < 1e-12);
    // Penalty 20 E / s, E = 9 K G / (3 K + G).
    let (g, k) = (0.65, 65.0);
    let eps = 20.0 * (9.0 * k * g / (3.0 * k + g)) / 0.75;
    let penalty: f64 = card(&c, "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR")[0]
        .parse()
        .unwrap();
    assert!((penalty / eps - 1.0).abs() < 1e-6, "{penalty} vs {eps}");
    let friction: Vec<f64> = entries(card(&c, "*FRICTION"))
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    assert!((friction[0] - 0.5).abs() < 1e-12);
    assert!((friction[1] / eps - 1.0).abs() < 1e-6);
    assert_eq!(
        card(
            &c,
            "*CONTACT PAIR, INTERACTION=PILLARS, TYPE=SURFACE TO SURFACE"
        ),
        ["PILLAR0, PILLAR1"]
    );
    let drive: Vec<String> = entries(card(&c, "*BOUNDARY, AMPLITUDE=DRIVE"));
    assert_eq!(&drive[..3], ["TOP_DRIVEN", "2", "2"]);
    assert!((drive[3].parse::<f64>().unwrap() - 4.0).abs() < 1e-12);
    let step: Vec<f64> = entries(card(&c, "*STATIC"))
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    // Increments of at most 0.2 mm of u (spp's max_increment), period 1.
    assert!((step[1] - 1.0).abs() < 1e-12);
    assert!((step[3] - 0.05).abs() < 1e-12);
    assert!(!deck.contains("*DENSITY"));
    assert!(deck.contains("*STEP, NLGEOM"));
    assert_eq!(
        card(&c, "*NODE PRINT, NSET=TOP_DRIVEN, FREQUENCY=1, TOTALS=ONLY"),
        ["RF"]
    );
}

#[test]
fn dynamics_tip_contact_and_frictionless_variants() {
    let params = JobParams {
        mu: 0.0,
        tip_contact: true,
        u_max: Some(2.0),
        ..coarse()
    };
    let options = DeckOptions {
        element: ElementType::C3d8,
        procedure: Procedure::Dynamic,
        field_output: false,
    };
    let deck = job_deck(&params, &options).unwrap();
    let c = cards(&deck);
    assert!(!deck.contains("*FRICTION"));
    assert!(!deck.contains("*NODE FILE"));
    let rho: f64 = card(&c, "*DENSITY")[0].parse().unwrap();
    assert!((rho - 9.7e-10).abs() < 1e-20);
    // Step time u_max / v = 2 / 0.2 s.
    let step: Vec<f64> = entries(card(&c, "*DYNAMIC"))
        .iter()
        .map(|s| s.parse().unwrap())
        .collect();
    assert!((step[1] - 10.0).abs() < 1e-9);
    assert!(deck.contains("*ELEMENT, TYPE=C3D8, ELSET=BODY0"));
    let pairs: Vec<&String> = c
        .iter()
        .filter(|(k, _)| k.starts_with("*CONTACT PAIR"))
        .flat_map(|(_, l)| l)
        .collect();
    assert_eq!(
        pairs,
        ["PILLAR0, PILLAR1", "TIP0, SUBSTRATE1", "TIP1, SUBSTRATE0"]
    );
    for name in ["TIP0", "TIP1", "SUBSTRATE0", "SUBSTRATE1"] {
        assert!(!card(&c, &format!("*SURFACE, NAME={name}, TYPE=ELEMENT")).is_empty());
    }
}

#[test]
fn adhesion_shear_strength_and_invalid_jobs_are_refused_with_the_reason() {
    let adhesive = JobParams {
        adhesion_work: Some(0.05),
        ..coarse()
    };
    let e = job_deck(&adhesive, &DeckOptions::default()).unwrap_err();
    assert!(e.to_string().contains("adhesion"), "{e}");
    let tau0 = JobParams {
        shear_strength: 0.01,
        ..coarse()
    };
    let e = job_deck(&tau0, &DeckOptions::default()).unwrap_err();
    assert!(e.to_string().contains("shear strength"), "{e}");
    let bad = JobParams {
        hc: 6.0,
        ..coarse()
    };
    let e = job_deck(&bad, &DeckOptions::default()).unwrap_err();
    assert!(e.to_string().contains("hc = 6"), "{e}");
}
