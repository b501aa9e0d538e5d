//! `OpenAiPlanner`: a planner behind any OpenAI-compatible chat-completions
//! endpoint — OpenAI, Ollama, a llama.cpp server, vLLM.
//!
//! One blocking HTTP request per proposal ([`ureq`], no async runtime). The
//! prompt is built by the pure function [`build_messages`]; the reply's
//! message content is parsed with [`Plan::from_json`] after Markdown fences
//! (and a leading `<think>` block of reasoning models) are stripped. Nothing
//! a server sends can crash the planner:
//!
//! | what happened | result |
//! |---|---|
//! | the content is not a plan of the schema | [`PlannerError::Malformed`] with the raw content and the parse error (the loop feeds it back) |
//! | HTTP status ≥ 300 | [`PlannerError::Backend`]: status, endpoint and the server's error message (truncated) |
//! | no answer within the timeout | [`PlannerError::Backend`] with `timed_out` |
//! | connection refused, unknown host, TLS failure | [`PlannerError::Backend`] naming the endpoint |
//! | a 2xx body that is not a chat completion | [`PlannerError::Backend`] ("unexpected reply") |
//!
//! # Configuration
//!
//! [`OpenAiConfig::builder`] takes explicit values (CLI flags); whatever is
//! not given is read from the environment:
//!
//! | setting | variable | default |
//! |---|---|---|
//! | base URL (with the API prefix, e.g. `/v1`) | `PANELSHIELD_LLM_BASE_URL` | see below |
//! | model | `PANELSHIELD_LLM_MODEL` | none: required |
//! | API key | `PANELSHIELD_LLM_API_KEY`, else `OPENAI_API_KEY` | none: no `Authorization` header |
//! | timeout (seconds, whole request) | `PANELSHIELD_LLM_TIMEOUT_SECS` | [`DEFAULT_TIMEOUT`] |
//! | temperature | `PANELSHIELD_LLM_TEMPERATURE` | not sent (server default) |
//! | max tokens | `PANELSHIELD_LLM_MAX_TOKENS` | not sent (server default) |
//! | response format | `PANELSHIELD_LLM_RESPONSE_FORMAT` (`json_schema`, `json_object_schema`, `json_object`, `none`) | `json_schema` |
//!
//! **No silent defaults for where a prompt goes.** The base URL defaults to
//! [`OPENAI_BASE_URL`] only when none is given *and* the key was taken from
//! `OPENAI_API_KEY` — a key that is unambiguously OpenAI's. Any other
//! combination without a base URL (a `PANELSHIELD_LLM_API_KEY`, an explicit
//! key, no key at all) is a [`PlannerError::Config`], because the key may
//! belong to another provider and a local server has no canonical address.
//! Empty variables count as unset. A malformed timeout, temperature, token
//! count or response format is a configuration error, not ignored.
//!
//! # Response formats and their fallback
//!
//! The request asks for the plan schema in the configured form
//! ([`ResponseFormat`]): the panel's own schema
//! ([`panelshield_ir::Model::plan_schema`]: its controls, positions,
//! actions, conditions, units and ranges as enums, consts and bounds), so a
//! server that turns the schema into a grammar (llama.cpp,
//! llama-cpp-python) can only decode steps the panel has. When a server rejects that form — an HTTP 4xx/5xx
//! whose body names `response_format` or the form's type, as
//! llama-cpp-python's server does for `json_schema` — the planner moves to
//! the next form (`json_schema` → `json_object_schema` → `json_object` →
//! `none`), says so on stderr, retries the call once with it, and keeps the
//! new form for the rest of the session (shared by every clone of the planner, so
//! concurrent workers fall back together). Each call's latency, token
//! usage, finish reason and the form used are kept ([`Planner::last_call`]);
//! a reply cut off at the token limit (`finish_reason = length`) is a
//! [`PlannerError::Malformed`] reply saying so, even if its prefix parses.
//!
//! Note that `OPENAI_API_KEY`, when it is the key in use, is sent to whatever
//! base URL is configured, as the OpenAI client libraries do; and over a
//! plain `http://` URL it travels unencrypted.
//!
//! # Transport
//!
//! Plain `http://` works (local servers). `https://` uses rustls with the
//! `ring` crypto provider (no OpenSSL, no aws-lc C build) and the operating
//! system's trust store through `rustls-platform-verifier` (on Linux the
//! CA bundle of the `ca-certificates` package, or `SSL_CERT_FILE`); a
//! machine without one cannot verify any server, and says so as an
//! [`PlannerError::Backend`] error. Key exchange is classical ECDHE: *ring*
//! has no post-quantum groups.
//! Proxy variables (`HTTPS_PROXY`, `ALL_PROXY`, `NO_PROXY`, …) are honoured,
//! except for loopback base URLs (`localhost`, `127.0.0.0/8`, `[::1]`), which
//! are always reached directly. Redirects are not followed (a POST cannot be
//! redirected safely): a 3xx reply is an error naming the new location.

use std::fmt;
use std::net::IpAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use panelshield_ir::{Panel, Plan, plan_json_schema};
use panelshield_repair::{CallStats, Evidence, PlanRequest, Planner, PlannerError};
use serde::Serialize;

pub use crate::prompt::{ChatRole, Message, build_messages, plan_from_reply};

/// Variable holding the base URL (`http://127.0.0.1:11434/v1`).
pub const ENV_BASE_URL: &str = "PANELSHIELD_LLM_BASE_URL";
/// Variable holding the model name.
pub const ENV_MODEL: &str = "PANELSHIELD_LLM_MODEL";
/// Variable holding the API key.
pub const ENV_API_KEY: &str = "PANELSHIELD_LLM_API_KEY";
/// OpenAI's own key variable, the fallback for [`ENV_API_KEY`].
pub const ENV_OPENAI_API_KEY: &str = "OPENAI_API_KEY";
/// Variable holding the request timeout in seconds (a decimal number).
pub const ENV_TIMEOUT_SECS: &str = "PANELSHIELD_LLM_TIMEOUT_SECS";
/// Variable holding the sampling temperature.
pub const ENV_TEMPERATURE: &str = "PANELSHIELD_LLM_TEMPERATURE";
/// Variable holding the completion token limit.
pub const ENV_MAX_TOKENS: &str = "PANELSHIELD_LLM_MAX_TOKENS";
/// Variable holding the response format (`json_schema`, `json_object_schema`,
/// `json_object`, `none`).
pub const ENV_RESPONSE_FORMAT: &str = "PANELSHIELD_LLM_RESPONSE_FORMAT";

