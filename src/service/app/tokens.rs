//! The accepted bearer tokens, kept as SHA-256 hashes and compared in constant time,
//! their store, which reads the tokens file again on `SIGHUP`, and the listener for it.

use std::path::{Path, PathBuf};
use std::sync::{Arc, RwLock};

use sha2::{Digest, Sha256};
use subtle::ConstantTimeEq;

/// Hashes of the accepted bearer tokens. Compared in constant time.
#[derive(Debug, Clone)]
pub struct Tokens(Vec<[u8; 32]>);

impl Tokens {
    /// From the tokens themselves (blank lines and `#` comments skipped).
    pub fn new<'a>(tokens: impl IntoIterator<Item = &'a str>) -> Tokens {
        Tokens(
            tokens
                .into_iter()
                .map(str::trim)
                .filter(|t| !t.is_empty() && !t.starts_with('#'))
                .map(|t| Sha256::digest(t.as_bytes()).into())
                .collect(),
        )
    }

    /// Whether there are any tokens.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Whether `token` is one of them. Every stored hash is compared (no early exit),
    /// each in constant time, so timing says nothing about which or how much matched.
    pub fn accepts(&self, token: &str) -> bool {
        let h: [u8; 32] = Sha256::digest(token.as_bytes()).into();
        let mut ok = subtle::Choice::from(0);
        for t in &self.0 {
            ok |= t.ct_eq(&h);
        }
        ok.into()
    }
}

/// Where the tokens come from: the tokens file (read again on `SIGHUP`) and the single
/// token of `SEAD_AUTH_TOKEN`, and the tokens accepted now.
#[derive(Debug)]
pub struct TokenStore {
    file: Option<PathBuf>,
    token: Option<String>,
    current: RwLock<Arc<Tokens>>,
}

impl TokenStore {
    /// The store of `file` and `token`; `None` when neither is given (authentication
    /// off). An unreadable file, or no token at all, is an error: a server asked to
    /// authenticate must not start open, nor locked.
    pub fn open(
        file: Option<PathBuf>,
        token: Option<String>,
    ) -> Result<Option<TokenStore>, String> {
        if file.is_none() && token.is_none() {
            return Ok(None);
        }
        let tokens = read(file.as_deref(), token.as_deref())?;
        Ok(Some(TokenStore {
            file,
            token,
            current: RwLock::new(Arc::new(tokens)),
        }))
    }

    /// The tokens accepted now.
    pub fn current(&self) -> Arc<Tokens> {
        self.current
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Reads the tokens file again and, if it reads and holds a token, accepts its
    /// tokens (and `SEAD_AUTH_TOKEN`'s) from the next request on: the swap is one
    /// pointer, so a request sees the old set or the new one, never a mix. Otherwise
    /// keeps the tokens in use and says why. Gives the number of tokens accepted.
    pub fn reload(&self) -> Result<usize, String> {
        let tokens = read(self.file.as_deref(), self.token.as_deref())?;
        let n = tokens.0.len();
        *self.current.write().unwrap_or_else(|e| e.into_inner()) = Arc::new(tokens);
        Ok(n)
    }

    /// The tokens file, if there is one.
    pub fn file(&self) -> Option<&Path> {
        self.file.as_deref()
    }
}

/// The tokens of `file` and `token` together; an error if the file does not read or
/// there is no token.
fn read(file: Option<&Path>, token: Option<&str>) -> Result<Tokens, String> {
    let mut all = String::new();
    if let Some(path) = file {
        all = std::fs::read_to_string(path)
            .map_err(|e| format!("reading token file {}: {e}", path.display()))?;
    }
    if let Some(t) = token {
        all.push('\n');
        all.push_str(t);
    }
    let tokens = Tokens::new(all.lines());
    if tokens.is_empty() {
        return Err("authentication is configured but no token was given".into());
    }
    Ok(tokens)
}

/// The SIGHUP stream (`None`: it could not be listened for, which was logged).
#[cfg(unix)]
pub type Hangup = Option<tokio::signal::unix::Signal>;
/// No SIGHUP off Unix.
#[cfg(not(unix))]
pub type Hangup = ();

/// Listens for SIGHUP; listening is also what keeps it from ending the process, its
/// default action.
#[cfg(unix)]
pub fn listen_for_hangup() -> Hangup {
    use tokio::signal::unix::{signal, SignalKind};
    signal(SignalKind::hangup())
        .map_err(|e| {
            tracing::warn!(error = %e, "cannot listen for SIGHUP; tokens reload only on restart")
        })
        .ok()
}

/// No SIGHUP off Unix.
#[cfg(not(unix))]
pub fn listen_for_hangup() -> Hangup {}

/// On every SIGHUP, the tokens file read again (logged; a file that does not read, or
/// holds no token, keeps the tokens in use).
pub async fn reload_on_hangup(hangup: Hangup, tokens: Option<Arc<TokenStore>>) {
    #[cfg(unix)]
    {
        let Some(mut hangup) = hangup else { return };
        while hangup.recv().await.is_some() {
            match &tokens {
                None => tracing::info!("SIGHUP: authentication is off, nothing to reload"),
                Some(store) => match store.reload() {
                    Ok(n) => tracing::info!(
                        tokens = n,
                        file = ?store.file(),
                        "SIGHUP: tokens reloaded"
                    ),
                    Err(why) => tracing::warn!(
                        %why,
                        "SIGHUP: tokens not reloaded; the tokens in use stay"
                    ),
                },
            }
        }
    }
    #[cfg(not(unix))]
    let _ = (hangup, tokens);
}
