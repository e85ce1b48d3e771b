//! Zenoh sessions of the coordinator and of an agent, and the key expressions they use.
//!
//! Both are Zenoh peers with multicast scouting off (whatever a config file says): they
//! reach only the endpoints they are given. An agent listens where it is told
//! (loopback by default); a coordinator listens nowhere and connects to the agents.

use std::path::Path;
use zenoh::Wait;

/// The liveliness token of host `name`.
pub(crate) fn host_token(name: &str) -> String {
    format!("cosim/host/{name}")
}

/// Every host's liveliness token.
pub(crate) const HOST_TOKENS: &str = "cosim/host/*";

/// The queryable of host `name`: every request goes there.
pub(crate) fn host_queryable(name: &str) -> String {
    format!("cosim/host/{name}/run")
}

/// The host name in a liveliness token's key (`cosim/host/NAME`).
pub(crate) fn host_of_token(key: &str) -> Option<&str> {
    key.strip_prefix("cosim/host/")
        .filter(|n| check_host_name(n).is_ok())
}

/// Checks a host name: 1 to 64 of `A-Z a-z 0-9 . _ -`, so that it is one chunk of a key
/// expression and safe in messages.
pub fn check_host_name(name: &str) -> Result<(), String> {
    if !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c))
    {
        Ok(())
    } else {
        Err(format!(
            "host name `{name}`: use 1 to 64 letters, digits, '.', '_' or '-'"
        ))
    }
}

/// What a session is built from.
#[derive(Clone, Debug, Default)]
pub(crate) struct SessionSpec<'a> {
    /// A Zenoh config file (JSON5), read first.
    pub file: Option<&'a Path>,
    /// Endpoints to listen on (added to the file's).
    pub listen: &'a [String],
    /// Endpoints to connect to (added to the file's).
    pub connect: &'a [String],
}

/// Opens a Zenoh peer session as `spec` says.
pub(crate) fn open(spec: &SessionSpec<'_>) -> Result<zenoh::Session, String> {
    let mut config = match spec.file {
        Some(path) => zenoh::Config::from_file(path)
            .map_err(|e| format!("Zenoh config file {}: {e}", path.display()))?,
        None => zenoh::Config::default(),
    };
    set(&mut config, "mode", "\"peer\"")?;
    set(&mut config, "scouting/multicast/enabled", "false")?;
    let mut listen = endpoints(&config, "listen/endpoints");
    listen.extend(spec.listen.iter().cloned());
    let mut connect = endpoints(&config, "connect/endpoints");
    connect.extend(spec.connect.iter().cloned());
    // Only these: a peer left with Zenoh's default listen endpoint would also listen on
    // every interface, at a random port.
    set(&mut config, "listen/endpoints", &json_list(&listen))?;
    set(&mut config, "connect/endpoints", &json_list(&connect))?;
    zenoh::open(config)
        .wait()
        .map_err(|e| format!("cannot open the Zenoh session: {e}"))
}

/// How an agent's peers must prove who they are, as its Zenoh config (`file`) says.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Auth {
    /// Mutual TLS: `transport/link/tls/enable_mtls` is true (a peer needs a certificate of
    /// the configured CA, on `tls/` or `quic/` endpoints).
    pub mtls: bool,
    /// User and password: `transport/auth/usrpwd/dictionary_file` names the users.
    pub usrpwd: bool,
}

/// What the Zenoh config file at `file` (none: the defaults) requires of a peer, and the
/// endpoints it listens on (an agent adds its `--listen` ones).
pub fn auth_of(file: Option<&Path>) -> Result<(Auth, Vec<String>), String> {
    let config = match file {
        Some(path) => zenoh::Config::from_file(path)
            .map_err(|e| format!("Zenoh config file {}: {e}", path.display()))?,
        None => zenoh::Config::default(),
    };
    let get = |key: &str| -> serde_json::Value {
        config
            .get_json(key)
            .ok()
            .and_then(|j| serde_json::from_str(&j).ok())
            .unwrap_or_default()
    };
    let auth = Auth {
        mtls: get("transport/link/tls/enable_mtls") == serde_json::Value::Bool(true),
        usrpwd: get("transport/auth/usrpwd/dictionary_file")
            .as_str()
            .is_some_and(|f| !f.is_empty()),
    };
    Ok((auth, endpoints(&config, "listen/endpoints")))
}