/// OpenAI's API base URL; the default only for a key from `OPENAI_API_KEY`.
pub const OPENAI_BASE_URL: &str = "https://api.openai.com/v1";
/// Timeout of one request when none is configured: generous, because a
/// local model on a CPU can take a minute for a plan.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(120);

/// Longest excerpt of a server's error body kept in an error message.
const MAX_ERROR_CHARS: usize = 400;
/// Largest reply body read (a plan is a few kilobytes).
const MAX_BODY_BYTES: u64 = 4 * 1024 * 1024;

/// How the request asks for structured output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ResponseFormat {
    /// `{"type": "json_schema", "json_schema": {"name": "plan", "schema": …,
    /// "strict": false}}` with [`plan_json_schema`] (OpenAI, vLLM, recent
    /// Ollama and llama.cpp).
    #[default]
    JsonSchema,
    /// `{"type": "json_object", "schema": …}`: the schema-constrained form
    /// llama-cpp-python's server accepts (it rejects `json_schema` with
    /// HTTP 500 and enforces a schema given this way).
    JsonObjectSchema,
    /// `{"type": "json_object"}`, for servers without JSON-schema support.
    JsonObject,
    /// No `response_format` at all, for servers that reject the field.
    None,
}

impl ResponseFormat {
    /// Parse `json_schema`, `json_object_schema`, `json_object` or `none`.
    pub fn from_name(s: &str) -> Option<ResponseFormat> {
        match s.trim().to_ascii_lowercase().replace('-', "_").as_str() {
            "json_schema" => Some(ResponseFormat::JsonSchema),
            "json_object_schema" => Some(ResponseFormat::JsonObjectSchema),
            "json_object" => Some(ResponseFormat::JsonObject),
            "none" | "off" => Some(ResponseFormat::None),
            _ => None,
        }
    }

    /// The name [`ResponseFormat::from_name`] reads.
    pub fn name(self) -> &'static str {
        match self {
            ResponseFormat::JsonSchema => "json_schema",
            ResponseFormat::JsonObjectSchema => "json_object_schema",
            ResponseFormat::JsonObject => "json_object",
            ResponseFormat::None => "none",
        }
    }

    /// The form tried when a server rejects this one: `json_schema` →
    /// `json_object_schema` → `json_object` → `none`; `None` after `none`.
    pub fn fallback(self) -> Option<ResponseFormat> {
        match self {
            ResponseFormat::JsonSchema => Some(ResponseFormat::JsonObjectSchema),
            ResponseFormat::JsonObjectSchema => Some(ResponseFormat::JsonObject),
            ResponseFormat::JsonObject => Some(ResponseFormat::None),
            ResponseFormat::None => None,
        }
    }

    fn index(self) -> u8 {
        match self {
            ResponseFormat::JsonSchema => 0,
            ResponseFormat::JsonObjectSchema => 1,
            ResponseFormat::JsonObject => 2,
            ResponseFormat::None => 3,
        }
    }

    fn from_index(i: u8) -> ResponseFormat {
        match i {
            0 => ResponseFormat::JsonSchema,
            1 => ResponseFormat::JsonObjectSchema,
            2 => ResponseFormat::JsonObject,
            _ => ResponseFormat::None,
        }
    }

    /// The request's `response_format` value, if any, with the generic
    /// [`plan_json_schema`].
    pub fn to_json(self) -> Option<serde_json::Value> {
        self.to_json_with(&plan_json_schema())
    }

    /// The request's `response_format` value, if any, with `schema` (a
    /// panel's own, [`panelshield_ir::Model::plan_schema`]) in both
    /// schema-carrying forms.
    pub fn to_json_with(self, schema: &serde_json::Value) -> Option<serde_json::Value> {
        match self {
            ResponseFormat::JsonSchema => Some(serde_json::json!({
                "type": "json_schema",
                "json_schema": {"name": "plan", "schema": schema, "strict": false},
            })),
            ResponseFormat::JsonObjectSchema => Some(serde_json::json!({
                "type": "json_object",
                "schema": schema,
            })),
            ResponseFormat::JsonObject => Some(serde_json::json!({"type": "json_object"})),
            ResponseFormat::None => None,
        }
    }
}

/// Whether an error reply to a request that asked for `format` is a
/// rejection of the `response_format` field: a 4xx/5xx whose body names the
/// field or the form's type.
fn rejects_format(status: u16, body: &str, format: ResponseFormat) -> bool {
    if !(400..600).contains(&status) || format == ResponseFormat::None {
        return false;
    }
    let b = body.to_ascii_lowercase();
    b.contains("response_format")
        || match format {
            ResponseFormat::JsonSchema => b.contains("json_schema"),
            ResponseFormat::JsonObjectSchema | ResponseFormat::JsonObject => {
                b.contains("json_object") || b.contains("schema")
            }
            ResponseFormat::None => false,
        }
}

/// A resolved planner configuration. Build one with
/// [`OpenAiConfig::builder`] or [`OpenAiConfig::from_env`]; its `Debug`
/// output never shows the key.
#[derive(Clone, PartialEq)]
pub struct OpenAiConfig {
    /// Base URL including the API prefix, without a trailing slash
    /// (`https://api.openai.com/v1`); requests go to `{base_url}/chat/completions`.
    pub base_url: String,
    /// The model name the server knows.
    pub model: String,
    /// Bearer token; `None` sends no `Authorization` header.
    pub api_key: Option<String>,
    /// Timeout of one whole request (connect, send, wait, read).
    pub timeout: Duration,
    /// Sampling temperature; `None` leaves the server's default.
    pub temperature: Option<f64>,
    /// Completion token limit (`max_tokens`); `None` leaves the server's default.
    pub max_tokens: Option<u32>,
    /// How structured output is requested.
    pub response_format: ResponseFormat,
}

impl fmt::Debug for OpenAiConfig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("OpenAiConfig")
            .field("base_url", &self.base_url)
            .field("model", &self.model)
            .field("api_key", &self.api_key.as_ref().map(|_| "<redacted>"))
            .field("timeout", &self.timeout)
            .field("temperature", &self.temperature)
            .field("max_tokens", &self.max_tokens)
            .field("response_format", &self.response_format)
            .finish()
    }
}

