//! What a coordinator and a `cosim host` agent say to each other over Zenoh: one query
//! and one reply per message, as JSON (floats round-trip exactly), every message headed
//! by the host protocol and the program version.
//!
//! Nothing here trusts the other side: a message is refused before it is parsed if it is
//! larger than its kind may be, and every field of a reply is checked against the request
//! it answers ([`check_done`]) before it is used.

use super::super::config::StudyConfig;
use super::super::ensemble::{Job, JobOutcome};
use super::super::test_hooks;
use cosim_bus::{
    validate_result, zeroed_box, EpisodeResult, LaneStatus, WorkerStatus, MAX_LANES, MAX_OBJECTIVES,
};
use cosim_model::model::ArmModel;
use serde::{Deserialize, Serialize};

/// Version of the coordinator-agent protocol; both sides must speak the same one.
pub(crate) const HOST_PROTOCOL: u32 = 1;

/// The program version both sides must run (results are identical only between equal
/// versions); a test may have a process claim another ([`test_hooks::HOST_VERSION`]).
pub(crate) fn program_version() -> String {
    test_hooks::host_version()
        .unwrap_or(env!("CARGO_PKG_VERSION"))
        .to_string()
}

/// Largest request an agent reads: 256 lanes of thousands of parameters as JSON.
pub(crate) const MAX_REQUEST_BYTES: usize = 64 << 20;
/// Largest reply a coordinator reads.
pub(crate) const MAX_REPLY_BYTES: usize = 4 << 20;
/// Longest failure reason a reply may carry per lane.
pub(crate) const MAX_REASON_BYTES: usize = 4096;
/// Longest free text (a refusal) a reply may carry.
pub(crate) const MAX_MESSAGE_BYTES: usize = 16 << 10;

/// Everything that decides an episode's outcome, which an agent needs to run one: the
/// study (arm, reference, controller, engine, substeps, steps) and the versions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct StudySetup {
    /// The study table of the run's config.
    pub study: StudyConfig,
    /// The arm as the coordinator read it (a model file's content, never its path).
    pub arm: ArmModel,
}

impl StudySetup {
    /// The digest naming this setup under this protocol and program version: 64-bit
    /// FNV-1a of its JSON, in hex.
    pub fn digest(&self) -> String {
        let json =
            serde_json::to_string(&(HOST_PROTOCOL, program_version(), self)).unwrap_or_default();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in json.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

/// Coordinator to agent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub(crate) enum Request {
    /// Who are you, and how many episodes can you run at once?
    Hello {
        /// [`HOST_PROTOCOL`] of the sender.
        protocol: u32,
        /// [`program_version`] of the sender.
        version: String,
    },
    /// Load this study (sent after [`Reply::UnknownStudy`]).
    Study {
        /// [`HOST_PROTOCOL`] of the sender.
        protocol: u32,
        /// [`program_version`] of the sender.
        version: String,
        /// [`StudySetup::digest`] of `setup`.
        digest: String,
        /// The study.
        setup: Box<StudySetup>,
    },
    /// Run one episode of the study `digest`.
    Batch(BatchRequest),
}

/// One episode of `lanes` particles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct BatchRequest {
    /// [`HOST_PROTOCOL`] of the sender.
    pub protocol: u32,
    /// [`program_version`] of the sender.
    pub version: String,
    /// The study's digest.
    pub digest: String,
    /// The coordinator's run, echoed in the reply.
    pub run: String,
    /// Episode id (unique within the run), echoed in the reply.
    pub episode: u64,
    /// Particles, 1 to [`MAX_LANES`].
    pub lanes: u32,
    /// Parameters per particle.
    pub n_params: u32,
    /// Controller kind of the parameters (wire code).
    pub controller: u32,
    /// Parameter layout (wire code).
    pub layout: u32,
    /// `lanes * n_params` values, particle-major.
    pub values: Vec<f64>,
    /// Each lane's plant variant: its index in the study's table (`study.robust`, which
    /// the agent draws from the study as the coordinator does); empty without variants.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<u32>,
}

/// Agent to coordinator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub(crate) enum Reply {
    /// The answer to [`Request::Hello`].
    Hello {
        /// [`HOST_PROTOCOL`] of the agent.
        protocol: u32,
        /// [`program_version`] of the agent.
        version: String,
        /// The agent's name.
        name: String,
        /// Its workers: episodes it runs at once.
        workers: u32,
        /// Most lanes per episode on its workers (it splits larger episodes).
        lanes: u32,
    },
    /// The study is loaded: its workers are up.
    Loaded {
        /// The study's digest.
        digest: String,
    },
    /// The agent does not hold the study: send it.
    UnknownStudy {
        /// The digest asked for.
        digest: String,
    },
    /// The agent will not run this (another protocol or version, a study it cannot
    /// serve, a malformed request).
    Refused {
        /// [`HOST_PROTOCOL`] of the agent.
        protocol: u32,
        /// [`program_version`] of the agent.
        version: String,
        /// Why, in words.
        message: String,
    },
    /// The agent is running as many episodes as it takes: try another host.
    Busy,
    /// An episode's result.
    Done(DoneReply),
}

