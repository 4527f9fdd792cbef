//! Sweep specs: a base parameter set plus `grid` (Cartesian product of
//! lists), `zip` (lists varied together) and `cases` (explicit overrides),
//! expanded into one [`JobParams`] per job and checked field by field.
//!
//! Job `k` of a sweep is `defaults <- base <- case <- zip[i] <- grid combo`
//! for case in `cases` (or one empty case), then zip index `i`, then the
//! grid combinations with the last grid field (in name order) varying
//! fastest. A field may appear in at most one of `grid`, `zip` and the
//! cases, so no override is silent.

use crate::params::JobParams;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use sha2::{Digest, Sha256};
use spp_solver::spp::MAX_INCREMENT;
use std::collections::BTreeMap;
use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, Schema, Type};
use utoipa::openapi::RefOr;
use utoipa::{PartialSchema, ToSchema};

/// Identifies the solver build in content hashes: the crate version and
/// the git commit it was built from.
pub const SOLVER_VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "+", env!("SPP_GIT_COMMIT"));

/// `sha256(canonical params JSON, "\n", solver version)`, hex: jobs with
/// equal hashes have the same result.
pub fn content_hash(params: &JobParams) -> String {
    let mut h = Sha256::new();
    h.update(params.to_json().as_bytes());
    h.update(b"\n");
    h.update(SOLVER_VERSION.as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The body of `POST /v1/sweeps`: jobs = cases x zip x grid, each
/// `defaults <- base <- case <- zip[i] <- grid combination`.
#[derive(Clone, Debug, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Not empty, at most 200 characters, no control characters (else 422
    /// `invalid_name`).
    #[schema(max_length = 200)]
    pub name: String,
    /// The parameters every job starts from.
    #[serde(default)]
    #[schema(value_type = JobParams)]
    pub base: Map<String, Value>,
    /// Cartesian product of the lists (the last name in alphabetical order
    /// varies fastest).
    #[serde(default)]
    #[schema(schema_with = varied)]
    pub grid: BTreeMap<String, Vec<Value>>,
    /// Lists of equal length varied together.
    #[serde(default)]
    #[schema(schema_with = varied)]
    pub zip: BTreeMap<String, Vec<Value>>,
    /// Explicit overrides of `base`, one set of jobs each.
    #[serde(default)]
    #[schema(value_type = Vec<JobParams>)]
    pub cases: Vec<Map<String, Value>>,
}

/// The schema of `grid` and `zip`: lists of at least one value, keyed by
/// the names of [`JobParams`] (read from its own schema, so the two cannot
/// drift apart).
fn varied() -> Schema {
    let names: Vec<String> = match JobParams::schema() {
        RefOr::T(Schema::Object(o)) => o.properties.keys().cloned().collect(),
        _ => Vec::new(),
    };
    let values = ArrayBuilder::new()
        .items(Value::schema())
        .min_items(Some(1))
        .build();
    let name = ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some(names));
    ObjectBuilder::new()
        .additional_properties(Some(Schema::Array(values)))
        .property_names(Some(name))
        .build()
        .into()
}