impl OpenAiConfig {
    /// A builder: explicit values first, the environment for the rest.
    pub fn builder() -> OpenAiConfigBuilder {
        OpenAiConfigBuilder::default()
    }

    /// Everything from the environment (see the module docs).
    pub fn from_env() -> Result<OpenAiConfig, PlannerError> {
        OpenAiConfig::builder().build()
    }

    /// The chat-completions endpoint, `{base_url}/chat/completions`.
    pub fn endpoint(&self) -> String {
        format!("{}/chat/completions", self.base_url)
    }
}

/// Explicit configuration values; unset ones come from the environment when
/// the builder is built.
#[derive(Clone, Default)]
pub struct OpenAiConfigBuilder {
    base_url: Option<String>,
    model: Option<String>,
    api_key: Option<String>,
    timeout: Option<Duration>,
    temperature: Option<f64>,
    max_tokens: Option<u32>,
    response_format: Option<ResponseFormat>,
}

impl fmt::Debug for OpenAiConfigBuilder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("OpenAiConfigBuilder")
            .field("base_url", &self.base_url)
            .field("model", &self.model)
            .field("api_key", &self.api_key.as_ref().map(|_| "<redacted>"))
            .field("timeout", &self.timeout)
            .field("temperature", &self.temperature)
            .field("max_tokens", &self.max_tokens)
            .field("response_format", &self.response_format)
            .finish()
    }
}

/// Where the key came from: it decides whether OpenAI's URL may be assumed.
#[derive(Clone, Copy, PartialEq, Eq)]
enum KeySource {
    None,
    Explicit,
    PanelShield,
    OpenAi,
}

impl OpenAiConfigBuilder {
    /// The base URL, with its API prefix (`http://127.0.0.1:8080/v1`). A
    /// trailing `/` or `/chat/completions` is removed.
    pub fn base_url(mut self, url: impl Into<String>) -> Self {
        self.base_url = Some(url.into());
        self
    }

    /// The model name.
    pub fn model(mut self, model: impl Into<String>) -> Self {
        self.model = Some(model.into());
        self
    }

    /// The API key.
    pub fn api_key(mut self, key: impl Into<String>) -> Self {
        self.api_key = Some(key.into());
        self
    }

    /// The timeout of one request.
    pub fn timeout(mut self, timeout: Duration) -> Self {
        self.timeout = Some(timeout);
        self
    }

    /// The sampling temperature.
    pub fn temperature(mut self, t: f64) -> Self {
        self.temperature = Some(t);
        self
    }

    /// The completion token limit.
    pub fn max_tokens(mut self, n: u32) -> Self {
        self.max_tokens = Some(n);
        self
    }

    /// How structured output is requested.
    pub fn response_format(mut self, f: ResponseFormat) -> Self {
        self.response_format = Some(f);
        self
    }

    /// Resolve against the process environment.
    pub fn build(self) -> Result<OpenAiConfig, PlannerError> {
        self.build_with(|name| std::env::var(name).ok())
    }

    /// Resolve against `lookup` instead of the process environment (for
    /// tests, or a configuration file mapped to the same names). `lookup`
    /// returns a variable's value, `None` when it is unset.
    pub fn build_with(
        self,
        lookup: impl Fn(&str) -> Option<String>,
    ) -> Result<OpenAiConfig, PlannerError> {
        let env = |name: &str| lookup(name).filter(|v| !v.trim().is_empty());
        let nonempty = |v: Option<String>| v.filter(|v| !v.trim().is_empty());

        let model = nonempty(self.model)
            .or_else(|| env(ENV_MODEL))
            .ok_or_else(|| {
                PlannerError::Config(format!(
                    "no model: set {ENV_MODEL} (or pass the model explicitly)"
                ))
            })?;

        let (api_key, key_source) = if let Some(k) = nonempty(self.api_key) {
            (Some(k), KeySource::Explicit)
        } else if let Some(k) = env(ENV_API_KEY) {
            (Some(k), KeySource::PanelShield)
        } else if let Some(k) = env(ENV_OPENAI_API_KEY) {
            (Some(k), KeySource::OpenAi)
        } else {
            (None, KeySource::None)
        };
        let api_key = api_key.map(|k| k.trim().to_string());

        let base_url = match nonempty(self.base_url).or_else(|| env(ENV_BASE_URL)) {
            Some(u) => normalize_base_url(&u)?,
            None if key_source == KeySource::OpenAi => OPENAI_BASE_URL.to_string(),
            None => {
                let why = match key_source {
                    KeySource::None => "",
                    _ => " (a key alone does not say which server it is for)",
                };
                return Err(PlannerError::Config(format!(
                    "no base URL{why}: set {ENV_BASE_URL}, e.g. {OPENAI_BASE_URL} or \
                     http://127.0.0.1:11434/v1 for a local Ollama"
                )));
            }
        };

        let timeout = match self.timeout {
            Some(t) if t.is_zero() => {
                return Err(PlannerError::Config("the timeout must be positive".into()));
            }
            Some(t) => t,
            None => match env(ENV_TIMEOUT_SECS) {
                None => DEFAULT_TIMEOUT,
                Some(v) => parse_timeout(&v)?,
            },
        };

        let temperature = match self.temperature {
            Some(t) => Some(check_temperature(t)?),
            None => match env(ENV_TEMPERATURE) {
                None => None,
                Some(v) => {
                    let t = v.trim().parse::<f64>().map_err(|_| {
                        PlannerError::Config(format!("{ENV_TEMPERATURE}={v:?} is not a number"))
                    })?;
                    Some(check_temperature(t)?)
                }
            },
        };

        let max_tokens = match self.max_tokens {
            Some(0) => {
                return Err(PlannerError::Config("max tokens must be positive".into()));
            }
            Some(n) => Some(n),
            None => match env(ENV_MAX_TOKENS) {
                None => None,
                Some(v) => match v.trim().parse::<u32>() {
                    Ok(n) if n > 0 => Some(n),
                    _ => {
                        return Err(PlannerError::Config(format!(
                            "{ENV_MAX_TOKENS}={v:?} is not a positive whole number"
                        )));
                    }
                },
            },
        };

        let response_format = match self.response_format {
            Some(f) => f,
            None => match env(ENV_RESPONSE_FORMAT) {
                None => ResponseFormat::default(),
                Some(v) => ResponseFormat::from_name(&v).ok_or_else(|| {
                    PlannerError::Config(format!(
                        "{ENV_RESPONSE_FORMAT}={v:?}: expected json_schema, json_object_schema, json_object or none"
                    ))
                })?,
            },
        };

        Ok(OpenAiConfig {
            base_url,
            model: model.trim().to_string(),
            api_key,
            timeout,
            temperature,
            max_tokens,
            response_format,
        })
    }
}

