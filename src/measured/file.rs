//! Tribometer text files (SPEC 8): header lines `# key = value` (kept, any
//! keys; `lx`, `hc` in mm, `pillar_height` in mm, `radius` in mm and
//! `speed` in mm/s give the configuration), then one sample a line:
//! sliding displacement (mm), shear force (N), normal force (N), separated
//! by commas or white space. Lines starting with `#` without `=` are
//! comments; blank lines are skipped. A folder of such files is one data
//! set.

use crate::text;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Why a file or folder could not be read.
#[derive(Debug, thiserror::Error)]
pub enum MeasuredError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{file}, line {line}: {message}")]
    Line {
        file: String,
        line: usize,
        message: String,
    },
    #[error("{file}: header key `{key}` is missing (expected a line `# {key} = <value>`)")]
    MissingKey { file: String, key: &'static str },
    #[error("{file}: header `{key} = {value}` is not a number{allowed}")]
    BadValue {
        file: String,
        key: String,
        value: String,
        allowed: String,
    },
    #[error("{file}: {count} samples; at least {needed} are needed")]
    TooFew {
        file: String,
        count: usize,
        needed: usize,
    },
    #[error("{dir}: no measured files (*.txt, *.csv, *.dat) in the folder")]
    EmptyFolder { dir: PathBuf },
}

/// Fewest samples a run must have to be aligned and compared.
pub const MIN_SAMPLES: usize = 10;

/// One tribometer run.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasuredRun {
    /// File name (without folder), for reports.
    pub name: String,
    /// Every header line's key and value, sorted by key (a repeated key
    /// keeps its last value).
    pub header: BTreeMap<String, String>,
    /// Sliding displacement (mm).
    pub displacement: Vec<f64>,
    /// Shear force (N).
    pub shear: Vec<f64>,
    /// Normal force (N).
    pub normal: Vec<f64>,
}

/// A run's configuration from its header.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Configuration {
    /// Lateral overlap l_x.
    pub lx: f64,
    /// Height of contact H_c (mm).
    pub hc: f64,
    /// Pillar height L (mm).
    pub pillar_height: f64,
    /// Pillar radius R (mm).
    pub radius: f64,
    /// Sliding speed (mm/s).
    pub speed: f64,
}

impl Configuration {
    /// l_z = H_c / L.
    pub fn lz(&self) -> f64 {
        self.hc / self.pillar_height
    }

    /// A short label, `lx=0.75 hc=2.8`.
    pub fn label(&self) -> String {
        format!("lx={} hc={}", self.lx, self.hc)
    }
}

impl MeasuredRun {
    /// Parses the text of file `name`.
    pub fn parse(name: &str, text: &str) -> Result<MeasuredRun, MeasuredError> {
        let mut run = MeasuredRun {
            name: name.to_string(),
            header: BTreeMap::new(),
            displacement: Vec::new(),
            shear: Vec::new(),
            normal: Vec::new(),
        };
        let err = |line: usize, message: String| MeasuredError::Line {
            file: name.to_string(),
            line,
            message,
        };
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim();
            let number = i + 1;
            if line.is_empty() {
                continue;
            }
            if let Some(rest) = line.strip_prefix('#') {
                if let Some((k, v)) = rest.split_once('=') {
                    let key = k.trim();
                    if key.is_empty() {
                        return Err(err(number, "header line without a key before `=`".into()));
                    }
                    run.header.insert(key.to_string(), v.trim().to_string());
                }
                continue;
            }
            let fields: Vec<&str> = line
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|f| !f.is_empty())
                .collect();
            if fields.len() != 3 {
                return Err(err(
                    number,
                    format!(
                        "expected 3 numbers (displacement mm, shear force N, normal force N), \
                         found {} field(s) in `{line}`",
                        fields.len()
                    ),
                ));
            }
            let mut values = [0.0; 3];
            for (k, f) in fields.iter().enumerate() {
                values[k] = f
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        err(
                            number,
                            format!("column {} is `{f}`, not a finite number", k + 1),
                        )
                    })?;
            }
            if let Some(&last) = run.displacement.last() {
                if values[0] < last {
                    return Err(err(
                        number,
                        format!(
                            "displacement {} mm is below the previous sample's {last} mm \
                             (samples must be in sliding order)",
                            values[0]
                        ),
                    ));
                }
            }
            run.displacement.push(values[0]);
            run.shear.push(values[1]);
            run.normal.push(values[2]);
        }
        if run.displacement.len() < MIN_SAMPLES {
            return Err(MeasuredError::TooFew {
                file: name.to_string(),
                count: run.displacement.len(),
                needed: MIN_SAMPLES,
            });
        }
        run.configuration()?;
        Ok(run)
    }

    /// Reads one file.
    pub fn read(path: &Path) -> Result<MeasuredRun, MeasuredError> {
        let text = std::fs::read_to_string(path).map_err(|source| MeasuredError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        MeasuredRun::parse(&name, &text)
    }

    fn number(
        &self,
        key: &'static str,
        default: Option<f64>,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Result<f64, MeasuredError> {
        let Some(text) = self.header.get(key) else {
            return default.ok_or(MeasuredError::MissingKey {
                file: self.name.clone(),
                key,
            });
        };
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() && ok(v) => Ok(v),
            _ => Err(MeasuredError::BadValue {
                file: self.name.clone(),
                key: key.to_string(),
                value: text.clone(),
                allowed: format!(" in {allowed}"),
            }),
        }
    }

    /// The configuration: `lx` and `hc` are required; `pillar_height`
    /// (4.8 mm), `radius` (1.5 mm) and `speed` (0.05 mm/s, the paper's
    /// experiments) default when absent.
    pub fn configuration(&self) -> Result<Configuration, MeasuredError> {
        let pillar_height = self.number("pillar_height", Some(4.8), |v| v > 0.0, "(0, inf) mm")?;
        Ok(Configuration {
            lx: self.number("lx", None, |v| v > 0.0 && v <= 1.0, "(0, 1]")?,
            hc: self.number(
                "hc",
                None,
                |v| v > 0.0 && v <= pillar_height,
                "(0, pillar_height] mm",
            )?,
            pillar_height,
            radius: self.number("radius", Some(1.5), |v| v > 0.0, "(0, inf) mm")?,
            speed: self.number("speed", Some(0.05), |v| v > 0.0, "(0, inf) mm/s")?,
        })
    }

    /// The file's text: header lines, then `u, shear, normal` per line
    /// (what [`MeasuredRun::parse`] reads back).
    pub fn to_text(&self) -> String {
        text::build(|s| {
            for (k, v) in &self.header {
                writeln!(s, "# {k} = {v}")?;
            }
            for i in 0..self.displacement.len() {
                writeln!(
                    s,
                    "{:.5}, {:.6e}, {:.6e}",
                    self.displacement[i], self.shear[i], self.normal[i]
                )?;
            }
            Ok(())
        })
    }
}

