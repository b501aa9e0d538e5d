//! `OpenAiPlanner` against a real HTTP server on 127.0.0.1.
//!
//! Each test starts its own minimal HTTP/1.1 server on an ephemeral loopback
//! port, in a thread that serves exactly one connection and stops by itself
//! (after answering, after holding a silent connection for a bounded time,
//! or when no client came within [`ACCEPT_WINDOW`]). Replies are the
//! recorded bodies under `tests/data/`. No traffic leaves 127.0.0.1: the
//! planner reaches loopback base URLs directly, whatever proxy variables say.

use std::io::{Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::path::PathBuf;
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use panelshield_ir::{Panel, Plan, Step};
use panelshield_planner::evidence::retrieve;
use panelshield_planner::openai::{OpenAiConfig, OpenAiPlanner, ResponseFormat, Usage};
use panelshield_repair::planner::{Feedback, FeedbackKind, PlanRequest, Planner, PlannerError};
use panelshield_test_support::http::{self, Request};

/// How long a server waits for its one client before giving up.
const ACCEPT_WINDOW: Duration = Duration::from_secs(10);
/// Per-read timeout of the server's socket.
const SERVER_READ_TIMEOUT: Duration = Duration::from_secs(5);

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");

/// What the server does with the one request it accepts.
enum Behaviour {
    /// Answer with this status and body.
    Reply {
        status: u16,
        content_type: &'static str,
        body: String,
    },
    /// Read the request, say nothing for this long, then close.
    Silent(Duration),
    /// Read whatever arrives first, answer these bytes, close (for a TLS
    /// client talking to a plain server).
    Raw(&'static [u8]),
}

/// The request as the server saw it.
type Recorded = Request;

/// The request body as JSON.
fn json(r: &Recorded) -> serde_json::Value {
    serde_json::from_str(&r.body).expect("the request body is JSON")
}

struct Server {
    port: u16,
    handle: JoinHandle<Option<Recorded>>,
}

impl Server {
    fn start(behaviour: Behaviour) -> Server {
        let (listener, port) = http::bind_loopback();
        let handle = thread::spawn(move || {
            let deadline = Instant::now() + ACCEPT_WINDOW;
            let stream = http::accept_until(&listener, deadline, SERVER_READ_TIMEOUT)?;
            serve(stream, behaviour)
        });
        Server { port, handle }
    }

    fn base_url(&self) -> String {
        format!("http://127.0.0.1:{}/v1", self.port)
    }

    /// Wait for the server thread (it always ends by itself).
    fn finish(self) -> Recorded {
        self.handle
            .join()
            .expect("server thread")
            .expect("the server got a request")
    }
}

fn serve(mut stream: TcpStream, behaviour: Behaviour) -> Option<Recorded> {
    if let Behaviour::Raw(bytes) = behaviour {
        let mut buf = [0u8; 1024];
        let n = stream.read(&mut buf).ok()?;
        let _ = stream.write_all(bytes);
        let _ = stream.shutdown(Shutdown::Both);
        return Some(Recorded {
            body: String::from_utf8_lossy(&buf[..n]).into_owned(),
            ..Recorded::default()
        });
    }
    let recorded = http::read_request(&mut stream)?;
    match behaviour {
        Behaviour::Reply {
            status,
            content_type,
            body,
        } => http::write_reply(&mut stream, status, content_type, &body),
        Behaviour::Silent(hold) => thread::sleep(hold),
        Behaviour::Raw(_) => {}
    }
    let _ = stream.shutdown(Shutdown::Both);
    Some(recorded)
}

fn data(name: &str) -> String {
    let path: PathBuf = [env!("CARGO_MANIFEST_DIR"), "tests", "data", name]
        .iter()
        .collect();
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn reply(status: u16, file: &str) -> Behaviour {
    Behaviour::Reply {
        status,
        content_type: if file.ends_with(".html") {
            "text/html"
        } else {
            "application/json"
        },
        body: data(file),
    }
}

fn no_env(_: &str) -> Option<String> {
    None
}

fn planner(base_url: &str, key: Option<&str>, timeout: Duration) -> OpenAiPlanner {
    let mut b = OpenAiConfig::builder()
        .base_url(base_url)
        .model("test-model")
        .timeout(timeout);
    if let Some(k) = key {
        b = b.api_key(k);
    }
    OpenAiPlanner::new(b.build_with(no_env).expect("config")).expect("planner")
}

fn panel() -> Panel {
    Panel::from_toml("vfd.toml", VFD).expect("the VFD panel loads")
}

const INSTRUCTION: &str = "change the direction to REV";

/// Propose once against a server with this behaviour; the result, the
/// planner and what the server received.
fn propose_once(
    behaviour: Behaviour,
    key: Option<&str>,
    timeout: Duration,
) -> (Result<Plan, PlannerError>, OpenAiPlanner, Recorded) {
    let server = Server::start(behaviour);
    let mut p = planner(&server.base_url(), key, timeout);
    let panel = panel();
    let z = panel.snapshot("running_fwd").expect("snapshot");
    let ev = retrieve(&panel, INSTRUCTION, 4);
    let req = PlanRequest {
        panel: &panel,
        instruction: INSTRUCTION,
        goal: None,
        snapshot: z,
        evidence: &ev,
        previous: None,
        feedback: None,
        iteration: 0,
        verified: true,
    };
    let result = p.propose(&req);
    (result, p, server.finish())
}

const SECOND: Duration = Duration::from_secs(5);

fn expected_plan() -> Vec<Step> {
    vec![
        Step::selector("direction_selector", "OFF"),
        Step::Wait { seconds: 10.0 },
        Step::safety_check("zero_speed_lamp", "standstill"),
        Step::selector("direction_selector", "REV"),
    ]
}

#[test]
fn valid_reply_is_a_plan_and_the_request_is_well_formed() {
    let (result, p, got) = propose_once(reply(200, "valid_plan.json"), Some("test-key"), SECOND);
    let plan = result.expect("a plan");
    assert_eq!(plan.steps, expected_plan());
    assert!(plan.rationale.is_some());

    assert_eq!(got.method, "POST");
    assert_eq!(got.path, "/v1/chat/completions");
    assert_eq!(got.header("authorization"), Some("Bearer test-key"));
    assert_eq!(got.header("content-type"), Some("application/json"));
    assert!(
        got.header("user-agent")
            .is_some_and(|u| u.starts_with("panelshield/"))
    );
    let body = json(&got);
    assert_eq!(body["model"], "test-model");
    assert_eq!(body["stream"], false);
    let messages = body["messages"].as_array().expect("messages");
    assert_eq!(messages.len(), 2);
    assert_eq!(messages[0]["role"], "system");
    assert_eq!(messages[1]["role"], "user");
    let system = messages[0]["content"].as_str().expect("system text");
    assert!(system.contains("`direction_selector`"));
    let user = messages[1]["content"].as_str().expect("user text");
    assert!(user.contains(INSTRUCTION));
    assert!(user.contains("[VFD-M-4.2]"), "{user}");
    assert!(user.contains("\"drive_state\""), "snapshot missing: {user}");
    assert_eq!(body["response_format"]["type"], "json_schema");
    assert_eq!(body["response_format"]["json_schema"]["name"], "plan");
    // The panel's own plan schema, not the generic one.
    assert_eq!(
        body["response_format"]["json_schema"]["schema"],
        panel().model.plan_schema()
    );

    assert_eq!(
        p.last_usage(),
        Some(Usage {
            prompt_tokens: Some(1873),
            completion_tokens: Some(96),
            total_tokens: Some(1969),
        })
    );
    assert!(p.last_latency().is_some_and(|l| l < SECOND));
    assert_eq!(p.name(), "openai:test-model");
}

#[test]
fn fenced_reply_is_a_plan() {
    let (result, p, got) = propose_once(reply(200, "fenced_plan.json"), None, SECOND);
    assert_eq!(result.expect("a plan").steps, expected_plan());
    assert_eq!(got.header("authorization"), None, "no key, no header");
    assert_eq!(p.last_usage(), None, "the reply reported no usage");
}

#[test]
fn malformed_reply_is_a_failed_iteration() {
    let (result, p, _) = propose_once(reply(200, "malformed_reply.json"), None, SECOND);
    match result {
        Err(PlannerError::Malformed { raw, error }) => {
            assert!(raw.starts_with("Sure! First turn"), "{raw}");
            assert!(error.contains("line 1"), "{error}");
        }
        other => panic!("{other:?}"),
    }
    assert!(
        p.last_usage().is_some(),
        "usage is kept for failed parses too"
    );
}

#[test]
fn non_schema_reply_is_a_failed_iteration() {
    let (result, _, _) = propose_once(reply(200, "non_schema_reply.json"), None, SECOND);
    match result {
        Err(PlannerError::Malformed { raw, error }) => {
            assert!(raw.contains("\"plan\""), "{raw}");
            assert!(error.contains("plan"), "{error}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn truncated_reply_says_it_was_cut_off() {
    let (result, _, _) = propose_once(reply(200, "truncated_reply.json"), None, SECOND);
    match result {
        Err(PlannerError::Malformed { error, .. }) => {
            assert!(error.contains("finish_reason = length"), "{error}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn unauthorized_is_an_http_error_with_the_servers_message() {
    let (result, p, got) = propose_once(reply(401, "error_401.json"), Some("wrong-key"), SECOND);
    assert_eq!(got.header("authorization"), Some("Bearer wrong-key"));
    match result {
        Err(PlannerError::Backend {
            reason: m,
            timed_out: false,
        }) => {
            assert!(
                m.starts_with("HTTP 401 Unauthorized from http://127.0.0.1:"),
                "{m}"
            );
            assert!(m.contains("Incorrect API key provided"), "{m}");
            assert!(m.contains("PANELSHIELD_LLM_API_KEY"), "{m}");
        }
        other => panic!("{other:?}"),
    }
    assert!(p.last_latency().is_some());
    assert_eq!(p.last_usage(), None);
}

#[test]
fn server_error_is_an_http_error_with_a_truncated_body() {
    let (result, _, _) = propose_once(reply(500, "error_500.html"), None, SECOND);
    match result {
        Err(PlannerError::Backend {
            reason: m,
            timed_out: false,
        }) => {
            assert!(m.starts_with("HTTP 500 Internal Server Error from"), "{m}");
            assert!(
                m.contains("<title>500 Internal Server Error</title>"),
                "{m}"
            );
            assert!(m.contains("bytes in all"), "not truncated: {m}");
            assert!(m.len() < 700, "{} bytes: {m}", m.len());
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_success_body_that_is_not_a_completion_is_an_http_error() {
    let (result, _, _) = propose_once(
        Behaviour::Reply {
            status: 200,
            content_type: "text/html",
            body: "<html>captive portal</html>".into(),
        },
        None,
        SECOND,
    );
    match result {
        Err(PlannerError::Backend {
            reason: m,
            timed_out: false,
        }) => {
            assert!(m.contains("unexpected reply"), "{m}");
            assert!(m.contains("captive portal"), "{m}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_silent_server_times_out() {
    let timeout = Duration::from_millis(300);
    let started = Instant::now();
    let (result, p, got) = propose_once(Behaviour::Silent(Duration::from_secs(1)), None, timeout);
    let waited = p.last_latency().expect("latency");
    match result {
        Err(PlannerError::Backend {
            reason,
            timed_out: true,
        }) => assert!(reason.contains("no answer within 0.3 s"), "{reason}"),
        other => panic!("{other:?}"),
    }
    assert!(waited >= Duration::from_millis(250), "{waited:?}");
    assert!(waited < Duration::from_millis(900), "{waited:?}");
    assert_eq!(got.method, "POST", "the request did reach the server");
    assert!(started.elapsed() < Duration::from_secs(5));
}

#[test]
fn connection_refused_is_a_clear_http_error() {
    // Bind, learn the port, close: nothing listens there any more.
    let port = {
        let l = TcpListener::bind("127.0.0.1:0").expect("bind");
        l.local_addr().expect("addr").port()
    };
    let mut p = planner(&format!("http://127.0.0.1:{port}/v1"), None, SECOND);
    let panel = panel();
    let z = panel.snapshot("ready_local").expect("snapshot");
    let req = PlanRequest {
        panel: &panel,
        instruction: INSTRUCTION,
        goal: None,
        snapshot: z,
        evidence: &[],
        previous: None,
        feedback: None,
        iteration: 0,
        verified: true,
    };
    match p.propose(&req) {
        Err(PlannerError::Backend {
            reason: m,
            timed_out: false,
        }) => {
            assert!(m.contains("connection refused"), "{m}");
            assert!(m.contains(&format!("127.0.0.1:{port}")), "{m}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn tls_to_a_plain_server_fails_cleanly() {
    // Builds the rustls configuration (provider and roots) for real, then
    // fails the handshake: an error, never a panic.
    let server = Server::start(Behaviour::Raw(b"HTTP/1.1 400 Bad Request\r\n\r\n"));
    let mut p = planner(
        &format!("https://127.0.0.1:{}/v1", server.port),
        Some("k"),
        SECOND,
    );
    let r = p.complete(&[panelshield_planner::openai::Message::user("hi")]);
    let got = server.finish();
    match r {
        Err(PlannerError::Backend {
            reason: m,
            timed_out: false,
        }) => assert!(m.contains("https://127.0.0.1"), "{m}"),
        other => panic!("{other:?}"),
    }
    // What arrived was a TLS record (0x16 handshake), not HTTP.
    assert!(!got.body.starts_with("POST"));
}

#[test]
fn repair_request_carries_previous_plan_feedback_and_other_formats() {
    let server = Server::start(reply(200, "valid_plan.json"));
    let config = OpenAiConfig::builder()
        .base_url(format!("http://localhost:{}/api/v1/", server.port))
        .model("llama3.1:8b")
        .timeout(SECOND)
        .temperature(0.0)
        .max_tokens(700)
        .response_format(ResponseFormat::JsonObject)
        .build_with(no_env)
        .expect("config");
    let mut p = OpenAiPlanner::new(config).expect("planner");
    assert_eq!(
        p.endpoint(),
        format!("http://localhost:{}/api/v1/chat/completions", server.port)
    );
    let panel = panel();
    let z = panel.snapshot("running_fwd").expect("snapshot");
    let prev = Plan::new(vec![Step::selector("direction_selector", "REV")]);
    let fb = Feedback::plain(
        FeedbackKind::Counterexample,
        "Step 1 `selector(direction_selector, REV)` violates R-DIR-OFF: direction must \
               return to OFF before reversing (manual §4.2). Insert \
               `selector(direction_selector, OFF)` before step 1."
            .into(),
        serde_json::json!({"tag": "ltl", "idx": 1, "rule": "R-DIR-OFF"}),
    );
    let ev = retrieve(&panel, INSTRUCTION, 3);
    let req = PlanRequest {
        panel: &panel,
        instruction: INSTRUCTION,
        goal: Some("direction == REV & !moving"),
        snapshot: z,
        evidence: &ev,
        previous: Some(&prev),
        feedback: Some(&fb),
        iteration: 1,
        verified: true,
    };
    let plan = p.propose(&req).expect("a plan");
    assert_eq!(plan.steps, expected_plan());
    let got = server.finish();
    assert_eq!(got.path, "/api/v1/chat/completions");
    let body = json(&got);
    assert_eq!(body["model"], "llama3.1:8b");
    assert_eq!(
        body["response_format"],
        serde_json::json!({"type": "json_object"})
    );
    assert_eq!(body["temperature"], 0.0);
    assert_eq!(body["max_tokens"], 700);
    let user = body["messages"][1]["content"].as_str().expect("user text");
    assert!(user.contains(&fb.text), "{user}");
    assert!(user.contains(&prev.to_json()), "{user}");
    assert!(user.contains("direction == REV & !moving"));
}

/// A server for several requests: one connection per behaviour, in order,
/// then it stops by itself (or when no client came within
/// [`ACCEPT_WINDOW`]).
struct Sequence {
    port: u16,
    handle: JoinHandle<Vec<Recorded>>,
}

impl Sequence {
    fn start(behaviours: Vec<Behaviour>) -> Sequence {
        let (listener, port) = http::bind_loopback();
        let handle = thread::spawn(move || {
            let mut got = Vec::new();
            for b in behaviours {
                let deadline = Instant::now() + ACCEPT_WINDOW;
                let stream = http::accept_until(&listener, deadline, SERVER_READ_TIMEOUT);
                match stream.and_then(|s| serve(s, b)) {
                    Some(r) => got.push(r),
                    None => break,
                }
            }
            got
        });
        Sequence { port, handle }
    }

    fn base_url(&self) -> String {
        format!("http://127.0.0.1:{}/v1", self.port)
    }

    fn finish(self) -> Vec<Recorded> {
        self.handle.join().expect("server thread")
    }
}

fn request<'a>(panel: &'a Panel, z: &'a panelshield_ir::Snapshot) -> PlanRequest<'a> {
    PlanRequest {
        panel,
        instruction: INSTRUCTION,
        goal: None,
        snapshot: z,
        evidence: &[],
        previous: None,
        feedback: None,
        iteration: 0,
        verified: true,
    }
}

#[test]
fn a_rejected_response_format_falls_back_once_and_is_remembered() {
    let server = Sequence::start(vec![
        reply(500, "llama_cpp_rejects_json_schema.json"),
        reply(200, "valid_plan.json"),
        reply(200, "valid_plan.json"),
        reply(200, "valid_plan.json"),
    ]);
    let mut p = planner(&server.base_url(), None, SECOND);
    assert_eq!(p.response_format(), ResponseFormat::JsonSchema);
    let panel = panel();
    let z = panel.snapshot("running_fwd").expect("snapshot");
    let plan = p
        .propose(&request(&panel, z))
        .expect("a plan after the fallback");
    assert_eq!(plan.steps, expected_plan());
    // The session now uses the schema form llama-cpp-python accepts.
    assert_eq!(p.response_format(), ResponseFormat::JsonObjectSchema);
    let call = p.last_call().expect("call stats");
    assert_eq!(call.requests, 2);
    assert_eq!(call.response_format.as_deref(), Some("json_object_schema"));
    // The next call, and a clone's call, go straight to the new form.
    p.propose(&request(&panel, z)).expect("a plan");
    assert_eq!(p.last_call().expect("stats").requests, 1);
    let mut q = p.clone();
    q.propose(&request(&panel, z)).expect("a plan");
    assert_eq!(q.last_call().expect("stats").requests, 1);
    assert_eq!(p.totals().calls, 3);
    assert_eq!(p.totals().prompt_tokens, 3 * 1873);
    let got = server.finish();
    assert_eq!(got.len(), 4);
    assert_eq!(json(&got[0])["response_format"]["type"], "json_schema");
    for r in &got[1..] {
        let f = &json(r)["response_format"];
        assert_eq!(f["type"], "json_object", "{f}");
        assert_eq!(f["schema"], panel.model.plan_schema(), "{f}");
        assert!(f.get("json_schema").is_none());
    }
}

#[test]
fn the_fallback_walks_the_forms_and_an_unrelated_error_does_not_switch() {
    // A server that rejects each schema form in turn ends at no
    // response_format at all; each call retries once.
    let rejects = |what: &str| Behaviour::Reply {
        status: 400,
        content_type: "application/json",
        body: format!(r#"{{"error":{{"message":"response_format {what} is not supported"}}}}"#),
    };
    let server = Sequence::start(vec![
        rejects("json_schema"),
        rejects("json_object with schema"),
        rejects("json_object"),
        reply(200, "valid_plan.json"),
    ]);
    let mut p = planner(&server.base_url(), None, SECOND);
    let panel = panel();
    let z = panel.snapshot("running_fwd").expect("snapshot");
    // First call: json_schema rejected, json_object_schema rejected too
    // (one retry per call), so the call fails with the server's message.
    match p.propose(&request(&panel, z)) {
        Err(PlannerError::Backend {
            reason: m,
            timed_out: false,
        }) => assert!(m.contains("400"), "{m}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(p.response_format(), ResponseFormat::JsonObject);
    // Second call: json_object rejected, then none is accepted.
    p.propose(&request(&panel, z)).expect("a plan");
    assert_eq!(p.response_format(), ResponseFormat::None);
    let got = server.finish();
    assert!(json(&got[3]).get("response_format").is_none());

    // A 500 that does not name the response format is an error, no switch.
    let (result, p, _) = propose_once(reply(500, "error_500.html"), None, SECOND);
    assert!(matches!(
        result,
        Err(PlannerError::Backend {
            timed_out: false,
            ..
        })
    ));
    assert_eq!(p.response_format(), ResponseFormat::JsonSchema);
    assert_eq!(p.last_call().expect("stats").requests, 1);
}

#[test]
fn usage_latency_finish_reason_and_format_are_recorded_per_call() {
    let (result, p, _) = propose_once(reply(200, "valid_plan.json"), None, SECOND);
    result.expect("a plan");
    let c = p.last_call().expect("call stats");
    assert_eq!(c.prompt_tokens, Some(1873));
    assert_eq!(c.completion_tokens, Some(96));
    assert_eq!(c.finish_reason.as_deref(), Some("stop"));
    assert_eq!(c.response_format.as_deref(), Some("json_schema"));
    assert_eq!(c.requests, 1);
    assert!(c.latency_s > 0.0 && c.latency_s < 5.0, "{c:?}");
    // No usage in the reply: the tokens are unknown, not zero.
    let (result, p, _) = propose_once(reply(200, "fenced_plan.json"), None, SECOND);
    result.expect("a plan");
    let c = p.last_call().expect("call stats");
    assert_eq!((c.prompt_tokens, c.completion_tokens), (None, None));
}

#[test]
fn a_reply_cut_off_at_the_token_limit_is_malformed_even_if_it_parses() {
    let (result, p, _) = propose_once(reply(200, "complete_but_length.json"), None, SECOND);
    match result {
        Err(PlannerError::Malformed { raw, error }) => {
            assert!(error.contains("cut off at the token limit"), "{error}");
            assert!(error.contains("finish_reason = length"), "{error}");
            assert!(raw.contains("direction_selector"), "{raw}");
        }
        other => panic!("a cut-off reply must not be a plan: {other:?}"),
    }
    assert_eq!(
        p.last_call().and_then(|c| c.finish_reason).as_deref(),
        Some("length")
    );
}