fn parse_timeout(v: &str) -> Result<Duration, PlannerError> {
    match v.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 && s <= 1e9 => Ok(Duration::from_secs_f64(s)),
        _ => Err(PlannerError::Config(format!(
            "{ENV_TIMEOUT_SECS}={v:?} is not a positive number of seconds"
        ))),
    }
}

fn check_temperature(t: f64) -> Result<f64, PlannerError> {
    if t.is_finite() && (0.0..=2.0).contains(&t) {
        Ok(t)
    } else {
        Err(PlannerError::Config(format!(
            "temperature {t} outside 0..=2"
        )))
    }
}

/// Check the scheme and host; drop a trailing `/` or `/chat/completions`.
fn normalize_base_url(url: &str) -> Result<String, PlannerError> {
    let mut u = url.trim().trim_end_matches('/').to_string();
    if let Some(s) = u.strip_suffix("/chat/completions") {
        u = s.trim_end_matches('/').to_string();
    }
    let rest = u
        .strip_prefix("http://")
        .or_else(|| u.strip_prefix("https://"))
        .ok_or_else(|| {
            PlannerError::Config(format!(
                "base URL {url:?} must start with http:// or https://"
            ))
        })?;
    if host_of(rest).is_empty() {
        return Err(PlannerError::Config(format!(
            "base URL {url:?} has no host"
        )));
    }
    if u.contains(['?', '#']) {
        return Err(PlannerError::Config(format!(
            "base URL {url:?} must not have a query or fragment"
        )));
    }
    Ok(u)
}

/// The host of `host[:port][/path]` (without brackets for IPv6 literals).
fn host_of(after_scheme: &str) -> &str {
    let authority = after_scheme.split('/').next().unwrap_or("");
    let authority = authority.rsplit('@').next().unwrap_or(authority);
    if let Some(v6) = authority.strip_prefix('[') {
        return v6.split(']').next().unwrap_or("");
    }
    authority.split(':').next().unwrap_or("")
}

/// `true` for `localhost` and loopback IP literals.
fn is_loopback_url(url: &str) -> bool {
    let rest = url
        .strip_prefix("http://")
        .or_else(|| url.strip_prefix("https://"))
        .unwrap_or(url);
    let host = host_of(rest);
    host.eq_ignore_ascii_case("localhost")
        || host.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

/// Token counts the server reported for one request (fields it left out
/// are `None`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Usage {
    /// Tokens of the prompt.
    pub prompt_tokens: Option<u64>,
    /// Tokens of the completion.
    pub completion_tokens: Option<u64>,
    /// Their sum, as reported.
    pub total_tokens: Option<u64>,
}

/// What every clone of one planner shares: the response format in force
/// (after any fallback) and running totals.
#[derive(Debug, Default)]
struct Session {
    format: AtomicU8,
    calls: AtomicU64,
    prompt_tokens: AtomicU64,
    completion_tokens: AtomicU64,
}

/// Running totals of a planner session (all clones together).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct SessionTotals {
    /// Calls made ([`Planner::propose`] and [`OpenAiPlanner::complete`]).
    pub calls: u64,
    /// Prompt tokens reported by the server.
    pub prompt_tokens: u64,
    /// Completion tokens reported by the server.
    pub completion_tokens: u64,
}

/// A planner behind an OpenAI-compatible chat-completions endpoint.
///
/// Cloning gives another planner for the same endpoint (for concurrent
/// workers) that shares the session: the response format in force and
/// the running totals.
pub struct OpenAiPlanner {
    config: OpenAiConfig,
    endpoint: String,
    agent: ureq::Agent,
    session: Arc<Session>,
    last_usage: Option<Usage>,
    last_latency: Option<Duration>,
    last_call: Option<CallStats>,
    /// The plan schema sent with the request: the panel's own
    /// ([`panelshield_ir::Model::plan_schema`]) once a proposal for a panel
    /// is asked for, keyed by the spec's hash; the generic
    /// [`plan_json_schema`] before.
    schema: Option<(u64, Arc<serde_json::Value>)>,
}

impl Clone for OpenAiPlanner {
    fn clone(&self) -> OpenAiPlanner {
        OpenAiPlanner {
            config: self.config.clone(),
            endpoint: self.endpoint.clone(),
            agent: self.agent.clone(),
            session: Arc::clone(&self.session),
            last_usage: None,
            last_latency: None,
            last_call: None,
            schema: self.schema.clone(),
        }
    }
}

impl fmt::Debug for OpenAiPlanner {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("OpenAiPlanner")
            .field("config", &self.config)
            .field("last_usage", &self.last_usage)
            .field("last_latency", &self.last_latency)
            .finish_non_exhaustive()
    }
}

