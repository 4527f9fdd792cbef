//! Ids in request paths.

use super::{ApiError, ErrorCode};

/// Parses an `{id}` path segment: digits only, no sign, no leading zero
/// (`+1` and `01` are not names of job 1); anything else names nothing.
pub(crate) fn parse_id(kind: &str, raw: &str) -> Result<i64, ApiError> {
    let canonical = !raw.is_empty()
        && raw.bytes().all(|b| b.is_ascii_digit())
        && (raw == "0" || !raw.starts_with('0'));
    canonical
        .then(|| raw.parse().ok())
        .flatten()
        .ok_or_else(|| {
            ApiError::not_found(
                ErrorCode::NotFound,
                format!("there is no {kind} {raw:?}: {kind} ids are positive integers"),
            )
        })
}

#[cfg(test)]
mod tests {
    #[test]
    fn ids_are_canonical_integers() {
        assert_eq!(super::parse_id("job", "12").unwrap(), 12);
        for bad in [
            "+1",
            "01",
            "-1",
            "1.0",
            "",
            " 1",
            "1e3",
            "99999999999999999999",
        ] {
            assert!(super::parse_id("job", bad).is_err(), "{bad:?}");
        }
    }
}