/// An episode's result, as the agent's ensemble gave it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct DoneReply {
    /// The request's `run`.
    pub run: String,
    /// The request's `episode`.
    pub episode: u64,
    /// Lanes (particles).
    pub lanes: u32,
    /// Worker status (wire code).
    pub status: u32,
    /// Step of a failure.
    pub fail_step: u32,
    /// Detail of a failure.
    pub detail: u32,
    /// Objectives per lane.
    pub n_objectives: u32,
    /// Per lane, its lane status (wire code).
    pub lane_status: Vec<u32>,
    /// `lanes * n_objectives` values, lane-major.
    pub objectives: Vec<f64>,
    /// Per lane, why its particle was given up on, if it was.
    pub failures: Vec<Option<String>>,
    /// Seconds the agent spent on the batch (its round trip less this is the overhead).
    pub seconds: f64,
}

/// The head every message starts with, read before the rest so that a message of
/// another protocol is refused in words rather than misparsed.
#[derive(Deserialize)]
struct Head {
    #[serde(default)]
    protocol: Option<u32>,
    #[serde(default)]
    version: Option<String>,
}

/// Why a message could not be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub(crate) enum WireError {
    /// Larger than its kind may be.
    #[error("a message of {len} bytes, more than the {limit} a {what} may have")]
    TooLarge {
        /// Its length.
        len: usize,
        /// The limit.
        limit: usize,
        /// What kind of message.
        what: &'static str,
    },
    /// Not a message of this protocol (truncated, not JSON, unknown fields).
    #[error("a malformed {what}: {reason}")]
    Malformed {
        /// What kind of message.
        what: &'static str,
        /// The parser's words.
        reason: String,
    },
    /// Another protocol or program version.
    #[error("it speaks host protocol {protocol} of cosim {version}; this side speaks protocol {HOST_PROTOCOL} of cosim {}: run the same cosim version on every machine", program_version())]
    Version {
        /// The other side's protocol.
        protocol: u32,
        /// The other side's version.
        version: String,
    },
    /// A reply that does not answer the request it came for.
    #[error("a reply that does not answer its request: {0}")]
    Mismatch(String),
}

fn decode<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
    limit: usize,
    what: &'static str,
) -> Result<T, WireError> {
    if bytes.len() > limit {
        return Err(WireError::TooLarge {
            len: bytes.len(),
            limit,
            what,
        });
    }
    let malformed = |e: serde_json::Error| WireError::Malformed {
        what,
        reason: e.to_string(),
    };
    let head: Head = serde_json::from_slice(bytes).map_err(malformed)?;
    if let (Some(protocol), Some(version)) = (head.protocol, head.version) {
        if protocol != HOST_PROTOCOL || version != program_version() {
            return Err(WireError::Version { protocol, version });
        }
    }
    serde_json::from_slice(bytes).map_err(malformed)
}

/// Reads a request (agent side).
pub(crate) fn decode_request(bytes: &[u8]) -> Result<Request, WireError> {
    decode(bytes, MAX_REQUEST_BYTES, "request")
}

/// Reads a reply (coordinator side). Refusals are read whatever their version, so that
/// an agent of another version can say so.
pub(crate) fn decode_reply(bytes: &[u8]) -> Result<Reply, WireError> {
    if bytes.len() > MAX_REPLY_BYTES {
        return Err(WireError::TooLarge {
            len: bytes.len(),
            limit: MAX_REPLY_BYTES,
            what: "reply",
        });
    }
    if let Ok(r @ Reply::Refused { .. }) = serde_json::from_slice::<Reply>(bytes) {
        return Ok(r);
    }
    decode(bytes, MAX_REPLY_BYTES, "reply")
}

/// A message as bytes.
pub fn encode<T: Serialize>(message: &T) -> Vec<u8> {
    // Serialising these types cannot fail: no maps with non-string keys, and a
    // non-finite float (refused before sending) becomes null.
    serde_json::to_vec(message).unwrap_or_default()
}

/// The batch request of `job` under study `digest` in run `run`.
pub(crate) fn batch_request(job: &Job, digest: &str, run: &str) -> Request {
    let h = &job.params.header;
    Request::Batch(BatchRequest {
        protocol: HOST_PROTOCOL,
        version: program_version(),
        digest: digest.to_string(),
        run: run.to_string(),
        episode: job.spec.episode,
        lanes: job.spec.lanes,
        n_params: h.n_params,
        controller: h.controller,
        layout: h.layout,
        values: job.params.values.clone(),
        variants: if job.spec.variants != 0 {
            let lanes = (job.spec.lanes as usize).min(MAX_LANES);
            job.spec.variant[..lanes].iter().map(|v| v.index).collect()
        } else {
            Vec::new()
        },
    })
}

