//! What keeps the server the user's own: a random token on every request, the Host and
//! Origin headers checked against the addresses the server was started on (no DNS
//! rebinding, no cross-site use), and file names confined to the scene's folder.

use std::net::SocketAddr;
use std::path::{Component, Path, PathBuf};

use crate::error::{bad, Error, Result};

/// Bytes of randomness in a token (128 bits, from the operating system's generator).
const TOKEN_BYTES: usize = 16;

/// The secret a client must present: 32 lowercase hex digits.
#[derive(Clone, PartialEq, Eq)]
pub struct Token(String);

impl Token {
    /// A fresh token from the operating system's random number generator.
    pub fn random() -> Result<Token> {
        let mut bytes = [0u8; TOKEN_BYTES];
        getrandom::fill(&mut bytes)
            .map_err(|e| Error::Failed(format!("the system's random number generator: {e}")))?;
        Ok(Token(bytes.iter().map(|b| format!("{b:02x}")).collect()))
    }

    /// The token's text, for the URL.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Whether `candidate` is the token, in time independent of where they differ.
    pub fn matches(&self, candidate: &str) -> bool {
        let (a, b) = (self.0.as_bytes(), candidate.as_bytes());
        a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
    }
}

impl std::fmt::Debug for Token {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Token(…)")
    }
}

/// The Host values the server answers to: `127.0.0.1:PORT`, `localhost:PORT`, `[::1]:PORT`
/// on loopback, and the bound address with `--bind`.
#[derive(Clone, Debug)]
pub struct Hosts {
    allowed: Vec<String>,
}

impl Hosts {
    /// The hosts of a server listening on `addr`.
    pub fn for_address(addr: SocketAddr) -> Hosts {
        let port = addr.port();
        let mut allowed = vec![
            format!("127.0.0.1:{port}"),
            format!("localhost:{port}"),
            format!("[::1]:{port}"),
        ];
        if !addr.ip().is_loopback() && !addr.ip().is_unspecified() {
            allowed.push(addr.to_string());
        }
        Hosts { allowed }
    }

    /// Whether a `Host` header names this server (a rebinding attacker's name does not).
    pub fn host_ok(&self, host: Option<&str>) -> bool {
        host.is_some_and(|h| self.allowed.iter().any(|a| a.eq_ignore_ascii_case(h)))
    }

    /// Whether an `Origin` header is this server's page. Absent: a same-origin GET of a
    /// browser or a command-line client; `required` refuses that (WebSockets).
    pub fn origin_ok(&self, origin: Option<&str>, required: bool) -> bool {
        match origin {
            None => !required,
            Some(o) => self
                .allowed
                .iter()
                .any(|a| o.eq_ignore_ascii_case(&format!("http://{a}"))),
        }
    }
}

/// `name`, a path relative to `base` from a client, resolved inside `base`: no absolute
/// paths, no `..`, and after following links still under `base` (so no symlink out).
/// Returns the canonical path of an existing regular file and the name relative to `base`.
pub fn resolve_under(base: &Path, name: &str) -> Result<(PathBuf, String)> {
    const MAX_NAME: usize = 512;
    if name.is_empty() || name.len() > MAX_NAME || name.contains('\0') || name.contains('\\') {
        return Err(bad(format!("file name '{}' is not allowed", short(name))));
    }
    let path = Path::new(name);
    if !path.components().all(|c| matches!(c, Component::Normal(_))) {
        return Err(bad(format!(
            "file name '{}' must be a plain path inside the scene's folder (no '..', no absolute path)",
            short(name)
        )));
    }
    let base = base
        .canonicalize()
        .map_err(|e| Error::Failed(format!("{}: {e}", base.display())))?;
    let full = base
        .join(path)
        .canonicalize()
        .map_err(|_| bad(format!("file '{}' does not exist", short(name))))?;
    if !full.starts_with(&base) {
        return Err(bad(format!(
            "file '{}' leads outside the scene's folder",
            short(name)
        )));
    }
    if !full.is_file() {
        return Err(bad(format!("'{}' is not a regular file", short(name))));
    }
    Ok((full, name.to_string()))
}

/// The first 80 characters of a client's text, for an error message.
fn short(text: &str) -> String {
    text.chars().take(80).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_are_random_and_compared_whole() {
        let (a, b) = (Token::random().unwrap(), Token::random().unwrap());
        assert_ne!(a, b);
        assert_eq!(a.as_str().len(), 32);
        assert!(a.matches(a.as_str()));
        assert!(!a.matches(&a.as_str()[..31]));
        assert!(!a.matches(b.as_str()));
        assert!(!a.matches(""));
    }

    #[test]
    fn hosts_and_origins() {
        let hosts = Hosts::for_address("127.0.0.1:8123".parse().unwrap());
        assert!(hosts.host_ok(Some("127.0.0.1:8123")));
        assert!(hosts.host_ok(Some("localhost:8123")));
        assert!(!hosts.host_ok(Some("evil.example:8123")));
        assert!(!hosts.host_ok(Some("127.0.0.1:8124")));
        assert!(!hosts.host_ok(None));
        assert!(hosts.origin_ok(Some("http://localhost:8123"), true));
        assert!(!hosts.origin_ok(Some("http://evil.example"), false));
        assert!(!hosts.origin_ok(None, true));
        assert!(hosts.origin_ok(None, false));
    }

    #[test]
    fn names_stay_in_the_folder() {
        let dir = tempfile::tempdir().unwrap();
        let base = dir.path().join("scene");
        std::fs::create_dir(&base).unwrap();
        std::fs::write(base.join("sky.hdr"), b"x").unwrap();
        std::fs::write(dir.path().join("secret.txt"), b"x").unwrap();
        assert!(resolve_under(&base, "sky.hdr").is_ok());
        for name in [
            "../secret.txt",
            "/etc/passwd",
            "a/../../secret.txt",
            "",
            ".",
        ] {
            assert!(resolve_under(&base, name).is_err(), "{name}");
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(dir.path().join("secret.txt"), base.join("link.hdr"))
                .unwrap();
            let err = resolve_under(&base, "link.hdr").unwrap_err().to_string();
            assert!(err.contains("outside"), "{err}");
        }
    }
}
