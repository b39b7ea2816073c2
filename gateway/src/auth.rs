//! The operator token: where it comes from, where it is kept, and how it is checked.
//!
//! The token is compared in constant time so its value cannot be guessed byte by byte from
//! response times.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use rand::Rng;
use subtle::ConstantTimeEq;

/// File in the data directory holding a generated token.
pub const TOKEN_FILE: &str = "token";

/// The token in force and where it came from.
pub struct Token {
    pub value: String,
    /// True when it was generated at this start (so it should be shown to the operator).
    pub generated: bool,
    pub path: PathBuf,
}

/// The token from `--token`/`KELPIE_TOKEN`, else the one kept in `data_dir`, else a new one
/// written there with mode 0600.
pub fn load_or_create_token(given: Option<String>, data_dir: &Path) -> anyhow::Result<Token> {
    let path = data_dir.join(TOKEN_FILE);
    if let Some(value) = given.filter(|v| !v.trim().is_empty()) {
        return Ok(Token {
            value: value.trim().to_string(),
            generated: false,
            path,
        });
    }
    if let Ok(existing) = std::fs::read_to_string(&path) {
        let value = existing.trim().to_string();
        if !value.is_empty() {
            return Ok(Token {
                value,
                generated: false,
                path,
            });
        }
    }
    let value: String = {
        let mut rng = rand::rng();
        (0..32)
            .map(|_| format!("{:x}", rng.random_range(0..16u8)))
            .collect()
    };
    write_private(&path, &value)
        .with_context(|| format!("writing the token to {}", path.display()))?;
    Ok(Token {
        value,
        generated: true,
        path,
    })
}

fn write_private(path: &Path, value: &str) -> std::io::Result<()> {
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create(true).truncate(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.mode(0o600);
    }
    let mut file = options.open(path)?;
    file.write_all(value.as_bytes())?;
    file.write_all(b"\n")?;
    file.sync_all()
}

/// Whether an `Authorization` header value carries `expected` as a bearer token.
pub fn bearer_matches(header: Option<&str>, expected: &str) -> bool {
    let Some(given) = header.and_then(|h| h.strip_prefix("Bearer ")) else {
        return false;
    };
    given.trim().as_bytes().ct_eq(expected.as_bytes()).into()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_token_is_kept_private_and_reused() {
        let dir = std::env::temp_dir().join(format!("kelpie-token-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let first = load_or_create_token(None, &dir).expect("token");
        assert!(first.generated);
        assert_eq!(first.value.len(), 32);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&first.path)
                .expect("file")
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o600);
        }
        let second = load_or_create_token(None, &dir).expect("token");
        assert!(!second.generated);
        assert_eq!(second.value, first.value);
        let given = load_or_create_token(Some("s3cret".into()), &dir).expect("token");
        assert_eq!(given.value, "s3cret");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn only_the_exact_bearer_token_matches() {
        assert!(bearer_matches(Some("Bearer abc"), "abc"));
        assert!(!bearer_matches(Some("Bearer abd"), "abc"));
        assert!(!bearer_matches(Some("Bearer ab"), "abc"));
        assert!(!bearer_matches(Some("abc"), "abc"));
        assert!(!bearer_matches(None, "abc"));
    }
}