impl OpenAiPlanner {
    /// A planner for the configuration (the base URL is checked again).
    pub fn new(mut config: OpenAiConfig) -> Result<OpenAiPlanner, PlannerError> {
        config.base_url = normalize_base_url(&config.base_url)?;
        if config.model.trim().is_empty() {
            return Err(PlannerError::Config("the model name is empty".into()));
        }
        if config.timeout.is_zero() {
            return Err(PlannerError::Config("the timeout must be positive".into()));
        }
        // Both settings are required: with `rustls-no-provider` and without
        // `rustls-webpki-roots`, ureq's defaults would panic on the first
        // https connection. ring's provider is deprecated in rustls 0.23.48
        // because it lacks post-quantum (ML-KEM) key exchange; classical
        // ECDHE is the price of not building aws-lc-rs (see Cargo.toml).
        #[allow(deprecated)]
        let provider = rustls::crypto::ring::default_provider();
        let tls = ureq::tls::TlsConfig::builder()
            .provider(ureq::tls::TlsProvider::Rustls)
            .unversioned_rustls_crypto_provider(Arc::new(provider))
            .root_certs(ureq::tls::RootCerts::PlatformVerifier)
            .build();
        let mut builder = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(config.timeout))
            .max_redirects(0)
            .user_agent(concat!("panelshield/", env!("CARGO_PKG_VERSION")))
            .tls_config(tls);
        if is_loopback_url(&config.base_url) {
            builder = builder.proxy(None);
        }
        let agent = ureq::Agent::new_with_config(builder.build());
        let session = Arc::new(Session::default());
        session
            .format
            .store(config.response_format.index(), Ordering::Relaxed);
        Ok(OpenAiPlanner {
            endpoint: config.endpoint(),
            config,
            agent,
            session,
            last_usage: None,
            last_latency: None,
            last_call: None,
            schema: None,
        })
    }

    /// A planner configured from the environment ([`OpenAiConfig::from_env`]).
    pub fn from_env() -> Result<OpenAiPlanner, PlannerError> {
        OpenAiPlanner::new(OpenAiConfig::from_env()?)
    }

    /// The configuration.
    pub fn config(&self) -> &OpenAiConfig {
        &self.config
    }

    /// The URL requests go to.
    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// Token usage of the last request, when the server reported it.
    pub fn last_usage(&self) -> Option<Usage> {
        self.last_usage
    }

    /// Wall-clock time of the last request (sent to reply read, or to the
    /// error), `None` before the first.
    pub fn last_latency(&self) -> Option<Duration> {
        self.last_latency
    }

    /// The response format requests use now: the configured one, or the
    /// form a fallback chose for this session.
    pub fn response_format(&self) -> ResponseFormat {
        ResponseFormat::from_index(self.session.format.load(Ordering::Relaxed))
    }

    /// Calls and tokens of the session so far (every clone together).
    pub fn totals(&self) -> SessionTotals {
        SessionTotals {
            calls: self.session.calls.load(Ordering::Relaxed),
            prompt_tokens: self.session.prompt_tokens.load(Ordering::Relaxed),
            completion_tokens: self.session.completion_tokens.load(Ordering::Relaxed),
        }
    }

    /// Send `panel`'s own plan schema from now on (built once per spec).
    pub fn use_panel_schema(&mut self, panel: &Panel) {
        let key = panelshield_ir::rand::fnv1a(panel.source().text().as_bytes());
        if self.schema.as_ref().is_none_or(|(k, _)| *k != key) {
            self.schema = Some((key, Arc::new(panel.model.plan_schema())));
        }
    }

    /// The JSON body of a chat-completions request for these messages, in
    /// the response format in force ([`OpenAiPlanner::response_format`]).
    pub fn request_body(&self, messages: &[Message]) -> serde_json::Value {
        self.request_body_in(messages, self.response_format())
    }

    fn request_body_in(&self, messages: &[Message], format: ResponseFormat) -> serde_json::Value {
        let mut body = serde_json::json!({
            "model": self.config.model,
            "messages": messages,
            "stream": false,
        });
        if let Some(obj) = body.as_object_mut() {
            let f = match &self.schema {
                Some((_, schema)) => format.to_json_with(schema),
                None => format.to_json(),
            };
            if let Some(f) = f {
                obj.insert("response_format".into(), f);
            }
            if let Some(t) = self.config.temperature {
                obj.insert("temperature".into(), serde_json::json!(t));
            }
            if let Some(n) = self.config.max_tokens {
                obj.insert("max_tokens".into(), serde_json::json!(n));
            }
        }
        body
    }

    /// [`OpenAiPlanner::complete`] with `schema` as the reply's schema in
    /// the schema-carrying response forms (the step-wise decoder's choice
    /// schema), instead of the plan schema.
    pub fn complete_with_schema(
        &mut self,
        messages: &[Message],
        schema: serde_json::Value,
    ) -> Result<String, PlannerError> {
        let saved = self.schema.replace((0, Arc::new(schema)));
        let out = self.complete(messages);
        self.schema = saved;
        out
    }

    /// Send the messages; the reply's message content. Records usage and
    /// latency.
    pub fn complete(&mut self, messages: &[Message]) -> Result<String, PlannerError> {
        self.complete_with_reason(messages)
            .map(|(content, _)| content)
    }

    fn complete_with_reason(
        &mut self,
        messages: &[Message],
    ) -> Result<(String, Option<String>), PlannerError> {
        self.last_usage = None;
        self.session.calls.fetch_add(1, Ordering::Relaxed);
        let started = Instant::now();
        let mut format = self.response_format();
        let mut requests = 0u32;
        let result = loop {
            let body = self.request_body_in(messages, format).to_string();
            requests += 1;
            let result = self.exchange(&body);
            // When the server rejected the form asked for, the session
            // moves to the next form; the call is retried once with it.
            if let Ok((status, _, text)) = &result
                && rejects_format(*status, text, format)
                && let Some(next) = format.fallback()
            {
                // Only the first worker to see the rejection announces it.
                let switched = self
                    .session
                    .format
                    .compare_exchange(
                        format.index(),
                        next.index(),
                        Ordering::Relaxed,
                        Ordering::Relaxed,
                    )
                    .is_ok();
                if switched {
                    let why = server_error_message(text)
                        .split_whitespace()
                        .collect::<Vec<_>>()
                        .join(" ");
                    eprintln!(
                        "panelshield: {} rejected response_format `{}` (HTTP {status}: {}); \
                         using `{}` for the rest of this session",
                        self.endpoint,
                        format.name(),
                        truncate(&why, 160),
                        next.name()
                    );
                }
                if requests > 1 {
                    break result;
                }
                format = self.response_format();
                continue;
            }
            break result;
        };
        let latency = started.elapsed();
        self.last_latency = Some(latency);
        self.last_call = Some(CallStats {
            latency_s: latency.as_secs_f64(),
            response_format: Some(format.name().to_string()),
            requests,
            ..CallStats::default()
        });
        let (status, location, text) = result?;
        if !(200..300).contains(&status) {
            return Err(backend(self.status_message(
                status,
                location.as_deref(),
                &text,
            )));
        }
        let reply = parse_completion(&text).map_err(|why| {
            backend(format!(
                "unexpected reply from {}: {why}; body: {}",
                self.endpoint,
                truncate(&text, MAX_ERROR_CHARS)
            ))
        })?;
        self.last_usage = reply.usage;
        if let Some(call) = &mut self.last_call {
            call.prompt_tokens = reply.usage.and_then(|u| u.prompt_tokens);
            call.completion_tokens = reply.usage.and_then(|u| u.completion_tokens);
            call.finish_reason = reply.finish_reason.clone();
        }
        if let Some(u) = reply.usage {
            self.session
                .prompt_tokens
                .fetch_add(u.prompt_tokens.unwrap_or(0), Ordering::Relaxed);
            self.session
                .completion_tokens
                .fetch_add(u.completion_tokens.unwrap_or(0), Ordering::Relaxed);
        }
        match reply.content {
            Some(c) => Ok((c, reply.finish_reason)),
            None => Err(PlannerError::Malformed {
                raw: reply.refusal.clone().unwrap_or_default(),
                error: match reply.refusal {
                    Some(r) => format!("the model refused: {}", truncate(&r, MAX_ERROR_CHARS)),
                    None => "the reply has no message content".into(),
                },
            }),
        }
    }

    /// One POST; (status, Location header, body text).
    fn exchange(&self, body: &str) -> Result<(u16, Option<String>, String), PlannerError> {
        let mut req = self
            .agent
            .post(&self.endpoint)
            .header("Content-Type", "application/json")
            .header("Accept", "application/json");
        if let Some(key) = &self.config.api_key {
            req = req.header("Authorization", format!("Bearer {key}"));
        }
        let mut resp = req.send(body).map_err(|e| self.transport_error(e))?;
        let status = resp.status().as_u16();
        let location = resp
            .headers()
            .get("location")
            .and_then(|v| v.to_str().ok())
            .map(str::to_string);
        let text = resp
            .body_mut()
            .with_config()
            .limit(MAX_BODY_BYTES)
            .lossy_utf8(true)
            .read_to_string()
            .map_err(|e| self.transport_error(e))?;
        Ok((status, location, text))
    }

    fn transport_error(&self, e: ureq::Error) -> PlannerError {
        let timeout = PlannerError::Backend {
            reason: format!(
                "{}: no answer within {} s",
                self.endpoint,
                self.config.timeout.as_secs_f64()
            ),
            timed_out: true,
        };
        let ep = &self.endpoint;
        match e {
            ureq::Error::Timeout(_) => timeout,
            ureq::Error::Io(io) => match io.kind() {
                std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock => timeout,
                std::io::ErrorKind::ConnectionRefused => backend(format!(
                    "connection refused: no server is listening at {ep}"
                )),
                _ => backend(format!("{ep}: {io}")),
            },
            ureq::Error::HostNotFound => backend(format!("{ep}: host not found")),
            ureq::Error::ConnectionFailed => backend(format!("{ep}: could not connect")),
            ureq::Error::BodyExceedsLimit(n) => {
                backend(format!("{ep}: the reply exceeds {n} bytes"))
            }
            other => backend(format!("{ep}: {other}")),
        }
    }

    fn status_message(&self, status: u16, location: Option<&str>, body: &str) -> String {
        let reason = http_reason(status);
        let mut m = format!("HTTP {status}{reason} from {}", self.endpoint);
        if (300..400).contains(&status) {
            match location {
                Some(l) => {
                    m.push_str(&format!(
                        ": redirected to {l}; set the base URL to the final address"
                    ));
                }
                None => m.push_str(": redirect not followed"),
            }
            return m;
        }
        let detail = server_error_message(body);
        if !detail.is_empty() {
            m.push_str(": ");
            m.push_str(&truncate(&detail, MAX_ERROR_CHARS));
        }
        let hint = match status {
            401 | 403 => Some(format!(
                "check the API key ({ENV_API_KEY} or {ENV_OPENAI_API_KEY})"
            )),
            404 => Some(format!(
                "check the base URL (it must include the API prefix, e.g. /v1) and the model \
                 name `{}`",
                self.config.model
            )),
            400 | 422 | 500 if rejects_format(status, body, self.response_format()) => {
                Some(format!(
                    "if the server does not support this response format, set \
                     {ENV_RESPONSE_FORMAT}=json_object_schema, json_object or none"
                ))
            }
            _ => None,
        };
        if let Some(h) = hint {
            m.push_str(&format!(" ({h})"));
        }
        m
    }
}

