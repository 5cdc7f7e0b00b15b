//! Reliability of the CLI (issue 9): outputs never lose data, checkpoints
//! are locked, wrong answers are not accepted silently, exit codes are
//! honest. Each test is a reproduction from the issue.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{bin as dualrub, entries};

/// A fresh directory under the target dir (a real file system, so that
/// `chattr` and device nodes work, unlike on some tmpfs).
fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("reliability-{name}"));
    let _ = Command::new("chattr").arg("-R").arg("-i").arg(&d).output();
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs a tool; `None` (with a message) when it is missing or fails.
fn tool(argv: &[&str]) -> Option<()> {
    match Command::new(argv[0]).args(&argv[1..]).output() {
        Ok(o) if o.status.success() => Some(()),
        Ok(o) => {
            eprintln!("skipping: `{}` failed: {}", argv.join(" "), stderr(&o));
            None
        }
        Err(e) => {
            eprintln!("skipping: `{}` unavailable: {e}", argv[0]);
            None
        }
    }
}

// ---- 1. device nodes and symlinks are never replaced ----

#[test]
fn item1_device_node_fifo_and_symlink_outputs_are_refused() {
    use std::os::unix::fs::FileTypeExt;
    let d = scratch("item1");
    let export = |out: &Path| {
        dualrub()
            .args(["envelope", "export", "--from-sweep", "--out"])
            .arg(out)
            .output()
            .unwrap()
    };
    // A character device (/dev/null's numbers); needs root.
    let dev = d.join("null-dev");
    if tool(&["mknod", "-m", "666", dev.to_str().unwrap(), "c", "1", "3"]).is_some() {
        let o = export(&dev);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(stderr(&o).contains("character device"), "{}", stderr(&o));
        let t = std::fs::symlink_metadata(&dev).unwrap().file_type();
        assert!(t.is_char_device(), "the device node was replaced");
    }
    // A FIFO (no root needed).
    let fifo = d.join("fifo");
    if tool(&["mkfifo", fifo.to_str().unwrap()]).is_some() {
        let o = export(&fifo);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(stderr(&o).contains("FIFO"), "{}", stderr(&o));
        assert!(std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo());
    }
    // A symbolic link to a regular file: refused, link and file untouched.
    let target = d.join("target.bin");
    std::fs::write(&target, b"keep").unwrap();
    let link = d.join("link.bin");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let o = export(&link);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("symbolic link"), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(std::fs::read(&target).unwrap(), b"keep");
    // A new path still works.
    let fresh = d.join("new.bin");
    let o = export(&fresh);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::metadata(&fresh).unwrap().is_file());
}

// ---- 2. output sets are all-or-nothing ----