/// Whether an endpoint (`tcp/127.0.0.1:7447`) listens on a loopback address only.
fn is_loopback(endpoint: &str) -> bool {
    let address = endpoint.split_once('/').map_or(endpoint, |(_, a)| a);
    let host = address
        .rsplit_once(':')
        .map_or(address, |(h, _)| h)
        .trim_start_matches('[')
        .trim_end_matches(']');
    host == "localhost"
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// Checks an agent's authentication before it listens: with `require` (`cosim host
/// --require-auth`), mutual TLS on every endpoint (each `tls/` or `quic/`) or user and
/// password must be configured, else an error says what to add; without, an agent that
/// listens beyond loopback with neither gets a warning (returned) that anyone who reaches
/// it can run studies on its cores.
pub fn check_agent_auth(
    auth: Auth,
    listen: &[String],
    require: bool,
) -> Result<Option<String>, String> {
    let secure = |e: &String| e.starts_with("tls/") || e.starts_with("quic/");
    let mtls_everywhere = auth.mtls && !listen.is_empty() && listen.iter().all(secure);
    let authenticated = mtls_everywhere || auth.usrpwd;
    if require && !authenticated {
        let why = if auth.mtls {
            format!(
                "mutual TLS is on, but {} would listen without TLS",
                listen
                    .iter()
                    .filter(|e| !secure(e))
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        } else {
            "its Zenoh config enables neither mutual TLS nor user and password".to_string()
        };
        return Err(format!(
            "--require-auth: {why}; give a --zenoh-config with `transport: {{ link: {{ tls: {{ root_ca_certificate, listen_certificate, listen_private_key, enable_mtls: true }} }} }}` and listen on tls/ADDR:PORT, or with `transport: {{ auth: {{ usrpwd: {{ user, password, dictionary_file }} }} }}` (see docs/hosts.md)"
        ));
    }
    let open: Vec<&String> = listen.iter().filter(|e| !is_loopback(e)).collect();
    if !authenticated && !open.is_empty() {
        return Ok(Some(format!(
            "warning: listening on {} without authentication: anyone who can reach it can run studies on this machine's cores; give a --zenoh-config with mutual TLS or user and password, and --require-auth (see docs/hosts.md)",
            open.iter().map(|e| e.as_str()).collect::<Vec<_>>().join(", ")
        )));
    }
    Ok(None)
}

/// The endpoints a config file gives at `key` (a list, or a per-mode table's `peer`);
/// none where the file leaves Zenoh's default (for `listen/endpoints` that is
/// `tcp/[::]:0`: every interface).
fn endpoints(config: &zenoh::Config, key: &str) -> Vec<String> {
    let Ok(json) = config.get_json(key) else {
        return Vec::new();
    };
    if zenoh::Config::default()
        .get_json(key)
        .is_ok_and(|d| d == json)
    {
        return Vec::new();
    }
    let value: serde_json::Value = serde_json::from_str(&json).unwrap_or_default();
    let list = match &value {
        serde_json::Value::Object(m) => m.get("peer").cloned().unwrap_or_default(),
        v => v.clone(),
    };
    list.as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default()
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).unwrap_or_else(|_| "[]".into())
}

fn set(config: &mut zenoh::Config, key: &str, value: &str) -> Result<(), String> {
    config
        .insert_json5(key, value)
        .map_err(|e| format!("Zenoh config {key} = {value}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_agent_beyond_loopback_needs_authentication_or_is_warned() {
        let none = Auth::default();
        let mtls = Auth {
            mtls: true,
            usrpwd: false,
        };
        let users = Auth {
            mtls: false,
            usrpwd: true,
        };
        let on = |e: &[&str]| e.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        // Loopback: no warning, whatever the auth; --require-auth still wants it.
        for e in [
            on(&["tcp/127.0.0.1:7447"]),
            on(&["tcp/[::1]:7447"]),
            on(&["tcp/localhost:1"]),
        ] {
            assert_eq!(check_agent_auth(none, &e, false), Ok(None));
            let err = check_agent_auth(none, &e, true).unwrap_err();
            assert!(
                err.contains("neither mutual TLS nor user and password"),
                "{err}"
            );
        }
        let wide = on(&["tcp/10.0.0.5:7447"]);
        let warning = check_agent_auth(none, &wide, false).unwrap().unwrap();
        assert!(
            warning.contains("tcp/10.0.0.5:7447 without authentication"),
            "{warning}"
        );
        // Mutual TLS counts only where every endpoint is TLS.
        let err = check_agent_auth(mtls, &wide, true).unwrap_err();
        assert!(
            err.contains("tcp/10.0.0.5:7447 would listen without TLS"),
            "{err}"
        );
        let tls = on(&["tls/10.0.0.5:7447"]);
        assert_eq!(check_agent_auth(mtls, &tls, true), Ok(None));
        assert_eq!(check_agent_auth(users, &wide, true), Ok(None));
        // The config file's keys.
        let dir = std::env::temp_dir().join(format!("cosim-auth-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("z.json5");
        std::fs::write(
            &file,
            "{ transport: { link: { tls: { enable_mtls: true } } } }",
        )
        .unwrap();
        assert_eq!(auth_of(Some(&file)), Ok((mtls, vec![])));
        std::fs::write(&file, "{ transport: { auth: { usrpwd: { user: \"a\", password: \"b\", dictionary_file: \"users.txt\" } } } }").unwrap();
        assert_eq!(auth_of(Some(&file)), Ok((users, vec![])));
        std::fs::write(&file, "{ listen: { endpoints: [\"tcp/0.0.0.0:7447\"] } }").unwrap();
        assert_eq!(auth_of(Some(&file)), Ok((none, on(&["tcp/0.0.0.0:7447"]))));
        assert_eq!(auth_of(None).map(|a| a.0), Ok(none));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn host_names_are_one_key_chunk() {
        assert!(check_host_name("lab-pc.2_a").is_ok());
        for bad in ["", "a/b", "a*", "a b", "$x", &"x".repeat(65)] {
            assert!(check_host_name(bad).is_err(), "{bad}");
        }
        assert_eq!(host_of_token("cosim/host/a1"), Some("a1"));
        assert_eq!(host_of_token("cosim/host/a1/run"), None);
        assert_eq!(host_of_token("other/a1"), None);
    }
}