/// A [`DoneReply`] of `outcome`, for the request `req`.
pub(crate) fn done_reply(req: &BatchRequest, outcome: &JobOutcome, seconds: f64) -> DoneReply {
    let r = &outcome.result;
    let lanes = (r.lanes as usize).min(MAX_LANES);
    let n = (r.n_objectives as usize).min(MAX_OBJECTIVES);
    DoneReply {
        run: req.run.clone(),
        episode: req.episode,
        lanes: r.lanes,
        status: r.status,
        fail_step: r.fail_step,
        detail: r.detail,
        n_objectives: r.n_objectives,
        lane_status: r.lane_status[..lanes].to_vec(),
        objectives: r.objectives[..lanes * n].to_vec(),
        failures: outcome.failures.clone(),
        seconds,
    }
}

/// Checks a [`DoneReply`] against the job it answers (run, episode, lane and objective
/// counts, statuses, finiteness, reason lengths) and turns it into the job's outcome.
pub(crate) fn check_done(
    done: &DoneReply,
    job: &Job,
    run: &str,
    host: &str,
) -> Result<JobOutcome, WireError> {
    let bad = |what: String| Err(WireError::Mismatch(what));
    let spec = &job.spec;
    if done.run != run {
        return bad(format!("it is for run `{}`, not this run", done.run));
    }
    if done.episode != spec.episode {
        return bad(format!(
            "it is for episode {}, not {}",
            done.episode, spec.episode
        ));
    }
    if !(done.seconds.is_finite() && done.seconds >= 0.0) {
        return bad(format!("it took {} s", done.seconds));
    }
    let lanes = spec.lanes as usize;
    if done.lanes != spec.lanes || done.lane_status.len() != lanes || done.failures.len() != lanes {
        return bad(format!(
            "{} lanes ({} statuses, {} failure entries) where {lanes} were sent",
            done.lanes,
            done.lane_status.len(),
            done.failures.len()
        ));
    }
    let n = done.n_objectives as usize;
    if n > MAX_OBJECTIVES || done.objectives.len() != lanes * n {
        return bad(format!(
            "{} objective values for {lanes} lanes of {n} objectives (at most {MAX_OBJECTIVES} each)",
            done.objectives.len()
        ));
    }
    if done
        .failures
        .iter()
        .flatten()
        .any(|r| r.len() > MAX_REASON_BYTES)
    {
        return bad(format!(
            "a failure reason longer than {MAX_REASON_BYTES} bytes"
        ));
    }
    if done
        .lane_status
        .iter()
        .any(|&s| LaneStatus::from_wire(s).is_none())
    {
        return bad("an unknown lane status".into());
    }
    let mut result: Box<EpisodeResult> = zeroed_box();
    result.episode = done.episode;
    result.lanes = done.lanes;
    result.status = done.status;
    result.fail_step = done.fail_step;
    result.detail = done.detail;
    result.n_objectives = done.n_objectives;
    result.lane_status[..lanes].copy_from_slice(&done.lane_status);
    result.objectives[..lanes * n].copy_from_slice(&done.objectives);
    let all_failed = done.failures.iter().all(Option::is_some);
    if WorkerStatus::from_wire(done.status).is_none() {
        return bad(format!("unknown episode status {}", done.status));
    }
    if !all_failed {
        validate_result(spec, &result, host).map_err(|e| WireError::Mismatch(e.to_string()))?;
        // Finite objectives for every lane that ran (`validate_result` checks the ones of
        // an `Ok` episode; a failed lane's are unused).
        if WorkerStatus::from_wire(done.status) == Some(WorkerStatus::Ok) {
            for (l, f) in done.failures.iter().enumerate() {
                if f.is_none()
                    && !done.objectives[l * n..(l + 1) * n]
                        .iter()
                        .all(|v| v.is_finite())
                {
                    return bad(format!("lane {l} has a non-finite objective"));
                }
            }
        }
    }
    Ok(JobOutcome {
        result,
        failures: done.failures.clone(),
    })
}