/// One offending field of one job (the first job it occurs in).
#[derive(Clone, Debug, PartialEq, Serialize, ToSchema)]
pub struct ParamError {
    /// Index of the job in the sweep (0-based).
    pub job: usize,
    pub field: String,
    /// The value given.
    pub value: Value,
    /// The allowed range.
    pub allowed: String,
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpecError {
    #[error("unknown parameter `{field}` in {location}; known parameters: {known}")]
    UnknownField {
        field: String,
        location: String,
        known: String,
    },
    #[error("{location} `{field}` is an empty list: a sweep over no values has no jobs")]
    EmptyList { field: String, location: String },
    #[error("zip lists must have equal lengths, got {lengths:?}")]
    ZipLengths { lengths: BTreeMap<String, usize> },
    #[error("parameter `{field}` is set in both {first} and {second}; set it in one place")]
    Overlap {
        field: String,
        first: String,
        second: String,
    },
    #[error("the sweep has {count} jobs, more than the limit of {max}")]
    TooMany { count: u64, max: usize },
    #[error("{} job parameter(s) are invalid", errors.len())]
    Invalid { errors: Vec<ParamError> },
    #[error("the sweep name {reason}")]
    BadName { reason: String },
}

/// Longest sweep name, in characters.
pub const MAX_NAME_CHARS: usize = 200;

/// Why `name` cannot name a sweep: empty, too long, or holding a control
/// character (names go into HDF5 attributes, where a NUL ends the string,
/// and into SVG titles, where most control characters are not XML).
pub fn name_problem(name: &str) -> Option<String> {
    if name.trim().is_empty() {
        Some("is empty".into())
    } else if name.chars().count() > MAX_NAME_CHARS {
        Some(format!("is longer than {MAX_NAME_CHARS} characters"))
    } else {
        name.chars()
            .find(|c| c.is_control())
            .map(|c| format!("holds the control character U+{:04X}", c as u32))
    }
}

/// Errors reported per request at most; the rest are dropped.
const MAX_REPORTED: usize = 50;

fn known_fields() -> Map<String, Value> {
    match serde_json::to_value(JobParams::default()) {
        Ok(Value::Object(mut m)) => {
            // Left out of the JSON at their defaults (see
            // `JobParams::stop_at_snap` and `JobParams::max_increment`).
            m.insert("stop_at_snap".into(), Value::Bool(false));
            m.insert("max_increment".into(), MAX_INCREMENT.into());
            m
        }
        _ => unreachable!("JobParams serializes to an object"),
    }
}

fn describe(default: &Value) -> &'static str {
    match default {
        Value::Bool(_) => "true or false",
        Value::Null => "a number or null",
        _ => "a number",
    }
}

impl SweepSpec {
    /// Number of jobs the spec expands to (saturating).
    pub fn count(&self) -> u64 {
        let zip_len = self.zip.values().map(Vec::len).max().unwrap_or(1) as u64;
        let cases = self.cases.len().max(1) as u64;
        self.grid
            .values()
            .fold(cases.saturating_mul(zip_len), |n, l| {
                n.saturating_mul(l.len() as u64)
            })
    }

    fn check_shape(&self, known: &Map<String, Value>) -> Result<(), SpecError> {
        let unknown = |field: &String, location: String| SpecError::UnknownField {
            field: field.clone(),
            location,
            known: known.keys().cloned().collect::<Vec<_>>().join(", "),
        };
        let mut owner: BTreeMap<&String, String> = BTreeMap::new();
        for k in self.base.keys() {
            if !known.contains_key(k) {
                return Err(unknown(k, "base".into()));
            }
        }
        let lists = [("grid", &self.grid), ("zip", &self.zip)];
        for (location, lists) in lists {
            for (k, l) in lists {
                if !known.contains_key(k) {
                    return Err(unknown(k, location.into()));
                }
                if l.is_empty() {
                    return Err(SpecError::EmptyList {
                        field: k.clone(),
                        location: location.into(),
                    });
                }
                if let Some(first) = owner.insert(k, location.into()) {
                    return Err(SpecError::Overlap {
                        field: k.clone(),
                        first,
                        second: location.into(),
                    });
                }
            }
        }
        let lengths: BTreeMap<String, usize> =
            self.zip.iter().map(|(k, l)| (k.clone(), l.len())).collect();
        if lengths
            .values()
            .any(|&n| Some(&n) != lengths.values().next())
        {
            return Err(SpecError::ZipLengths { lengths });
        }
        for (i, case) in self.cases.iter().enumerate() {
            for k in case.keys() {
                if !known.contains_key(k) {
                    return Err(unknown(k, format!("cases[{i}]")));
                }
                if let Some(first) = owner.get(k).filter(|o| !o.starts_with("cases")) {
                    return Err(SpecError::Overlap {
                        field: k.clone(),
                        first: first.clone(),
                        second: format!("cases[{i}]"),
                    });
                }
            }
        }
        Ok(())
    }

