//! Reading CalculiX's printed output (`<job>.dat`) back: the blocks that
//! `*NODE PRINT` writes once per converged increment, and from them the
//! force history of the driven face in spp's terms.
//!
//! A block is a title line `<what> (<components>) for set <NAME> and time
//! <t>` followed by its data lines: with `TOTALS=ONLY` one line of three
//! totals (`total force (fx,fy,fz)`), otherwise one line per node, the node
//! number and three values (`displacements (vx,vy,vz)`). Numbers are Fortran
//! E format; a three-digit exponent drops the `E` (`0.1234-100`).
//!
//! The history: u = u_y of the one node of set `DRIVER` (the driver
//! displacement, mm), shear force F_s = RF_y and normal force F_n = -RF_z of
//! set `TOP_DRIVEN` (N), as in spp's result file (`docs/results.md`).

use std::collections::BTreeMap;

/// One printed block.
#[derive(Clone, Debug, PartialEq)]
pub struct DatBlock {
    /// What was printed, e.g. `total force` or `displacements`.
    pub what: String,
    /// The node set (upper case, as CalculiX prints it).
    pub set: String,
    /// Total time at the end of the increment.
    pub time: f64,
    /// Data lines, each its numbers (a node line starts with the node id).
    pub rows: Vec<Vec<f64>>,
}

/// Why a `.dat` file could not be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DatError {
    #[error("line {line}: cannot read {text:?} as a number")]
    Number { line: usize, text: String },
    #[error("line {line}: block title without a time: {text:?}")]
    Title { line: usize, text: String },
    #[error("no {what} block for set {set} in the file")]
    Missing { what: &'static str, set: String },
    #[error("at time {time} the {what} block of set {set} has no three values")]
    Short {
        what: &'static str,
        set: String,
        time: f64,
    },
}

/// Parses a Fortran E-format number, also `0.1234-100` (exponent < -99).
pub fn fortran_f64(s: &str) -> Option<f64> {
    if let Ok(v) = s.parse() {
        return Some(v);
    }
    let at = s.rfind(['+', '-']).filter(|&i| i > 0)?;
    format!("{}E{}", &s[..at], &s[at..]).parse().ok()
}

/// Every block of `text`, in file order.
pub fn parse_dat(text: &str) -> Result<Vec<DatBlock>, DatError> {
    let mut blocks: Vec<DatBlock> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if let Some((head, rest)) = t.split_once(" for set ") {
            let (set, time) = rest
                .split_once(" and time")
                .ok_or_else(|| DatError::Title {
                    line: i + 1,
                    text: t.to_string(),
                })?;
            let time = fortran_f64(time.trim()).ok_or_else(|| DatError::Number {
                line: i + 1,
                text: time.trim().to_string(),
            })?;
            let what = head.split(" (").next().unwrap_or(head).trim().to_string();
            blocks.push(DatBlock {
                what,
                set: set.trim().to_string(),
                time,
                rows: Vec::new(),
            });
            continue;
        }
        let Some(block) = blocks.last_mut() else {
            continue; // text before the first block (headings)
        };
        let row: Option<Vec<f64>> = t.split_whitespace().map(fortran_f64).collect();
        match row {
            Some(row) => block.rows.push(row),
            // A line that is not numbers ends the block (other output).
            None => {
                if block.rows.is_empty() {
                    return Err(DatError::Number {
                        line: i + 1,
                        text: t.to_string(),
                    });
                }
            }
        }
    }
    Ok(blocks)
}

/// The peer code's force history of the driven face, one entry per
/// converged increment (time order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PeerHistory {
    pub time: Vec<f64>,
    /// Driver displacement u (mm).
    pub u: Vec<f64>,
    /// F_s = RF_y of the driven face (N).
    pub shear_force: Vec<f64>,
    /// F_n = -RF_z of the driven face (N).
    pub normal_force: Vec<f64>,
    /// Total reaction of the fixed face (N), where printed: equilibrium
    /// check (quasi-static: minus the driven face's).
    pub fixed_reaction: Vec<[f64; 3]>,
}

/// What one increment printed: time, RF totals of the driven and the fixed
/// set, u_y of the driver node.
#[derive(Clone, Copy, Default)]
struct Printed {
    time: f64,
    driven: Option<[f64; 3]>,
    fixed: Option<[f64; 3]>,
    u: Option<f64>,
}

fn three(values: &[f64]) -> Option<[f64; 3]> {
    let n = values.len();
    (n >= 3).then(|| [values[n - 3], values[n - 2], values[n - 1]])
}

