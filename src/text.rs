//! Text built with `write!` and `writeln!` into a `String`: the writers
//! return `fmt::Result` and pass failures on with `?`, and [`build`] runs
//! one and returns its text.

use std::fmt;

/// The text `write` writes. Writing into a `String` never fails; an
/// error can only come from a `Display` implementation that returned one,
/// which is a bug, so it panics.
pub fn build(write: impl FnOnce(&mut String) -> fmt::Result) -> String {
    let mut s = String::new();
    write(&mut s).expect("a Display implementation failed while writing into a String");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fmt::Write as _;

    #[test]
    fn the_writer_s_text_is_returned() {
        let t = build(|s| {
            writeln!(s, "a {}", 1)?;
            write!(s, "b")
        });
        assert_eq!(t, "a 1\nb");
    }
}