    /// The sweep's jobs, in order; every field of every job checked.
    pub fn expand(&self, max_jobs: usize) -> Result<Vec<JobParams>, SpecError> {
        if let Some(reason) = name_problem(&self.name) {
            return Err(SpecError::BadName { reason });
        }
        let known = known_fields();
        self.check_shape(&known)?;
        let count = self.count();
        if count > max_jobs as u64 {
            return Err(SpecError::TooMany {
                count,
                max: max_jobs,
            });
        }
        let empty = Map::new();
        let cases: Vec<&Map<String, Value>> = if self.cases.is_empty() {
            vec![&empty]
        } else {
            self.cases.iter().collect()
        };
        let zip_len = self.zip.values().map(Vec::len).max().unwrap_or(1);
        let grid: Vec<(&String, &Vec<Value>)> = self.grid.iter().collect();
        let n_grid: usize = grid.iter().map(|(_, l)| l.len()).product();
        let mut jobs = Vec::with_capacity(count as usize);
        let mut errors: Vec<ParamError> = Vec::new();
        for case in cases {
            for i in 0..zip_len {
                for mut g in 0..n_grid {
                    let mut job = known.clone();
                    job.extend(self.base.clone());
                    job.extend(case.clone());
                    job.extend(self.zip.iter().map(|(k, l)| (k.clone(), l[i].clone())));
                    let mut combo = Vec::with_capacity(grid.len());
                    for (k, l) in grid.iter().rev() {
                        combo.push(((*k).clone(), l[g % l.len()].clone()));
                        g /= l.len();
                    }
                    job.extend(combo);
                    match parse_job(&known, job, jobs.len()) {
                        Ok(p) => jobs.push(p),
                        Err(mut e) => {
                            jobs.push(JobParams::default());
                            for e in e.drain(..) {
                                let seen = errors
                                    .iter()
                                    .any(|o| o.field == e.field && o.value == e.value);
                                if !seen && errors.len() < MAX_REPORTED {
                                    errors.push(e);
                                }
                            }
                        }
                    }
                }
            }
        }
        if errors.is_empty() {
            Ok(jobs)
        } else {
            Err(SpecError::Invalid { errors })
        }
    }
}