fn sweep(out: &Path, extra: &[&str]) -> Output {
    dualrub()
        .args(["sweep", "--no-plots", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// The set in `dir` is one run's: the CSV has the JSON's point count and
/// ends at its `to`.
fn consistent_set(dir: &Path) -> (usize, f64) {
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    let rows = csv.lines().count() - 1;
    assert_eq!(rows as u64, json["points"].as_u64().unwrap(), "mixed set");
    let last: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let to = json["to"].as_f64().unwrap();
    // The last point is the end speed to the continuation's precision.
    assert!(
        (last - to).abs() < 1e-6 * to,
        "csv ends at {last}, json to = {to}"
    );
    (rows, to)
}

#[test]
fn item2_failed_run_on_bad_parameters_keeps_the_good_set() {
    let d = scratch("item2-params");
    let good = d.join("good");
    let o = sweep(&good, &["--to", "1000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = [
        std::fs::read(good.join("sweep.csv")).unwrap(),
        std::fs::read(good.join("sweep.json")).unwrap(),
    ];
    let base = include_str!("../data/rotor.toml");
    for (key, bad) in [("lam", "2"), ("Kc", "1e15")] {
        let text: String = base
            .lines()
            .map(|l| {
                if l.trim_start().starts_with(&format!("{key} "))
                    || l.trim_start().starts_with(&format!("{key}="))
                {
                    format!("{key} = {bad}")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        assert!(
            text.contains(&format!("{key} = {bad}")),
            "{key} not replaced"
        );
        let p = d.join(format!("bad-{key}.toml"));
        std::fs::write(&p, text).unwrap();
        let o = sweep(&good, &["--to", "1200", "--params", p.to_str().unwrap()]);
        assert_ne!(o.status.code(), Some(0), "{key} = {bad} succeeded");
        assert_eq!(
            std::fs::read(good.join("sweep.csv")).unwrap(),
            before[0],
            "{key}"
        );
        assert_eq!(
            std::fs::read(good.join("sweep.json")).unwrap(),
            before[1],
            "{key}"
        );
        assert_eq!(entries(&good), ["sweep.csv", "sweep.json"], "{key}");
        assert_eq!(entries(&d).iter().filter(|n| n.starts_with('.')).count(), 0);
    }
}

#[test]
fn item2_immutable_member_never_leaves_a_mixed_set() {
    let d = scratch("item2-chattr");
    let m = d.join("M");
    let o = sweep(&m, &["--to", "1000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json = m.join("sweep.json");
    if tool(&["chattr", "+i", json.to_str().unwrap()]).is_none() {
        return;
    }
    let o = sweep(&m, &["--to", "1200"]);
    let _ = tool(&["chattr", "-R", "-i", d.to_str().unwrap()]);
    // Whatever the exit code, M holds one complete set: before the fix, the
    // new sweep.csv sat next to the old sweep.json.
    let (_, to) = consistent_set(&m);
    assert_eq!(to, 1200.0, "{}", stderr(&o));
    assert!(o.status.success(), "{}", stderr(&o));
    // The set directory as a whole immutable: nothing can change, exit 1.
    if tool(&["chattr", "+i", m.to_str().unwrap()]).is_none() {
        return;
    }
    let o = sweep(&m, &["--to", "1100"]);
    let _ = tool(&["chattr", "-R", "-i", d.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert_eq!(consistent_set(&m).1, 1200.0);
    assert_eq!(entries(&d), ["M"], "staging left behind");
}

#[test]
fn item2_kill_9_at_any_moment_leaves_one_complete_set() {
    let d = scratch("item2-kill");
    let m = d.join("M");
    let o = sweep(&m, &["--to", "1000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Kill runs at increasing delays across the whole run (the last ones
    // finish); after every kill M is one complete set of one run.
    for (i, delay_ms) in [0u64, 20, 40, 60, 80, 100, 130, 160, 200, 300, 1000]
        .iter()
        .enumerate()
    {
        let to = if i % 2 == 0 { "1100" } else { "1000" };
        let mut child = dualrub()
            .args(["sweep", "--no-plots", "--to", to, "--out"])
            .arg(&m)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(*delay_ms));
        let _ = child.kill();
        let _ = child.wait();
        let (_, got) = consistent_set(&m);
        assert!(got == 1000.0 || got == 1100.0);
    }
}

// ---- 3. stale temporary files are cleaned by the next run ----

#[test]
fn item3_next_run_removes_stale_temporaries_of_a_killed_run() {
    let d = scratch("item3");
    let m = d.join("M");
    let o = sweep(&m, &["--to", "1000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A pid that no longer exists: a child that has exited.
    let mut c = Command::new("true").spawn().unwrap();
    let dead = c.id();
    c.wait().unwrap();
    // What a `kill -9` leaves: a staging directory of the set, and a
    // temporary file of a single output.
    let stage = d.join(format!(".M.dualrub-stage.{dead}.0"));
    std::fs::create_dir(&stage).unwrap();
    std::fs::write(stage.join("sweep.csv"), vec![b'x'; 1 << 20]).unwrap();
    let tmp = d.join(format!(".env.bin.{dead}.3.tmp"));
    std::fs::write(&tmp, b"partial").unwrap();
    let o = sweep(&m, &["--to", "1000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stage.exists(), "stale staging directory kept");
    let o = dualrub()
        .args(["envelope", "export", "--from-sweep", "--out"])
        .arg(d.join("env.bin"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!tmp.exists(), "stale temporary file kept");
    assert_eq!(entries(&d), ["M", "env.bin"]);
}

// ---- 4. a checkpoint in use by another run is refused at once ----

#[test]
fn item4_second_ism_on_a_locked_checkpoint_fails_at_once() {
    let d = scratch("item4");
    let ckpt = d.join("ism.checkpoint");
    let f = std::fs::File::create(&ckpt).unwrap();
    // The lock another running `dualrub ism` holds (flock, like it).
    f.try_lock().unwrap();
    let t0 = std::time::Instant::now();
    let o = dualrub()
        .args([
            "ism",
            "--case",
            "2",
            "--samples",
            "7",
            "--no-plots",
            "--out",
        ])
        .arg(d.join("out"))
        .arg("--checkpoint")
        .arg(&ckpt)
        .output()
        .unwrap();
    let took = t0.elapsed().as_secs_f64();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("locked"), "{}", stderr(&o));
    // "At once": before the surrogate (which takes seconds in a debug
    // build); 1.5 s leaves room for a loaded CI machine.
    assert!(took < 1.5, "took {took} s");
    assert_eq!(
        std::fs::metadata(&ckpt).unwrap().len(),
        0,
        "checkpoint touched"
    );
    assert!(!d.join("out").exists(), "an output directory was left");
}

// ---- 6. input reads are capped ----

#[test]
fn item6_endless_inputs_are_refused_with_the_limit() {
    for argv in [
        &[
            "sweep",
            "--no-plots",
            "--params",
            "/dev/urandom",
            "--out",
            "/nonexistent/x",
        ][..],
        &["envelope", "info", "/dev/urandom"][..],
        &[
            "envelope",
            "check",
            "/dev/zero",
            "--omega",
            "900",
            "--amp",
            "1e-4",
        ][..],
    ] {
        let t0 = std::time::Instant::now();
        let o = dualrub().args(argv).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{argv:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("larger than the limit"),
            "{argv:?}: {}",
            stderr(&o)
        );
        // Before the fix these read without end; 64 MiB of /dev/urandom
        // takes well under a second.
        assert!(t0.elapsed().as_secs_f64() < 10.0, "{argv:?}");
    }
}

// ---- 7. a diverging simulation is an error, never inf/NaN with exit 0 ----

#[test]
fn item7_diverging_simulation_exits_1_naming_the_time() {
    for extra in [&[][..], &["--t-end", "15"][..]] {
        let o = dualrub()
            .args(["simulate", "--omega", "3000", "--json"])
            .args(extra)
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {out} {}", stderr(&o));
        assert!(stderr(&o).contains("diverged at t = "), "{}", stderr(&o));
        assert!(
            !out.contains("inf") && !out.contains("NaN") && !out.contains("null"),
            "{out}"
        );
    }
}

// ---- 8. simulate time settings ----

#[test]
fn item8_t_end_beyond_the_step_budget_is_rejected_at_once() {
    let t0 = std::time::Instant::now();
    let o = dualrub()
        .args(["simulate", "--omega", "1100", "--t-end", "1e4"])
        .output()
        .unwrap();
    // Before: failed after 27 s on the step budget.
    assert!(t0.elapsed().as_secs_f64() < 5.0);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--t-end"), "{}", stderr(&o));
    assert!(stderr(&o).contains("budget"), "{}", stderr(&o));
}

#[test]
fn item8_default_transient_at_high_speed_matches_the_linear_solution() {
    // No contact (delta = 1 m): the steady state is the linear response,
    // which `solve` gives exactly (one Newton step on a linear problem).
    let d = scratch("item8");
    let text: String = include_str!("../data/rotor.toml")
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("delta") {
                "delta = 1.0".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let p = d.join("nocontact.toml");
    std::fs::write(&p, text).unwrap();
    let json = |argv: &[&str]| -> serde_json::Value {
        let o = dualrub()
            .args(argv)
            .arg("--params")
            .arg(&p)
            .output()
            .unwrap();
        assert!(o.status.success(), "{argv:?}: {}", stderr(&o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let hbm = json(&["solve", "--omega", "1e5", "--json"]);
    let sim = json(&["simulate", "--omega", "1e5", "--json"]);
    // The slowest mode at 1e5 rad/s decays at 4.39 1/s: the default
    // transient is 30/4.39 = 6.8 s (it was 1 s, leaving r_l 18 % high).
    let tr = sim["transient"].as_f64().unwrap();
    assert!((6.0..8.0).contains(&tr), "transient {tr}");
    for k in ["r_l", "r_h"] {
        let (a, b) = (sim[k].as_f64().unwrap(), hbm[k].as_f64().unwrap());
        // The time maximum on 5 torus lines lies up to a few 1e-3 below
        // the torus maximum (module docs; measured -5e-5 here); 1 % is far
        // below the 18 % error of the 1 s transient.
        assert!(((a - b) / b).abs() < 1e-2, "{k}: simulate {a}, HBM {b}");
    }
}

// ---- 9. nonsense is rejected ----

/// The reference parameter file with `key = value`.
fn params_with(d: &Path, key: &str, value: &str) -> PathBuf {
    let text: String = include_str!("../data/rotor.toml")
        .lines()
        .map(|l| {
            let t = l.trim_start();
            if t.starts_with(&format!("{key} ")) || t.starts_with(&format!("{key}=")) {
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(text.contains(&format!("{key} = {value}")));
    let p = d.join(format!("{key}-{value}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn code(argv: &[&str]) -> (Option<i32>, String) {
    let o = dualrub().args(argv).output().unwrap();
    (o.status.code(), stderr(&o))
}

#[test]
fn item9_envelope_check_nonsense() {
    let d = scratch("item9-env");
    let env = d.join("hp.bin");
    let o = dualrub()
        .args([
            "envelope",
            "export",
            "--from-sweep",
            "--rotor",
            "hp",
            "--out",
        ])
        .arg(&env)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let e = env.to_str().unwrap();
    // A rotor the file has no band for.
    let (c, err) = code(&[
        "envelope", "check", e, "--omega", "900", "--amp", "1e-4", "--rotor", "lp",
    ]);
    assert_eq!(c, Some(2), "{err}");
    assert!(err.contains("no band for rotor lp"), "{err}");
    // A negative amplitude.
    let (c, err) = code(&["envelope", "check", e, "--omega", "900", "--amp", "-1"]);
    assert_eq!(c, Some(2), "{err}");
    assert!(err.contains("amplitude"), "{err}");
}

#[test]
fn item9_ism_nonsense_is_rejected_before_work() {
    let d = scratch("item9-ism");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let ism = |extra: &[&str]| {
        let t0 = std::time::Instant::now();
        let r = code(&[&["ism", "--no-plots", "--out", o][..], extra].concat());
        (r, t0.elapsed().as_secs_f64())
    };
    let ckpt_is_output = format!("{o}/ism.json");
    for (extra, needle) in [
        (
            &["--case", "2", "--max-new", "3", "--no-checkpoint"][..],
            "--max-new",
        ),
        (
            &["--case", "2", "--checkpoint", ckpt_is_output.as_str()][..],
            "--checkpoint",
        ),
        // 1000^3 samples for the three variables of case 8 (was rejected
        // after 6 s of surrogate work).
        (&["--case", "8", "--samples", "1000"][..], "--samples"),
    ] {
        let ((c, err), took) = ism(extra);
        assert_eq!(c, Some(2), "{extra:?}: {err}");
        assert!(err.contains(needle), "{extra:?}: {err}");
        // Before any work (the surrogate takes seconds).
        assert!(took < 1.5, "{extra:?}: {took} s");
        assert!(!out.exists(), "{extra:?}: output directory left");
    }
}

#[test]
fn item9_zero_width_interval_and_failed_runs_leave_nothing() {
    let d = scratch("item9-uq");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let p = params_with(&d, "C1", "0");
    let (c, err) = code(&[
        "uq",
        "--uncertain",
        "C1=10%",
        "--params",
        p.to_str().unwrap(),
        "--out",
        o,
    ]);
    assert_eq!(c, Some(2), "{err}");
    assert!(err.contains("zero width"), "{err}");
    // Runs that fail after they started (origins that do not fit the
    // curves): no output directory is left (it used to be left empty).
    for cmd in ["uq", "ism"] {
        let (c, err) = code(&[
            cmd,
            "--case",
            "2",
            "--origins",
            "0,1",
            "--no-plots",
            "--out",
            o,
        ]);
        assert_eq!(c, Some(1), "{cmd}: {err}");
        assert!(!out.exists(), "{cmd}: output directory left");
    }
    assert_eq!(entries(&d), [p.file_name().unwrap().to_str().unwrap()]);
}

#[test]
fn item9_bounds_csv_with_a_row_missing_is_an_error() {
    let d = scratch("item9-bounds");
    let u = d.join("uq");
    let (c, err) = code(&[
        "uq",
        "--case",
        "2",
        "--order",
        "1",
        "--no-plots",
        "--out",
        u.to_str().unwrap(),
    ]);
    assert_eq!(c, Some(0), "{err}");
    let csv = std::fs::read_to_string(u.join("bounds.csv")).unwrap();
    let mut lines: Vec<&str> = csv.lines().collect();
    lines.remove(1234);
    std::fs::write(u.join("bounds.csv"), lines.join("\n") + "\n").unwrap();
    let (c, err) = code(&[
        "envelope",
        "export",
        "--from-uq",
        u.to_str().unwrap(),
        "--out",
        d.join("e.bin").to_str().unwrap(),
    ]);
    assert_eq!(c, Some(1), "{err}");
    assert!(err.contains("a row is missing"), "{err}");
    assert!(!d.join("e.bin").exists());
}

#[test]
fn item9_errors_are_readable_not_debug_dumps() {
    let d = scratch("item9-msg");
    for (key, value) in [("lam", "2"), ("Kc", "1e15")] {
        let p = params_with(&d, key, value);
        let (c, err) = code(&[
            "envelope",
            "export",
            "--from-sweep",
            "--params",
            p.to_str().unwrap(),
            "--out",
            d.join("e.bin").to_str().unwrap(),
        ]);
        assert_eq!(c, Some(1), "{err}");
        // A Debug dump looks like `NewtonFailure { omega1: …, error: … }`.
        assert!(
            !err.contains('{') && !err.contains("NewtonFailure"),
            "{err}"
        );
    }
}

// ---- 10. exit codes ----

#[test]
fn item10_argument_validation_exits_2_everywhere() {
    for argv in [
        &["uq", "--case", "10"][..],
        &["sweep", "--from", "1000", "--to", "900"][..],
        &["sweep", "--to", "1e6"][..],
        &["sweep", "--from", "nan"][..],
        &["ism", "--case", "2", "--samples", "0"][..],
        &["uq", "--case", "2", "--order", "0"][..],
        &["uq", "--case", "2", "--order", "50"][..],
        &["uq", "--uncertain", "e1=200%"][..],
        &["uq", "--uncertain", "nonsense"][..],
        &["uq", "--case", "2", "--origins", "a,b"][..],
        &["simulate", "--omega", "600", "--rtol", "1e-14"][..],
    ] {
        let d = scratch("item10");
        let o = dualrub()
            .args(argv)
            .arg("--out")
            .arg(d.join("o"))
            .output()
            .unwrap();
        // `simulate` has no --out: clap's own usage error is 2 as well, so
        // run it without.
        let o = if argv[0] == "simulate" {
            dualrub().args(argv).output().unwrap()
        } else {
            o
        };
        assert_eq!(o.status.code(), Some(2), "{argv:?}: {}", stderr(&o));
        // A plausibility warning (e.g. for `--to 1e6`) may come first;
        // speeds are parsed by clap's value parser, whose message is
        // "error: invalid value 'nan' for '--from <SPEED>': …".
        assert!(
            stderr(&o)
                .lines()
                .any(|l| l.starts_with("dualrub: error: invalid")
                    || l.starts_with("error: invalid value"))
                || stderr(&o).contains("uncertain parameter"),
            "{argv:?}: {}",
            stderr(&o)
        );
        assert!(!d.join("o").exists(), "{argv:?}");
    }
}

#[test]
fn item10_broken_pipe_exits_quietly() {
    let mut child = dualrub()
        .args(["campbell", "--to", "3500"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before the child writes.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(stderr(&o), "", "a message on a broken pipe");
    assert_eq!(o.status.code(), Some(141));
}

#[test]
fn item10_envelope_check_fail_on() {
    let d = scratch("item10-fail-on");
    let env = d.join("env.bin");
    let o = dualrub()
        .args(["envelope", "export", "--from-sweep", "--out"])
        .arg(&env)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let e = env.to_str().unwrap();
    let check = |amp: &str, fail_on: Option<&str>| {
        let mut argv = vec![
            "envelope", "check", e, "--omega", "1080", "--amp", amp, "--json",
        ];
        if let Some(f) = fail_on {
            argv.extend(["--fail-on", f]);
        }
        let o = dualrub().args(&argv).output().unwrap();
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        (
            o.status.code(),
            v["condition"].as_str().unwrap().to_string(),
        )
    };
    // The HBM r_h at 1080 rad/s (rubbing; the no-rub band is elsewhere
    // there): `rub`; far above: `anomalous`.
    let r_h = {
        let o = dualrub()
            .args(["solve", "--omega", "1080", "--json"])
            .output()
            .unwrap();
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["r_h"].as_f64().unwrap().to_string()
    };
    let (c, cond) = check(&r_h, None);
    assert_eq!((c, cond.as_str()), (Some(0), "rub"));
    assert_eq!(check(&r_h, Some("rub")).0, Some(3));
    assert_eq!(check(&r_h, Some("anomalous")).0, Some(0));
    let (c, cond) = check("0.01", Some("anomalous"));
    assert_eq!((c, cond.as_str()), (Some(3), "anomalous"));
    assert_eq!(check("0.01", Some("rub")).0, Some(3));
    assert_eq!(check("0.01", None).0, Some(0));
}
