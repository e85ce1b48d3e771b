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
    // A peer with no listen endpoint of its own would listen on every interface.
    set(&mut config, "listen/endpoints", &json_list(&listen))?;
    set(&mut config, "connect/endpoints", &json_list(&connect))?;
    zenoh::open(config)
        .wait()
        .map_err(|e| format!("cannot open the Zenoh session: {e}"))
}

/// The endpoints a config file gives at `key` (a list, or a per-mode table's `peer`).
fn endpoints(config: &zenoh::Config, key: &str) -> Vec<String> {
    let Ok(json) = config.get_json(key) else {
        return Vec::new();
    };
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
