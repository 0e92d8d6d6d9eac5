//! Who may talk to the server: loopback by default; TLS or mutual TLS (rustls)
//! and a bearer token when configured; a non-loopback address without TLS only
//! when the configuration says so explicitly.
//!
//! ```json
//! "security": {
//!   "tls": { "cert": "server.pem", "key": "server.key", "client_ca": "ca.pem" },
//!   "token_env": "CABLEBT_TOKEN",
//!   "allow_insecure_remote": false
//! }
//! ```

use std::net::SocketAddr;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use tonic::transport::{Certificate, Identity, ServerTlsConfig};
use tonic::{Request, Status};

use crate::error::ApiError;

/// The server's transport security and authentication.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SecurityConfig {
    /// TLS; plaintext HTTP/2 without it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tls: Option<TlsFiles>,
    /// The bearer token every SkillServer and reflection call must carry
    /// (`authorization: Bearer <token>`); health stays open for probes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub token: Option<String>,
    /// The name of an environment variable holding the token (instead of
    /// writing it into the file).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub token_env: Option<String>,
    /// Serve plaintext on a non-loopback address. Off: such a bind is refused.
    pub allow_insecure_remote: bool,
}

/// PEM files of the server's TLS identity, and of the CA its clients'
/// certificates must chain to (mutual TLS) if given.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TlsFiles {
    /// The server's certificate chain (PEM).
    pub cert: PathBuf,
    /// Its private key (PEM).
    pub key: PathBuf,
    /// The CA that signs client certificates (PEM): clients without one are
    /// refused.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub client_ca: Option<PathBuf>,
}

/// The security settings, read and checked for one listener.
#[derive(Debug, Clone, Default)]
pub struct Loaded {
    /// The TLS settings to serve with.
    pub tls: Option<ServerTlsConfig>,
    /// The token calls must carry.
    pub token: Option<String>,
}

fn read(field: &'static str, path: &std::path::Path) -> Result<Vec<u8>, ApiError> {
    std::fs::read(path).map_err(|e| ApiError::Config {
        field,
        problem: format!("reading {}: {e}", path.display()),
    })
}

impl SecurityConfig {
    /// Reads the files and the token, and refuses a plaintext non-loopback
    /// `address` unless `allow_insecure_remote` is set.
    pub fn load(&self, address: SocketAddr) -> Result<Loaded, ApiError> {
        if self.tls.is_none() && !address.ip().is_loopback() && !self.allow_insecure_remote {
            return Err(ApiError::Config {
                field: "security.tls",
                problem: format!(
                    "refusing to serve plaintext on the non-loopback address {address}: \
                     configure security.tls, listen on 127.0.0.1, or set \
                     security.allow_insecure_remote = true"
                ),
            });
        }
        let tls = match &self.tls {
            None => None,
            Some(files) => {
                let cert = read("security.tls.cert", &files.cert)?;
                let key = read("security.tls.key", &files.key)?;
                let mut tls = ServerTlsConfig::new().identity(Identity::from_pem(cert, key));
                if let Some(ca) = &files.client_ca {
                    let ca = read("security.tls.client_ca", ca)?;
                    tls = tls.client_ca_root(Certificate::from_pem(ca));
                }
                Some(tls)
            }
        };
        let token = match (&self.token, &self.token_env) {
            (Some(_), Some(_)) => {
                return Err(ApiError::Config {
                    field: "security.token",
                    problem: "give token or token_env, not both".into(),
                });
            }
            (Some(token), None) => Some(token.clone()),
            (None, Some(name)) => Some(std::env::var(name).map_err(|e| ApiError::Config {
                field: "security.token_env",
                problem: format!("environment variable {name}: {e}"),
            })?),
            (None, None) => None,
        };
        if token.as_deref().is_some_and(str::is_empty) {
            return Err(ApiError::Config {
                field: "security.token",
                problem: "the token is empty".into(),
            });
        }
        Ok(Loaded { tls, token })
    }
}

/// The interceptor that checks the bearer token (passes everything without one).
#[derive(Debug, Clone)]
pub struct TokenCheck {
    token: Option<String>,
}

impl TokenCheck {
    /// Checks for `token`, or nothing.
    pub fn new(token: Option<String>) -> TokenCheck {
        TokenCheck { token }
    }
}

impl tonic::service::Interceptor for TokenCheck {
    fn call(&mut self, request: Request<()>) -> Result<Request<()>, Status> {
        let Some(expected) = &self.token else {
            return Ok(request);
        };
        let given = request
            .metadata()
            .get("authorization")
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        match given {
            Some(given) if same(given.as_bytes(), expected.as_bytes()) => Ok(request),
            Some(_) => Err(Status::unauthenticated("wrong bearer token")),
            None => Err(Status::unauthenticated(
                "missing bearer token (authorization: Bearer <token>)",
            )),
        }
    }
}

/// Compares in time independent of where the bytes differ.
pub(crate) fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn addr(text: &str) -> SocketAddr {
        text.parse().unwrap()
    }

    #[test]
    fn plaintext_is_refused_off_loopback_unless_allowed() {
        let config = SecurityConfig::default();
        config.load(addr("127.0.0.1:50051")).unwrap();
        config.load(addr("[::1]:50051")).unwrap();
        let err = config.load(addr("0.0.0.0:50051")).unwrap_err().to_string();
        assert!(
            err.contains("security.tls") && err.contains("allow_insecure_remote"),
            "{err}"
        );
        let allowed = SecurityConfig {
            allow_insecure_remote: true,
            ..SecurityConfig::default()
        };
        allowed.load(addr("0.0.0.0:50051")).unwrap();
    }

    #[test]
    fn token_settings_are_checked() {
        let both = SecurityConfig {
            token: Some("a".into()),
            token_env: Some("B".into()),
            ..SecurityConfig::default()
        };
        assert!(both.load(addr("127.0.0.1:1")).is_err());
        let missing = SecurityConfig {
            token_env: Some("CABLEBT_SURELY_UNSET_TOKEN_VARIABLE".into()),
            ..SecurityConfig::default()
        };
        let err = missing.load(addr("127.0.0.1:1")).unwrap_err().to_string();
        assert!(err.contains("security.token_env"), "{err}");
        let missing_cert = SecurityConfig {
            tls: Some(TlsFiles {
                cert: "no/such/cert.pem".into(),
                key: "no/such/key.pem".into(),
                client_ca: None,
            }),
            ..SecurityConfig::default()
        };
        let err = missing_cert
            .load(addr("0.0.0.0:1"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("security.tls.cert"), "{err}");
        assert!(same(b"abc", b"abc") && !same(b"abc", b"abd") && !same(b"abc", b"ab"));
    }
}