/// The history from the blocks of a deck written by `spp export-inp`:
/// totals of `driven` and `fixed`, displacement of the node of `driver`.
pub fn peer_history(
    blocks: &[DatBlock],
    driven: &str,
    fixed: &str,
    driver: &str,
) -> Result<PeerHistory, DatError> {
    // Keyed by the time's bits: one entry per printed increment.
    let mut by_time: BTreeMap<u64, Printed> = BTreeMap::new();
    for b in blocks {
        let entry = by_time.entry(b.time.to_bits()).or_insert(Printed {
            time: b.time,
            ..Printed::default()
        });
        let first = b.rows.first().map(|r| r.as_slice()).unwrap_or(&[]);
        let short = |what| DatError::Short {
            what,
            set: b.set.clone(),
            time: b.time,
        };
        if b.what == "total force" && b.set == driven {
            entry.driven = Some(three(first).ok_or_else(|| short("total force"))?);
        } else if b.what == "total force" && b.set == fixed {
            entry.fixed = Some(three(first).ok_or_else(|| short("total force"))?);
        } else if b.what == "displacements" && b.set == driver {
            entry.u = Some(three(first).ok_or_else(|| short("displacements"))?[1]);
        }
    }
    let mut h = PeerHistory::default();
    for p in by_time.into_values() {
        let (Some(rf), Some(u)) = (p.driven, p.u) else {
            continue;
        };
        h.time.push(p.time);
        h.u.push(u);
        h.shear_force.push(rf[1]);
        h.normal_force.push(-rf[2]);
        if let Some(f) = p.fixed {
            h.fixed_reaction.push(f);
        }
    }
    if h.u.is_empty() {
        let missing = if blocks
            .iter()
            .any(|b| b.what == "total force" && b.set == driven)
        {
            ("displacements", driver)
        } else {
            ("total force", driven)
        };
        return Err(DatError::Missing {
            what: missing.0,
            set: missing.1.to_string(),
        });
    }
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two increments as CalculiX 2.20 prints them for a deck of
    /// `spp export-inp` (copied layout, made-up values).
    const SAMPLE: &str = "
 total force (fx,fy,fz) for set TOP_DRIVEN and time  0.5000000E+00

       -1.070650E-17  1.678701E-02 -6.714691E-03

 total force (fx,fy,fz) for set BOTTOM_FIXED and time  0.5000000E+00

        5.963112E-18 -1.678701E-02  6.714691E-03

 displacements (vx,vy,vz) for set DRIVER and time  0.5000000E+00

      1257  0.000000E+00  1.500000E-01  0.000000E+00

 total force (fx,fy,fz) for set TOP_DRIVEN and time  0.1000000E+01

        2.0E-03  3.5E-02  0.1234-100

 total force (fx,fy,fz) for set BOTTOM_FIXED and time  0.1000000E+01

       -2.0E-03 -3.5E-02  1.0E-02

 displacements (vx,vy,vz) for set DRIVER and time  0.1000000E+01

      1257  0.000000E+00  3.000000E-01  0.000000E+00
";

    #[test]
    fn fortran_numbers_with_and_without_the_exponent_letter() {
        assert_eq!(fortran_f64("0.1000000E+01"), Some(1.0));
        assert_eq!(fortran_f64("-6.714691E-03"), Some(-6.714691e-3));
        assert_eq!(fortran_f64("0.1234-100"), Some(0.1234e-100));
        assert_eq!(fortran_f64("-0.5+101"), Some(-0.5e101));
        assert_eq!(fortran_f64("abc"), None);
        assert_eq!(fortran_f64("-"), None);
    }

    #[test]
    fn blocks_and_the_driven_face_history() {
        let blocks = parse_dat(SAMPLE).unwrap();
        assert_eq!(blocks.len(), 6);
        assert_eq!(blocks[0].what, "total force");
        assert_eq!(blocks[0].set, "TOP_DRIVEN");
        assert_eq!(blocks[2].what, "displacements");
        assert_eq!(blocks[2].rows, vec![vec![1257.0, 0.0, 0.15, 0.0]]);
        let h = peer_history(&blocks, "TOP_DRIVEN", "BOTTOM_FIXED", "DRIVER").unwrap();
        assert_eq!(h.time, vec![0.5, 1.0]);
        assert_eq!(h.u, vec![0.15, 0.3]);
        assert_eq!(h.shear_force, vec![1.678701e-2, 3.5e-2]);
        assert_eq!(h.normal_force, vec![6.714691e-3, -0.1234e-100]);
        assert_eq!(h.fixed_reaction[1], [-2.0e-3, -3.5e-2, 1.0e-2]);
    }

    #[test]
    fn missing_sets_and_bad_numbers_are_named() {
        let blocks = parse_dat(SAMPLE).unwrap();
        let e = peer_history(&blocks, "TOP", "BOTTOM_FIXED", "DRIVER").unwrap_err();
        assert_eq!(
            e.to_string(),
            "no total force block for set TOP in the file"
        );
        let e = peer_history(&blocks, "TOP_DRIVEN", "BOTTOM_FIXED", "NODE").unwrap_err();
        assert!(
            e.to_string().contains("displacements block for set NODE"),
            "{e}"
        );
        let bad = " total force (fx,fy,fz) for set A and time  0.1x\n";
        assert!(matches!(
            parse_dat(bad),
            Err(DatError::Number { line: 1, .. })
        ));
    }
}