/// A refusal with this side's versions.
pub fn refused(message: impl Into<String>) -> Reply {
    let mut message: String = message.into();
    if message.len() > MAX_MESSAGE_BYTES {
        let mut cut = MAX_MESSAGE_BYTES;
        while !message.is_char_boundary(cut) {
            cut -= 1;
        }
        message.truncate(cut);
    }
    Reply::Refused {
        protocol: HOST_PROTOCOL,
        version: program_version(),
        message,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
pub(crate) mod tests {
    use super::*;
    use cosim_bus::{Command, EpisodeSpec, Params, ParamsHeader};

    /// A one-joint job of `lanes` lanes, episode 5 (the fuzz tests' too).
    pub(crate) fn job(lanes: u32) -> Job {
        let mut spec: Box<EpisodeSpec> = zeroed_box();
        spec.episode = 5;
        spec.lanes = lanes;
        spec.dof = 1;
        spec.dt = 1e-3;
        spec.steps = 10;
        spec.command = Command::Run as u32;
        Job {
            spec,
            params: Params {
                header: ParamsHeader {
                    episode: 5,
                    lanes,
                    n_params: 3,
                    controller: 1,
                    layout: 0,
                },
                values: vec![1.0; 3 * lanes as usize],
            },
        }
    }

    /// A good reply to [`job`]`(lanes)` of run `r1`.
    pub(crate) fn done(lanes: u32) -> DoneReply {
        DoneReply {
            run: "r1".into(),
            episode: 5,
            lanes,
            status: WorkerStatus::Ok as u32,
            fail_step: 0,
            detail: 0,
            n_objectives: 4,
            lane_status: vec![LaneStatus::Ok as u32; lanes as usize],
            objectives: vec![0.5; 4 * lanes as usize],
            failures: vec![None; lanes as usize],
            seconds: 1.5,
        }
    }

    #[test]
    fn a_good_reply_is_taken() {
        let out = check_done(&done(2), &job(2), "r1", "h").unwrap();
        assert_eq!(out.result.lanes, 2);
        assert_eq!(out.result.objectives[7], 0.5);
    }

    #[test]
    fn a_reply_for_another_run_or_episode_is_refused() {
        let err = check_done(&done(2), &job(2), "r2", "h").unwrap_err();
        assert!(err.to_string().contains("run `r1`"), "{err}");
        let mut d = done(2);
        d.episode = 6;
        assert!(check_done(&d, &job(2), "r1", "h").is_err());
    }

    #[test]
    fn wrong_counts_and_values_are_refused() {
        let mut d = done(2);
        d.lanes = 3;
        assert!(check_done(&d, &job(2), "r1", "h").is_err());
        let mut d = done(2);
        d.objectives.pop();
        assert!(check_done(&d, &job(2), "r1", "h").is_err());
        let mut d = done(2);
        d.n_objectives = MAX_OBJECTIVES as u32 + 1;
        d.objectives = vec![0.0; 2 * (MAX_OBJECTIVES + 1)];
        assert!(check_done(&d, &job(2), "r1", "h").is_err());
        let mut d = done(2);
        d.objectives[3] = f64::NAN;
        assert!(check_done(&d, &job(2), "r1", "h").is_err());
        let mut d = done(2);
        d.lane_status[1] = 77;
        assert!(check_done(&d, &job(2), "r1", "h").is_err());
        let mut d = done(2);
        d.failures.pop();
        assert!(check_done(&d, &job(2), "r1", "h").is_err());
        let mut d = done(2);
        d.failures[0] = Some("x".repeat(MAX_REASON_BYTES + 1));
        assert!(check_done(&d, &job(2), "r1", "h").is_err());
        let mut d = done(2);
        d.seconds = -1.0;
        assert!(check_done(&d, &job(2), "r1", "h").is_err());
        let mut d = done(2);
        d.status = 999;
        assert!(check_done(&d, &job(2), "r1", "h").is_err());
    }

    #[test]
    fn truncated_oversized_and_foreign_messages_are_refused_in_words() {
        let bytes = encode(&Reply::Done(done(2)));
        for cut in [0, 1, bytes.len() / 2, bytes.len() - 1] {
            let err = decode_reply(&bytes[..cut]).unwrap_err();
            assert!(matches!(err, WireError::Malformed { .. }), "{err}");
        }
        let big = vec![b' '; MAX_REPLY_BYTES + 1];
        assert!(matches!(
            decode_reply(&big),
            Err(WireError::TooLarge { .. })
        ));
        let err =
            decode_request(br#"{"kind":"hello","protocol":99,"version":"0.0.1"}"#).unwrap_err();
        assert!(
            matches!(err, WireError::Version { protocol: 99, .. }),
            "{err}"
        );
        assert!(
            err.to_string().contains("run the same cosim version"),
            "{err}"
        );
        assert!(decode_request(b"\xff\xfe garbage").is_err());
        assert!(decode_request(br#"{"kind":"launch","cmd":"rm -rf /"}"#).is_err());
        assert_eq!(decode_reply(&bytes).unwrap(), Reply::Done(done(2)));
    }

    #[test]
    fn a_refusal_of_another_version_is_still_read() {
        let r = Reply::Refused {
            protocol: 7,
            version: "9.9.9".into(),
            message: "no".into(),
        };
        assert_eq!(decode_reply(&encode(&r)).unwrap(), r);
    }
}
