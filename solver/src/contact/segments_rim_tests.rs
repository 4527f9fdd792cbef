//! The segment plan at a state of the snap where it once went wrong: l_x 1,
//! H_c 0.8, mu 0.4, s = 0.5 (substrate element 2 mm), u = 8.0218 mm, where
//! the top pillar's rim rides over the lower pillar. One slave facet of the
//! lower pillar (nodes 1620, 1621, 1677, 1676 of that mesh) and the 13 master
//! facets of the upper pillar in its candidate ring, at their positions
//! then. The ring holds facets of the upper pillar's tip face, turned away
//! across its rim (facet 7 here: 0.3 mm off the slave facet, within 60
//! degrees of facing), whose node images on the slave facet still reach
//! into its cells: cut against them, the tangent was half or twice the
//! residual's derivative (a projection clamped three facets out), Newton
//! stagnated at 0.34 N and the run stopped in the snap at the smallest step.

use super::law::{ContactState, InterfaceLaw};
use super::search::SearchParams;
use super::surface::ContactSurface;
use super::tests::{assemble_contributions, central_difference_error};
use super::*;

/// Current coordinates (mm), nodes of the original mesh in ascending order.
const X: [[f64; 3]; 28] = [
    [-0.6678153330018677, 1.906608706159117, 4.3022851792685195],
    [-0.2237626387440194, 1.8974999166465265, 4.411875894023223],
    [-0.6927937663997948, 2.5133215559815776, 4.425914004123139],
    [-0.23128978809148948, 2.6378786200525877, 4.403771809383336],
    [0.21858641000328105, 3.5103348777881402, 4.730504439685696],
    [-0.21858962323053294, 3.5103322601757583, 4.730503802493013],
    [-0.6441117773990125, 3.455382823687902, 4.8327604733096425],
    [-1.0394198968213355, 3.3172209066372123, 5.029884998363218],
    [0.22376676209836976, 3.024329882527967, 4.38812640869586],
    [-0.22375840656358048, 3.024333121690181, 4.388127652324326],
    [-0.667817637435625, 3.0152498178375975, 4.497713124373962],
    [-1.071767411954241, 2.9187065870953575, 4.721807640944587],
    [-0.56312190663703, 1.9296234489649113, 5.068851597465382],
    [-0.9020393045155707, 1.947003418453054, 5.0604463594356925],
    [-0.5371532181525273, 2.111273271327189, 4.8858711410131175],
    [-0.8925654042639187, 2.1384146198164045, 4.866949388101659],
    [-0.5112288276200978, 2.2880577233363977, 4.750620546547304],
    [-0.8340827978848541, 2.252263408706479, 4.746618662603411],
    [-0.18571668193468774, 1.9172545999539778, 5.075680363934703],
    [-0.18120794131369705, 2.123291998447423, 4.88750104132791],
    [-0.17551155920292666, 2.3306578822607875, 4.765300335549251],
    [0.18573287640128114, 1.917279729729179, 5.075670076347954],
    [0.18118758953025002, 2.123241016494974, 4.8875580297198855],
    [0.17550130672568096, 2.3306739069791167, 4.7652554526424655],
    [0.23129969268517594, 2.2840149964762917, 4.396236756081153],
    [-0.23126678525584052, 2.28399392647533, 4.3962474446414985],
    [-0.6928053489872078, 2.408512784586737, 4.374073732227038],
    [-1.0849455492356086, 2.5187093781611143, 4.405078353155472],
];

fn pair() -> ContactPair {
    let slave = ContactSurface {
        faces: vec![[0, 1, 3, 2]],
    };
    let master = ContactSurface {
        faces: vec![
            [8, 9, 5, 4],     // 167
            [9, 10, 6, 5],    // 168
            [10, 11, 7, 6],   // 169
            [24, 25, 9, 8],   // 187
            [25, 26, 10, 9],  // 188
            [26, 27, 11, 10], // 189
            [13, 15, 14, 12], // 203
            [15, 17, 16, 14], // 204
            [12, 14, 19, 18], // 208
            [14, 16, 20, 19], // 209
            [18, 19, 22, 21], // 213
            [19, 20, 23, 22], // 214
        ],
    };
    ContactPair::new(slave, master, 0.5, 0, 1).with_integration(Integration::Segments)
}

fn params() -> ContactParams {
    ContactParams {
        law: InterfaceLaw {
            penalty_normal: 77.74086378737542,
            penalty_tangential: 77.74086378737542,
            friction_coefficient: 0.4,
            shear_strength: 0.0,
            adhesion: None,
        },
        search: SearchParams::default(),
    }
}

/// The facet of the upper pillar's tip face turned away across its rim.
const TURNED_AWAY: usize = 7;

// With the facet assignment and segment plan of this state (search and plan
// as the SPP run makes them) and anchors that put the points in slip, the
// contact tangent is the derivative of the contact residual (central
// differences, h = 1e-7 mm: relative Frobenius error < 1e-6), and no force
// goes to the facet turned away (its nodes' residual is zero).
#[test]
fn the_segment_plan_over_a_rim_keeps_the_tangent_exact() {
    let (pair, params) = (pair(), params());
    let x = X.to_vec();
    let mut assignment = Vec::new();
    assign(&pair, &x, &params, &mut assignment);
    assert_eq!(assignment[2].map(|a| a.0), Some(4), "the point of the run");
    let mut plan = Vec::new();
    plan_segments(&pair, &x, &assignment, &mut plan);
    let states: Vec<PointState> = assignment
        .iter()
        .map(|a| PointState {
            anchor: a.map(|(facet, pr)| MasterPoint {
                facet,
                xi: [pr.xi[0] + 0.03, pr.xi[1] - 0.02],
            }),
            previous: None,
            lambda_n: 0.0,
        })
        .collect();
    let eval = |x: &[[f64; 3]]| {
        let mut out = ContactAssembly::default();
        evaluate_assigned(&pair, x, &states, &params, &assignment, &plan, &mut out);
        out
    };
    let base = eval(&x);
    assert_eq!(
        base.points[2].output.state,
        ContactState::Slip,
        "the point of the run slips"
    );
    let (r, k) = assemble_contributions(&base.contributions, 3 * x.len());
    for &a in &pair.master.faces[TURNED_AWAY] {
        for i in 0..3 {
            assert_eq!(r[3 * a + i], 0.0, "force on the facet turned away");
        }
    }
    let e = central_difference_error(&x, &k, 1e-7, |xp| {
        assemble_contributions(&eval(xp).contributions, 3 * x.len()).0
    });
    eprintln!("segment plan over a rim: tangent error {e:.2e}");
    assert!(e < 1e-6, "tangent error {e:.2e}");
}