impl Planner for OpenAiPlanner {
    fn name(&self) -> String {
        format!("openai:{}", self.config.model)
    }

    fn evidence(&mut self, panel: &Panel, instruction: &str, k: usize) -> Vec<Evidence> {
        crate::evidence::retrieve(panel, instruction, k)
    }

    fn propose(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlannerError> {
        self.last_call = None;
        self.use_panel_schema(req.panel);
        let messages = build_messages(req);
        let (content, finish) = self.complete_with_reason(&messages)?;
        let parsed = plan_from_reply(&content);
        if finish.as_deref() == Some("length") {
            // A cut-off reply is never a plan, even when its prefix parses.
            let limit = self.config.max_tokens.map_or_else(
                || "the server's limit".to_string(),
                |n| format!("max_tokens = {n}"),
            );
            let why = match parsed {
                Err(PlannerError::Malformed { error, .. }) => format!("{error}; "),
                _ => String::new(),
            };
            return Err(PlannerError::Malformed {
                raw: content,
                error: format!(
                    "{why}the reply was cut off at the token limit ({limit}; finish_reason = length)"
                ),
            });
        }
        parsed
    }

    fn last_call(&self) -> Option<CallStats> {
        self.last_call.clone()
    }
}

/// What the planner takes from a chat completion.
struct Completion {
    content: Option<String>,
    refusal: Option<String>,
    finish_reason: Option<String>,
    usage: Option<Usage>,
}

/// Pick `choices[0].message` and `usage` out of a chat-completion body.
fn parse_completion(text: &str) -> Result<Completion, String> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("the body is not JSON ({e})"))?;
    let choice = v
        .get("choices")
        .and_then(|c| c.get(0))
        .ok_or("no choices[0]")?;
    let message = choice.get("message").ok_or("no choices[0].message")?;
    let content = match message.get("content") {
        Some(serde_json::Value::String(s)) => Some(s.clone()),
        // Content parts: concatenate the text parts.
        Some(serde_json::Value::Array(parts)) => Some(
            parts
                .iter()
                .filter_map(|p| p.get("text").and_then(|t| t.as_str()))
                .collect::<String>(),
        ),
        Some(serde_json::Value::Null) | None => None,
        Some(other) => return Err(format!("choices[0].message.content is {other}")),
    };
    let refusal = message
        .get("refusal")
        .and_then(|r| r.as_str())
        .map(str::to_string);
    let finish_reason = choice
        .get("finish_reason")
        .and_then(|r| r.as_str())
        .map(str::to_string);
    let usage = v.get("usage").filter(|u| u.is_object()).map(|u| Usage {
        prompt_tokens: u.get("prompt_tokens").and_then(|x| x.as_u64()),
        completion_tokens: u.get("completion_tokens").and_then(|x| x.as_u64()),
        total_tokens: u.get("total_tokens").and_then(|x| x.as_u64()),
    });
    Ok(Completion {
        content,
        refusal,
        finish_reason,
        usage,
    })
}

