//! Sweeps on a real SLURM cluster: an array job that runs `splashlab sweep run` per task, and a
//! calibration whose evaluations run as array jobs.
//!
//! `.ci/slurm-setup` installs and starts a single-node cluster on localhost. Without `sbatch`
//! these tests skip, saying so; with `sbatch` but no answering controller they skip too, except
//! under CI (`CI` set), where a cluster that does not answer is a failure of the setup.

use assert_cmd::cargo::CommandCargoExt;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Whether a cluster is there to use; prints why not.
fn cluster_ready(test: &str) -> bool {
    let has_sbatch =
        Command::new("sbatch").arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status();
    if !has_sbatch.map(|s| s.success()).unwrap_or(false) {
        eprintln!("skipping {test}: sbatch is not installed (run .ci/slurm-setup as root to get a single-node cluster)");
        return false;
    }
    let sinfo = Command::new("sinfo").args(["-h", "-o", "%T"]).output();
    let states = sinfo.map(|o| {
        if o.status.success() {
            String::from_utf8_lossy(&o.stdout).into_owned()
        } else {
            String::new()
        }
    });
    let up = states
        .as_deref()
        .map(|s| {
            s.lines().any(|l| {
                ["idle", "mixed", "allocated", "completing"].iter().any(|st| l.trim().starts_with(st))
            })
        })
        .unwrap_or(false);
    if !up {
        let msg = format!(
            "{test}: sbatch is installed but no SLURM node is up (sinfo: {states:?}); run .ci/slurm-setup"
        );
        if std::env::var_os("CI").is_some() {
            panic!("{msg}");
        }
        eprintln!("skipping {msg}");
        return false;
    }
    true
}

fn bin() -> PathBuf {
    Command::cargo_bin("splashlab").unwrap().get_program().into()
}

/// Run `cmd` with a deadline; on timeout cancel the job by name and fail.
fn run_with_deadline(mut cmd: Command, job_name: &str, limit: Duration) -> std::process::Output {
    let child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    let id = child.id();
    let handle = std::thread::spawn(move || child.wait_with_output().unwrap());
    while !handle.is_finished() {
        if start.elapsed() > limit {
            let _ = Command::new("scancel").args(["--name", job_name]).status();
            panic!("process {id} ({job_name}) did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    handle.join().unwrap()
}

fn sweep_files(dir: &Path) -> PathBuf {
    fs::write(dir.join("scene.toml"), splashlab::sweep::synthetic::example_scene_text(1.0, 0.0, 2.8, 0.3))
        .unwrap();
    let sweep = dir.join("sweep.toml");
    fs::write(
        &sweep,
        "scene = \"scene.toml\"\nmodel = \"synthetic\"\nseeds = [1, 2, 3]\n[grid]\n\"drop.impact_speed_m_s\" = [0.9, 1.2, 1.5]\n",
    )
    .unwrap();
    sweep
}

#[test]
fn a_sweep_submitted_as_an_array_job_completes_and_collects() {
    if !cluster_ready("a_sweep_submitted_as_an_array_job_completes_and_collects") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_files(tmp.path());
    let out = tmp.path().join("sweep");
    let plan = Command::new(bin())
        .args(["--quiet", "sweep", "plan"])
        .arg(&sweep)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(plan.success());

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sweeps/sweep.sbatch");
    let job = format!("splashlab-test-{}", std::process::id());
    let mut sbatch = Command::new("sbatch");
    sbatch
        .args(["--wait", "--array=0-2", "--job-name", &job])
        .arg(format!("--chdir={}", tmp.path().display()))
        .arg(format!("--output={}/slurm-%A_%a.out", tmp.path().display()))
        .arg(format!("--export=ALL,SPLASHLAB={}", bin().display()))
        .arg(&script)
        .arg(&out);
    let o = run_with_deadline(sbatch, &job, Duration::from_secs(120));
    let logs: Vec<String> = fs::read_dir(tmp.path())
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with("slurm-"))
        .map(|e| fs::read_to_string(e.path()).unwrap_or_default())
        .collect();
    assert!(
        o.status.success(),
        "sbatch: {}\n{}\ntask logs: {logs:?}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(logs.len(), 3, "one log per array task");

    let c = Command::new(bin()).args(["--quiet", "sweep", "collect"]).arg(&out).output().unwrap();
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    let manifest: splashlab::sweep::Manifest =
        serde_json::from_str(&fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let mut got: Vec<String> = r.records().map(|x| x.unwrap()[0].to_string()).collect();
    got.sort();
    let mut want: Vec<String> = manifest.cases.iter().map(|c| c.id.clone()).collect();
    want.sort();
    assert_eq!(got, want, "every case exactly once");
    // Each array task ran its own share.
    for (i, case) in manifest.cases.iter().enumerate() {
        let record: serde_json::Value = serde_json::from_str(
            &fs::read_to_string(out.join("cases").join(&case.id).join("case.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(record["shard"], format!("{}/3", i % 3));
    }
}

#[test]
fn a_calibration_runs_its_evaluations_as_array_jobs() {
    if !cluster_ready("a_calibration_runs_its_evaluations_as_array_jobs") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    fs::write(
        tmp.path().join("scene.toml"),
        splashlab::sweep::synthetic::example_scene_text(1.0, 0.0, 2.8, 0.3),
    )
    .unwrap();
    let cal = tmp.path().join("cal.toml");
    // Three evaluations at most (two bracket ends and one Brent step), small sweeps.
    fs::write(
        &cal,
        "scene = \"scene.toml\"\nmodel = \"synthetic\"\nparticle_weber = { from = 8.0, to = 20.0, count = 7 }\n\
         seeds = { count = 3 }\nalpha_range = [1.0, 6.0]\nmax_evaluations = 3\n",
    )
    .unwrap();
    let out = tmp.path().join("cal");
    let mut cmd = Command::new(bin());
    cmd.args(["--quiet", "calibrate"]).arg(&cal).arg("--out").arg(&out).args(["--slurm", "2"]);
    let o = run_with_deadline(cmd, "splashlab-sweep", Duration::from_secs(180));
    // Three evaluations do not converge: the command says so (exit 1) after writing its best α.
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("did not converge"), "{err}");
    let result: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("calibration.json")).unwrap()).unwrap();
    assert_eq!(result["status"], "not_converged");
    assert_eq!(result["evaluations"], 3);
    assert_eq!(result["simulations"], 4 * 7 * 3);
    // Each evaluation's sweep ran as a two-task array: two task logs, cases from both shares.
    let evals: Vec<PathBuf> =
        fs::read_dir(out.join("evaluations")).unwrap().flatten().map(|e| e.path()).collect();
    assert_eq!(evals.len(), 4);
    for e in evals {
        let logs = fs::read_dir(&e)
            .unwrap()
            .flatten()
            .filter(|f| f.file_name().to_string_lossy().starts_with("slurm-"))
            .count();
        assert_eq!(logs, 2, "{}", e.display());
        let shards: std::collections::BTreeSet<String> = fs::read_dir(e.join("cases"))
            .unwrap()
            .flatten()
            .map(|c| {
                let r: serde_json::Value =
                    serde_json::from_str(&fs::read_to_string(c.path().join("case.json")).unwrap()).unwrap();
                r["shard"].as_str().unwrap().to_string()
            })
            .collect();
        assert_eq!(shards, ["0/2".to_string(), "1/2".to_string()].into());
    }
}
