//! What the command-line test files share: a scratch folder per test binary, and `haptic`.
#![allow(dead_code)] // each test file uses its own subset

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A folder of this test binary's own under Cargo's `target/tmp` (commands run in it, so
/// default files land there). It is emptied the first time a process asks for it, so runs
/// do not pile up: one folder per test binary, holding the last run's files to look at.
pub fn scratch() -> PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let exe = std::env::current_exe().expect("the test binary's path");
        let name = exe.file_stem().expect("a file name").to_string_lossy().into_owned();
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-{name}"));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    })
    .clone()
}

/// Runs `haptic` in the scratch folder.
pub fn haptic(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args(args)
        .current_dir(scratch())
        .output()
        .expect("haptic runs")
}

/// Runs `haptic` and parses its stdout as one JSON object.
pub fn json(args: &[&str]) -> serde_json::Value {
    let out = haptic(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

/// Starts a long recorded run (its readable report piped) and returns once its file holds
/// 2 MiB (many chunks).
pub fn long_recorded_run(path: &std::path::Path) -> Child {
    let child = Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args(["run", "--duration", "30000", "--out", path.to_str().unwrap()])
        .current_dir(scratch())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while std::fs::metadata(path).map_or(0, |m| m.len()) < 2 << 20 {
        assert!(started.elapsed().as_secs() < 60, "the run never got going");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child
}

/// One error on stderr: a single line `error: …`, or clap's whole message for an error of
/// the command line (its first line `error: …`, then the possible values, a suggestion or the
/// usage, ending in clap's pointer to `--help`); never a second error or a panic.
pub fn assert_one_error(stderr: &str, what: &str) {
    let lines: Vec<&str> = stderr.trim_end().lines().collect();
    assert!(lines.first().is_some_and(|l| l.starts_with("error: ")), "{what}: {stderr}");
    if lines.len() > 1 {
        assert_eq!(
            lines.last(),
            Some(&"For more information, try '--help'."),
            "{what}: not one error: {stderr}"
        );
        assert!(
            lines[1..].iter().all(|l| !l.starts_with("error") && !l.contains("panicked")),
            "{what}: {stderr}"
        );
    }
}

/// Bad input: one error on stderr naming the parameter, exit status 2, no panic, no output.
pub fn assert_bad_input(args: &[&str], names: &str) {
    let out = haptic(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_one_error(&stderr, &format!("{args:?}"));
    assert!(stderr.contains(names), "{args:?}: {stderr} does not name {names}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty(), "{args:?}");
}

/// Writes `text` to the file `name` in the scratch folder.
pub fn temp_file(name: &str, text: &str) -> PathBuf {
    let path = scratch().join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Whether `value` conforms to `schema` (the subset the derived schemas use: types,
/// properties, required keys, items, enums of constants).
pub fn conforms(value: &serde_json::Value, schema: &serde_json::Value) -> Result<(), String> {
    if let Some(types) = schema.get("type") {
        let types: Vec<&str> = match types {
            serde_json::Value::String(t) => vec![t.as_str()],
            serde_json::Value::Array(ts) => ts.iter().filter_map(serde_json::Value::as_str).collect(),
            _ => vec![],
        };
        let ok = types.iter().any(|t| match *t {
            "number" => value.is_number(),
            "integer" => value.is_u64() || value.is_i64(),
            "boolean" => value.is_boolean(),
            "string" => value.is_string(),
            "object" => value.is_object(),
            "array" => value.is_array(),
            "null" => value.is_null(),
            _ => false,
        });
        if !ok {
            return Err(format!("{value} is not {types:?}"));
        }
    }
    if let (Some(object), Some(properties)) =
        (value.as_object(), schema.get("properties").and_then(serde_json::Value::as_object))
    {
        for key in schema.get("required").and_then(serde_json::Value::as_array).into_iter().flatten() {
            let key = key.as_str().unwrap();
            if !object.contains_key(key) {
                return Err(format!("required `{key}` missing"));
            }
        }
        for (key, field) in object {
            let property = properties.get(key).ok_or_else(|| format!("`{key}` is not in the schema"))?;
            conforms(field, property).map_err(|e| format!("{key}: {e}"))?;
        }
    }
    if let (Some(items), Some(item)) = (value.as_array(), schema.get("items")) {
        for element in items {
            conforms(element, item)?;
        }
    }
    Ok(())
}

/// One real-time run at a time: two on two cores disturb each other's timing.
pub fn real_time() -> std::sync::MutexGuard<'static, ()> {
    static REAL_TIME: Mutex<()> = Mutex::new(());
    REAL_TIME.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// How many times [`judged_on_time`] tries a real-time run.
pub const ATTEMPTS_ON_TIME: usize = 6;

/// Runs `attempt` (a real-time run's summary, and what came with it: its peer, say) until
/// the summary `holds`, or the run missed no deadline, at most [`ATTEMPTS_ON_TIME`] runs in
/// all, and panics with the last run's failure if it does not hold. (A run that fails to
/// finish, `attempt`'s own assertion, is not tried again.) On a loaded two-core machine
/// a step that begins several ms late reads a velocity several times the true one and the
/// motor saturates for a few steps, as on any device: a run that missed deadlines and fails
/// is the machine's, reported and tried again; one that kept every deadline is judged at once.
pub fn judged_on_time<T>(
    mut attempt: impl FnMut() -> (serde_json::Value, T),
    holds: impl Fn(&serde_json::Value) -> Result<(), String>,
) -> (serde_json::Value, T) {
    let mut run = attempt();
    for k in 1..ATTEMPTS_ON_TIME {
        let missed = run.0["timing"]["deadline_misses"].as_u64().unwrap_or(0);
        match holds(&run.0) {
            Err(why) if missed > 0 => eprintln!("run {k}: {why}, after {missed} deadline misses: run again"),
            _ => break,
        }
        drop(run); // (its peer gone before the next run starts)
        run = attempt();
    }
    if let Err(why) = holds(&run.0) {
        panic!("{why}\n{:#}", run.0);
    }
    run
}

/// A peer process, the address it said it listens on, and what it has printed since.
pub struct Peer {
    /// The process.
    pub child: Child,
    /// Where it listens.
    pub address: String,
    /// What it printed on stderr so far.
    pub said: Arc<Mutex<String>>,
}

impl Peer {
    /// Starts `program args` and waits (at most 10 s) for its "… on udp:ADDR" or
    /// "… on serial:PATH" line.
    pub fn start(program: &str, args: &[&str]) -> Self {
        let mut child = Command::new(program)
            .args(args)
            .current_dir(scratch())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the peer starts");
        let said = Arc::new(Mutex::new(String::new()));
        let (tx, rx) = std::sync::mpsc::channel();
        let stderr = child.stderr.take().unwrap();
        let log = Arc::clone(&said);
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some((_, at)) = line.split_once(" on ") {
                    let _ = tx.send(at.split_whitespace().next().unwrap_or_default().to_owned());
                }
                log.lock().unwrap().push_str(&(line + "\n"));
            }
        });
        let address = rx.recv_timeout(Duration::from_secs(10)).expect("the peer says where it listens");
        Self { child, address, said }
    }

    /// Waits at most `limit` for the peer to exit; its status and what it printed.
    pub fn wait(mut self, limit: Duration) -> (Option<i32>, String) {
        let started = Instant::now();
        while started.elapsed() < limit {
            if let Some(status) = self.child.try_wait().unwrap() {
                std::thread::sleep(Duration::from_millis(50)); // the last lines
                return (status.code(), self.said.lock().unwrap().clone());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        (None, self.said.lock().unwrap().clone())
    }
}

impl Drop for Peer {
    /// A test that failed (or finished) with its peer still running does not leave it behind.
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

/// Starts `haptic args` in the scratch folder, its output piped.
pub fn spawn_haptic(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_haptic"))
        .args(args)
        .current_dir(scratch())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The one JSON object a successful command printed (the failure's output otherwise).
pub fn summary(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

/// Runs `haptic args` (recording into `recording`), kills `peer` 1.5 s in, and checks that
/// the run ended within 3 s of it, exit 1, in one error line that says each of `says`, its
/// recording valid. What the run printed on stdout.
pub fn a_vanished_peer_ends_the_run(
    args: &[&str],
    peer: &mut Peer,
    recording: &std::path::Path,
    says: &[&str],
) -> String {
    let mut args = args.to_vec();
    args.extend(["--out", recording.to_str().unwrap()]);
    let run = spawn_haptic(&args);
    std::thread::sleep(Duration::from_millis(1500));
    peer.child.kill().unwrap();
    let killed = Instant::now();
    let result = run.wait_with_output().unwrap();
    assert!(
        killed.elapsed() < Duration::from_secs(3),
        "ended {:?} after the peer vanished",
        killed.elapsed()
    );
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert_one_error(&stderr, "one error");
    for said in says {
        assert!(stderr.contains(said), "{said}: {stderr}");
    }
    let inspected = haptic(&["inspect", recording.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&inspected.stdout);
    assert!(inspected.status.success() && text.contains("matches the run's report"), "{text}");
    String::from_utf8_lossy(&result.stdout).into_owned()
}

/// Waits at most `limit` for the process to exit; kills it if it has not.
pub fn exited_within(child: &mut Child, limit: Duration) -> Option<(std::process::ExitStatus, Instant)> {
    let started = Instant::now();
    while started.elapsed() < limit {
        if let Some(status) = child.try_wait().unwrap() {
            return Some((status, Instant::now()));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().ok();
    child.wait().ok();
    None
}

/// Sends `signal` (`TERM`, `STOP`, `KILL`, …) to the process `pid`.
pub fn signal_pid(pid: u32, signal: &str) {
    let status = Command::new("kill").arg(format!("-{signal}")).arg(pid.to_string()).status().unwrap();
    assert!(status.success(), "kill -{signal} {pid}");
}