/// The message of an error body: `error.message`, `error` (a string) or
/// `message` of a JSON body; else the body text itself, whitespace folded.
fn server_error_message(body: &str) -> String {
    if let Ok(v) = serde_json::from_str::<serde_json::Value>(body) {
        let msg = v
            .get("error")
            .and_then(|e| e.get("message").or(Some(e)))
            .and_then(|m| m.as_str())
            .or_else(|| v.get("message").and_then(|m| m.as_str()));
        if let Some(m) = msg {
            return m.trim().to_string();
        }
    }
    body.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// At most `max` characters of `s`, with an ellipsis when cut.
fn truncate(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        None => s.to_string(),
        Some((i, _)) => format!("{}… ({} bytes in all)", &s[..i], s.len()),
    }
}

fn http_reason(status: u16) -> &'static str {
    match status {
        301 => " Moved Permanently",
        302 => " Found",
        307 => " Temporary Redirect",
        308 => " Permanent Redirect",
        400 => " Bad Request",
        401 => " Unauthorized",
        403 => " Forbidden",
        404 => " Not Found",
        408 => " Request Timeout",
        413 => " Payload Too Large",
        422 => " Unprocessable Entity",
        429 => " Too Many Requests",
        500 => " Internal Server Error",
        502 => " Bad Gateway",
        503 => " Service Unavailable",
        504 => " Gateway Timeout",
        _ => "",
    }
}