/// One job from its merged JSON object: types first (naming the field that
/// does not deserialize), then the ranges of [`JobParams::validate`].
fn parse_job(
    known: &Map<String, Value>,
    job: Map<String, Value>,
    index: usize,
) -> Result<JobParams, Vec<ParamError>> {
    let params = match serde_json::from_value::<JobParams>(Value::Object(job.clone())) {
        Ok(p) => p.normalized(),
        Err(_) => {
            let bad = job.iter().filter(|(k, v)| {
                let mut one = known.clone();
                one.insert((*k).clone(), (*v).clone());
                serde_json::from_value::<JobParams>(Value::Object(one)).is_err()
            });
            return Err(bad
                .map(|(k, v)| ParamError {
                    job: index,
                    field: k.clone(),
                    value: v.clone(),
                    allowed: describe(&known[k]).into(),
                })
                .collect());
        }
    };
    params
        .validate()
        .map(|()| params.clone())
        .map_err(|errors| {
            errors
                .into_iter()
                .map(|e| ParamError {
                    job: index,
                    field: e.field.into(),
                    value: job.get(e.field).cloned().unwrap_or(Value::Null),
                    allowed: e.allowed,
                })
                .collect()
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn spec(v: Value) -> SweepSpec {
        serde_json::from_value(v).unwrap()
    }

    #[test]
    fn grid_zip_and_cases_multiply_in_order() {
        let s = spec(json!({
            "name": "t", "base": {"mesh_size": 1.0},
            "grid": {"hc": [1.8, 2.8], "lx": [1.0, 0.5]},
            "zip": {"mu": [0.4, 0.5], "speed": [0.1, 0.2]},
            "cases": [{"u_max": 0.1}, {"u_max": 0.2}]
        }));
        let jobs = s.expand(1000).unwrap();
        assert_eq!(jobs.len(), 16);
        assert_eq!(s.count(), 16);
        // Last grid field in name order (lx) varies fastest.
        assert_eq!((jobs[0].hc, jobs[0].lx), (1.8, 1.0));
        assert_eq!((jobs[1].hc, jobs[1].lx), (1.8, 0.5));
        assert_eq!((jobs[2].hc, jobs[2].lx), (2.8, 1.0));
        assert_eq!((jobs[4].mu, jobs[4].speed), (0.5, 0.2));
        assert_eq!(jobs[8].u_max, Some(0.2));
        assert!(jobs.iter().all(|j| j.mesh_size == 1.0));
    }

    #[test]
    fn bad_ranges_name_the_field_value_and_range_once() {
        let s = spec(json!({"name": "t", "grid": {"hc": [2.8, 9.0], "mu": [0.1, 0.2]}}));
        let Err(SpecError::Invalid { errors }) = s.expand(1000) else {
            panic!("expected invalid")
        };
        assert_eq!(errors.len(), 1, "{errors:?}");
        assert_eq!(errors[0].field, "hc");
        assert_eq!(errors[0].value, json!(9.0));
        assert!(
            errors[0].allowed.contains("(0, 4.8]"),
            "{}",
            errors[0].allowed
        );
    }

    #[test]
    fn wrong_types_name_the_field() {
        let s = spec(json!({"name": "t", "base": {"lx": "one", "tip_contact": 3}}));
        let Err(SpecError::Invalid { errors }) = s.expand(10) else {
            panic!()
        };
        let fields: Vec<&str> = errors.iter().map(|e| e.field.as_str()).collect();
        assert_eq!(fields, ["lx", "tip_contact"]);
        assert_eq!(errors[0].allowed, "a number");
    }

    #[test]
    fn shape_errors() {
        let e = |v| spec(v).expand(10).unwrap_err();
        assert!(
            matches!(e(json!({"name": "t", "base": {"hcc": 1}})), SpecError::UnknownField { field, .. } if field == "hcc")
        );
        assert!(matches!(
            e(json!({"name": "t", "grid": {"hc": []}})),
            SpecError::EmptyList { .. }
        ));
        assert!(matches!(
            e(json!({"name": "t", "zip": {"hc": [1, 2], "lx": [1]}})),
            SpecError::ZipLengths { .. }
        ));
        assert!(matches!(
            e(json!({"name": "t", "zip": {"hc": [1]}, "grid": {"hc": [1]}})),
            SpecError::Overlap { .. }
        ));
        assert!(matches!(
            e(json!({"name": "t", "grid": {"hc": [1]}, "cases": [{"hc": 2}]})),
            SpecError::Overlap { .. }
        ));
        assert!(matches!(
            e(json!({"name": "t", "grid": {"hc": [1, 2, 3, 4], "lx": [1, 0.5, 0.25]}})),
            SpecError::TooMany { count: 12, max: 10 }
        ));
        for bad in [
            "",
            "  ",
            "a\u{0}b",
            "tab\there",
            "esc\u{1b}[31m",
            "del\u{7f}",
        ] {
            assert!(
                matches!(e(json!({"name": bad})), SpecError::BadName { .. }),
                "{bad:?}"
            );
        }
        assert!(matches!(
            e(json!({"name": "x".repeat(201)})),
            SpecError::BadName { .. }
        ));
        assert!(spec(json!({"name": "Ünïcode ok, <&> too"}))
            .expand(1)
            .is_ok());
    }

    #[test]
    fn negative_zero_jobs_are_the_jobs_of_zero() {
        let a = spec(json!({"name": "t", "base": {"mu": -0.0}}))
            .expand(1)
            .unwrap();
        let b = spec(json!({"name": "t", "base": {"mu": 0}}))
            .expand(1)
            .unwrap();
        assert_eq!(content_hash(&a[0]), content_hash(&b[0]));
    }

    #[test]
    fn content_hash_follows_the_parameters() {
        let a = JobParams::default();
        let b = JobParams {
            hc: 1.8,
            ..a.clone()
        };
        assert_eq!(content_hash(&a), content_hash(&a.clone()));
        assert_ne!(content_hash(&a), content_hash(&b));
        assert_eq!(content_hash(&a).len(), 64);
    }
}