/// Reads every `*.txt`, `*.csv` and `*.dat` file of `dir`, sorted by name.
pub fn read_folder(dir: &Path) -> Result<Vec<MeasuredRun>, MeasuredError> {
    let io = |source| MeasuredError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_file()
                && p.extension()
                    .is_some_and(|e| e == "txt" || e == "csv" || e == "dat")
        })
        .collect();
    paths.sort();
    if paths.is_empty() {
        return Err(MeasuredError::EmptyFolder {
            dir: dir.to_path_buf(),
        });
    }
    paths.iter().map(|p| MeasuredRun::read(p)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(n: usize) -> String {
        (0..n)
            .map(|i| format!("{} {} {}\n", 0.1 * (i + 1) as f64, 0.01 * i as f64, -0.001))
            .collect()
    }

    #[test]
    fn header_is_kept_and_both_separators_are_read() {
        let text = format!(
            "# lx = 0.75\n# hc = 2.8\n# operator = A. N. Other\n# a comment\n\n0.0, 0.0, 0.0\n\
             0.05,0.001 ,\t0.002\n{}",
            body(10)
        );
        let run = MeasuredRun::parse("a.txt", &text).unwrap();
        assert_eq!(run.header["operator"], "A. N. Other");
        assert_eq!(run.header.len(), 3);
        assert_eq!(run.displacement.len(), 12);
        assert_eq!((run.shear[1], run.normal[1]), (0.001, 0.002));
        let c = run.configuration().unwrap();
        assert_eq!(
            (c.lx, c.hc, c.pillar_height, c.speed),
            (0.75, 2.8, 4.8, 0.05)
        );
        // Round trip through the writer.
        let back = MeasuredRun::parse("a.txt", &run.to_text()).unwrap();
        assert_eq!(back.header, run.header);
        assert_eq!(back.displacement.len(), 12);
    }

    #[test]
    fn bad_files_are_named_with_their_line() {
        let e = MeasuredRun::parse("b.txt", "# lx = 1\n# hc = 2.8\n0 1 2\n0.1 x 2\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "b.txt, line 4: column 2 is `x`, not a finite number"
        );
        let e = MeasuredRun::parse("b.txt", "# lx = 1\n0 1\n").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("b.txt, line 2: expected 3 numbers"),
            "{e}"
        );
        let e = MeasuredRun::parse("b.txt", "0 1 2\n-1 1 2\n").unwrap_err();
        assert!(
            e.to_string()
                .contains("line 2: displacement -1 mm is below"),
            "{e}"
        );
        let e = MeasuredRun::parse("b.txt", &format!("# hc = 2.8\n{}", body(10))).unwrap_err();
        assert!(e.to_string().contains("header key `lx` is missing"), "{e}");
        let e = MeasuredRun::parse("b.txt", &format!("# lx = 1.2\n# hc = 2\n{}", body(10)))
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "b.txt: header `lx = 1.2` is not a number in (0, 1]"
        );
        let e = MeasuredRun::parse("b.txt", "# lx = 1\n# hc = 2\n0 0 0\n").unwrap_err();
        assert_eq!(e.to_string(), "b.txt: 1 samples; at least 10 are needed");
        let dir = tempfile::tempdir().unwrap();
        let e = read_folder(dir.path()).unwrap_err();
        assert!(e.to_string().contains("no measured files"), "{e}");
    }
}