/// A transport failure naming the endpoint (not a timeout).
fn backend(reason: String) -> PlannerError {
    PlannerError::Backend {
        reason,
        timed_out: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> + use<> {
        let map: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| map.get(k).cloned()
    }

    #[test]
    fn config_requires_a_model() {
        let e = OpenAiConfig::builder()
            .build_with(env(&[(ENV_BASE_URL, "http://127.0.0.1:1/v1")]))
            .unwrap_err();
        assert!(
            matches!(&e, PlannerError::Config(m) if m.contains(ENV_MODEL)),
            "{e}"
        );
        // An empty variable is unset.
        let e = OpenAiConfig::builder()
            .build_with(env(&[
                (ENV_BASE_URL, "http://127.0.0.1:1/v1"),
                (ENV_MODEL, " "),
            ]))
            .unwrap_err();
        assert!(matches!(e, PlannerError::Config(_)));
    }

    #[test]
    fn openai_url_is_assumed_only_for_an_openai_key() {
        let c = OpenAiConfig::builder()
            .build_with(env(&[
                (ENV_MODEL, "gpt-4o"),
                (ENV_OPENAI_API_KEY, "sk-test"),
            ]))
            .expect("config");
        assert_eq!(c.base_url, OPENAI_BASE_URL);
        assert_eq!(c.api_key.as_deref(), Some("sk-test"));
        assert_eq!(c.endpoint(), "https://api.openai.com/v1/chat/completions");

        for pairs in [
            &[(ENV_MODEL, "m"), (ENV_API_KEY, "k")][..],
            &[(ENV_MODEL, "m")][..],
        ] {
            let e = OpenAiConfig::builder().build_with(env(pairs)).unwrap_err();
            assert!(
                matches!(&e, PlannerError::Config(m) if m.contains(ENV_BASE_URL)),
                "{e}"
            );
        }
        let e = OpenAiConfig::builder()
            .api_key("k")
            .build_with(env(&[(ENV_MODEL, "m"), (ENV_OPENAI_API_KEY, "sk")]))
            .unwrap_err();
        assert!(
            matches!(e, PlannerError::Config(_)),
            "an explicit key is not OpenAI's"
        );
    }

    #[test]
    fn explicit_values_win_over_the_environment() {
        let c = OpenAiConfig::builder()
            .base_url("http://localhost:8080/v1/")
            .model("llama")
            .api_key("explicit")
            .timeout(Duration::from_millis(300))
            .temperature(0.0)
            .max_tokens(512)
            .response_format(ResponseFormat::JsonObject)
            .build_with(env(&[
                (ENV_BASE_URL, "http://other/v1"),
                (ENV_MODEL, "other"),
                (ENV_API_KEY, "env"),
                (ENV_TIMEOUT_SECS, "9"),
                (ENV_TEMPERATURE, "1"),
                (ENV_MAX_TOKENS, "9"),
                (ENV_RESPONSE_FORMAT, "none"),
            ]))
            .expect("config");
        assert_eq!(c.base_url, "http://localhost:8080/v1");
        assert_eq!(c.model, "llama");
        assert_eq!(c.api_key.as_deref(), Some("explicit"));
        assert_eq!(c.timeout, Duration::from_millis(300));
        assert_eq!(c.temperature, Some(0.0));
        assert_eq!(c.max_tokens, Some(512));
        assert_eq!(c.response_format, ResponseFormat::JsonObject);
        assert!(
            !format!("{c:?}").contains("explicit"),
            "Debug shows the key"
        );
    }

    #[test]
    fn environment_values_are_parsed_and_checked() {
        let base = [
            (ENV_BASE_URL, "http://127.0.0.1:11434/v1/chat/completions"),
            (ENV_MODEL, "qwen"),
        ];
        let with = |extra: &[(&str, &str)]| {
            let mut all = base.to_vec();
            all.extend_from_slice(extra);
            OpenAiConfig::builder().build_with(env(&all))
        };
        let c = with(&[
            (ENV_TIMEOUT_SECS, "2.5"),
            (ENV_TEMPERATURE, "0.2"),
            (ENV_MAX_TOKENS, "800"),
            (ENV_RESPONSE_FORMAT, "JSON_OBJECT"),
        ])
        .expect("config");
        assert_eq!(c.base_url, "http://127.0.0.1:11434/v1");
        assert_eq!(c.api_key, None);
        assert_eq!(c.timeout, Duration::from_millis(2500));
        assert_eq!(c.temperature, Some(0.2));
        assert_eq!(c.max_tokens, Some(800));
        assert_eq!(c.response_format, ResponseFormat::JsonObject);
        assert_eq!(with(&[]).expect("config").timeout, DEFAULT_TIMEOUT);
        for bad in [
            (ENV_TIMEOUT_SECS, "soon"),
            (ENV_TIMEOUT_SECS, "0"),
            (ENV_TIMEOUT_SECS, "-1"),
            (ENV_TIMEOUT_SECS, "inf"),
            (ENV_TEMPERATURE, "hot"),
            (ENV_TEMPERATURE, "3"),
            (ENV_MAX_TOKENS, "0"),
            (ENV_MAX_TOKENS, "lots"),
            (ENV_RESPONSE_FORMAT, "xml"),
            (ENV_BASE_URL, "ftp://x/v1"),
            (ENV_BASE_URL, "http:///v1"),
            (ENV_BASE_URL, "127.0.0.1:8080/v1"),
        ] {
            let mut all = base.to_vec();
            all.retain(|(k, _)| *k != bad.0);
            all.push(bad);
            let r = OpenAiConfig::builder().build_with(env(&all));
            assert!(matches!(r, Err(PlannerError::Config(_))), "{bad:?}: {r:?}");
        }
    }

    #[test]
    fn loopback_detection() {
        for u in [
            "http://127.0.0.1:8080/v1",
            "http://localhost/v1",
            "http://LOCALHOST:1",
            "http://[::1]:8080/v1",
            "http://127.1.2.3",
            "http://user@127.0.0.1:9/v1",
        ] {
            assert!(is_loopback_url(u), "{u}");
        }
        for u in [
            "https://api.openai.com/v1",
            "http://10.0.0.1/v1",
            "http://[::2]/v1",
        ] {
            assert!(!is_loopback_url(u), "{u}");
        }
    }

    #[test]
    fn request_body_has_model_messages_and_format() {
        let mk = |f| {
            OpenAiPlanner::new(
                OpenAiConfig::builder()
                    .base_url("http://127.0.0.1:9/v1")
                    .model("m")
                    .response_format(f)
                    .build_with(env(&[]))
                    .expect("config"),
            )
            .expect("planner")
        };
        let msgs = [Message::system("s"), Message::user("u")];
        let b = mk(ResponseFormat::JsonSchema).request_body(&msgs);
        assert_eq!(b["model"], "m");
        assert_eq!(b["messages"][0]["role"], "system");
        assert_eq!(b["messages"][1]["content"], "u");
        assert_eq!(b["response_format"]["type"], "json_schema");
        assert_eq!(b["response_format"]["json_schema"]["name"], "plan");
        assert_eq!(b["response_format"]["json_schema"]["strict"], false);
        assert_eq!(
            b["response_format"]["json_schema"]["schema"],
            plan_json_schema()
        );
        assert!(b.get("temperature").is_none() && b.get("max_tokens").is_none());
        let b = mk(ResponseFormat::JsonObject).request_body(&msgs);
        assert_eq!(
            b["response_format"],
            serde_json::json!({"type": "json_object"})
        );
        let b = mk(ResponseFormat::None).request_body(&msgs);
        assert!(b.get("response_format").is_none());
        assert_eq!(mk(ResponseFormat::None).name(), "openai:m");
        // Once a panel is known, both schema-carrying forms send its own
        // schema: its controls are consts, a control it lacks is absent.
        let vfd = Panel::load("vfd").expect("vfd");
        let own = vfd.model.plan_schema();
        for (f, at) in [
            (
                ResponseFormat::JsonSchema,
                "/response_format/json_schema/schema",
            ),
            (ResponseFormat::JsonObjectSchema, "/response_format/schema"),
        ] {
            let mut p = mk(f);
            p.use_panel_schema(&vfd);
            let b = p.request_body(&msgs);
            assert_eq!(b.pointer(at), Some(&own), "{f:?}");
        }
        assert!(own.to_string().contains("\"speed_knob\""));
    }

    #[test]
    fn completion_bodies() {
        let c = parse_completion(
            r#"{"choices":[{"message":{"role":"assistant","content":"x"},"finish_reason":"stop"}],
                "usage":{"prompt_tokens":3,"completion_tokens":1,"total_tokens":4}}"#,
        )
        .expect("completion");
        assert_eq!(c.content.as_deref(), Some("x"));
        assert_eq!(c.finish_reason.as_deref(), Some("stop"));
        assert_eq!(
            c.usage,
            Some(Usage {
                prompt_tokens: Some(3),
                completion_tokens: Some(1),
                total_tokens: Some(4)
            })
        );
        let c = parse_completion(
            r#"{"choices":[{"message":{"content":[{"type":"text","text":"a"},{"type":"text","text":"b"}]}}]}"#,
        )
        .expect("completion");
        assert_eq!(c.content.as_deref(), Some("ab"));
        assert_eq!(c.usage, None);
        let c = parse_completion(r#"{"choices":[{"message":{"content":null,"refusal":"no"}}]}"#)
            .expect("completion");
        assert_eq!((c.content, c.refusal.as_deref()), (None, Some("no")));
        for bad in [
            "",
            "<html>",
            "{}",
            r#"{"choices":[]}"#,
            r#"{"choices":[{}]}"#,
        ] {
            assert!(parse_completion(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn error_messages_are_extracted_and_truncated() {
        assert_eq!(
            server_error_message(r#"{"error":{"message":"bad key","type":"x"}}"#),
            "bad key"
        );
        assert_eq!(
            server_error_message(r#"{"error":"model not found"}"#),
            "model not found"
        );
        assert_eq!(server_error_message("  upstream\n  died "), "upstream died");
        let long = "é".repeat(1000);
        let t = truncate(&long, 10);
        assert!(
            t.starts_with(&"é".repeat(10)) && t.contains("2000 bytes"),
            "{t}"
        );
        assert_eq!(truncate("short", 10), "short");
    }
}
