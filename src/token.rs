//! Bearer tokens of the API: the worker token (every `/v1/worker/` call)
//! and the optional API token (every other route). A token is 32 random
//! bytes as 64 hex digits, kept in a file readable by its owner alone.

use std::fs::OpenOptions;
use std::io::Write;
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};

/// A secret compared in constant time.
#[derive(Clone)]
pub struct Token(String);

impl std::fmt::Debug for Token {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Token(..)")
    }
}

#[derive(Debug, thiserror::Error)]
pub enum TokenError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: a token file holds one line of at least {MIN_LEN} visible characters (it has {len})", path.display())]
    TooShort { path: PathBuf, len: usize },
    #[error("{}: the file is readable by other users (mode {mode:o}); `chmod 600` it", path.display())]
    Exposed { path: PathBuf, mode: u32 },
    #[error("no randomness from the operating system: {0}")]
    Random(String),
}

/// Shortest token accepted from a file.
pub const MIN_LEN: usize = 16;

impl Token {
    /// A fresh random token.
    pub fn random() -> Result<Token, TokenError> {
        let mut bytes = [0u8; 32];
        getrandom::fill(&mut bytes).map_err(|e| TokenError::Random(e.to_string()))?;
        Ok(Token(bytes.iter().map(|b| format!("{b:02x}")).collect()))
    }

    /// Wraps a token given as text (for example from an environment
    /// variable); surrounding white space is dropped.
    pub fn from_text(text: &str) -> Option<Token> {
        let t = text.trim();
        (t.len() >= MIN_LEN && t.chars().all(|c| c.is_ascii_graphic())).then(|| Token(t.into()))
    }

    /// Reads a token file; refuses one that others can read.
    pub fn read(path: &Path) -> Result<Token, TokenError> {
        let io = |source| TokenError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mode = std::fs::metadata(path).map_err(io)?.permissions().mode();
        if mode & 0o077 != 0 {
            return Err(TokenError::Exposed {
                path: path.to_path_buf(),
                mode: mode & 0o777,
            });
        }
        let text = std::fs::read_to_string(path).map_err(io)?;
        Token::from_text(&text).ok_or(TokenError::TooShort {
            path: path.to_path_buf(),
            len: text.trim().len(),
        })
    }

    /// Reads `path`, or creates it (mode 0600) with a random token when it
    /// does not exist.
    pub fn read_or_create(path: &Path) -> Result<Token, TokenError> {
        if path.exists() {
            return Token::read(path);
        }
        let token = Token::random()?;
        let io = |source| TokenError::Io {
            path: path.to_path_buf(),
            source,
        };
        // create_new: two servers racing on one directory cannot both win
        // (the data-directory lock makes that impossible anyway).
        let mut file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(0o600)
            .open(path)
            .map_err(io)?;
        writeln!(file, "{}", token.0).map_err(io)?;
        file.sync_all().map_err(io)?;
        Ok(token)
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Whether `offered` is this token, in time independent of where the
    /// two first differ.
    pub fn matches(&self, offered: &[u8]) -> bool {
        let mine = self.0.as_bytes();
        if mine.len() != offered.len() {
            return false;
        }
        mine.iter().zip(offered).fold(0u8, |d, (a, b)| d | (a ^ b)) == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_created_token_file_is_private_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("worker.token");
        let made = Token::read_or_create(&path).unwrap();
        assert_eq!(made.as_str().len(), 64);
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        let again = Token::read_or_create(&path).unwrap();
        assert!(again.matches(made.as_str().as_bytes()));
        assert!(!again.matches(Token::random().unwrap().as_str().as_bytes()));
        assert!(!again.matches(&made.as_str().as_bytes()[1..]));
    }

    #[test]
    fn token_files_others_can_read_or_too_short_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t");
        std::fs::write(&path, "0123456789abcdef0123\n").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).unwrap();
        assert!(matches!(
            Token::read(&path),
            Err(TokenError::Exposed { mode: 0o644, .. })
        ));
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
        assert!(Token::read(&path).is_ok());
        std::fs::write(&path, "short\n").unwrap();
        assert!(matches!(
            Token::read(&path),
            Err(TokenError::TooShort { len: 5, .. })
        ));
    }
}
