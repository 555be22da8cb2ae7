//! Three shards of one sweep as separate processes, one killed midway and rerun: every case
//! present exactly once, with the same results as one uninterrupted run.

use assert_cmd::cargo::CommandCargoExt;
use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn splashlab() -> Command {
    Command::cargo_bin("splashlab").unwrap()
}

fn plan(dir: &Path, out: &Path) {
    fs::write(dir.join("scene.toml"), splashlab::sweep::synthetic::example_scene_text(1.0, 0.0, 2.8, 0.3))
        .unwrap();
    // 12 cases of 0.15 s each: 4 per shard, long enough to kill one shard between cases.
    fs::write(
        dir.join("sweep.toml"),
        "scene = \"scene.toml\"\nmodel = \"synthetic\"\nseeds = [1, 2, 3]\n[fixed]\n\"model.delay_s\" = 0.15\n\
         [grid]\n\"drop.impact_speed_m_s\" = [0.9, 1.1, 1.3, 1.5]\n",
    )
    .unwrap();
    let s = splashlab()
        .args(["sweep", "plan"])
        .arg(dir.join("sweep.toml"))
        .arg("--out")
        .arg(out)
        .status()
        .unwrap();
    assert!(s.success());
}

fn start_shard(out: &Path, shard: &str) -> Child {
    splashlab()
        .args(["--quiet", "sweep", "run"])
        .arg(out)
        .args(["--shard", shard, "--jobs", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn finished(out: &Path, ids: &[String]) -> usize {
    ids.iter().filter(|id| out.join("cases").join(id.as_str()).join("case.json").is_file()).count()
}

/// results.csv rows by case id.
fn results(out: &Path) -> BTreeMap<String, Vec<String>> {
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let mut rows = BTreeMap::new();
    for rec in r.records() {
        let rec = rec.unwrap();
        let previous = rows.insert(rec[0].to_string(), rec.iter().map(String::from).collect::<Vec<_>>());
        assert!(previous.is_none(), "case {} twice in results.csv", &rec[0]);
    }
    rows
}

#[test]
fn a_killed_shard_rerun_loses_and_duplicates_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("sweep");
    plan(tmp.path(), &out);
    let manifest: splashlab::sweep::Manifest =
        serde_json::from_str(&fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let ids: Vec<String> = manifest.cases.iter().map(|c| c.id.clone()).collect();
    let shard1: Vec<String> = ids.iter().skip(1).step_by(3).cloned().collect();
    assert_eq!(shard1.len(), 4);

    let mut shards: Vec<Child> = ["0/3", "1/3", "2/3"].iter().map(|s| start_shard(&out, s)).collect();
    // Kill shard 1 once it has finished one case and before it finishes its last.
    let deadline = Instant::now() + Duration::from_secs(30);
    while finished(&out, &shard1) < 1 {
        assert!(Instant::now() < deadline, "shard 1 finished nothing in 30 s");
        std::thread::sleep(Duration::from_millis(10));
    }
    shards[1].kill().unwrap();
    shards[1].wait().unwrap();
    let done_when_killed = finished(&out, &shard1);
    assert!((1..4).contains(&done_when_killed), "killed after {done_when_killed} of 4 cases: not midway");
    for (i, s) in shards.iter_mut().enumerate() {
        if i != 1 {
            assert!(s.wait().unwrap().success(), "shard {i}");
        }
    }
    // Incomplete now: collect fails and names shard 1's missing cases.
    let c = splashlab().args(["--quiet", "sweep", "collect"]).arg(&out).output().unwrap();
    assert_eq!(c.status.code(), Some(1));
    let msg = String::from_utf8_lossy(&c.stderr);
    let missing: Vec<&String> = shard1.iter().filter(|id| msg.contains(id.as_str())).collect();
    assert_eq!(missing.len(), 4 - done_when_killed, "{msg}");

    // Rerun the killed shard: it does only what is left.
    let rerun = splashlab()
        .args(["sweep", "run"])
        .arg(&out)
        .args(["--shard", "1/3", "--jobs", "1"])
        .output()
        .unwrap();
    assert!(rerun.status.success());
    let text = String::from_utf8_lossy(&rerun.stderr);
    assert!(
        text.contains(&format!("{} run now, {} finished before", 4 - done_when_killed, done_when_killed)),
        "{text}"
    );
    assert!(splashlab().args(["--quiet", "sweep", "collect"]).arg(&out).status().unwrap().success());

    // Every case exactly once: one folder each, nothing else (no staging left), one row each.
    let mut entries: Vec<String> = fs::read_dir(out.join("cases"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    entries.sort();
    let mut want = ids.clone();
    want.sort();
    assert_eq!(entries, want);
    let sharded = results(&out);
    assert_eq!(sharded.keys().cloned().collect::<Vec<_>>(), want);
    for (i, id) in ids.iter().enumerate() {
        let record: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("cases").join(id).join("case.json")).unwrap())
                .unwrap();
        assert_eq!(record["shard"], format!("{}/3", i % 3), "case {i} ran in the wrong shard");
    }

    // The same results as one uninterrupted run of the whole sweep.
    let whole = tmp.path().join("whole");
    fs::create_dir(&whole).unwrap();
    plan(&whole, &whole.join("sweep"));
    assert!(splashlab()
        .args(["--quiet", "sweep", "run"])
        .arg(whole.join("sweep"))
        .status()
        .unwrap()
        .success());
    assert!(splashlab()
        .args(["--quiet", "sweep", "collect"])
        .arg(whole.join("sweep"))
        .status()
        .unwrap()
        .success());
    assert_eq!(results(&whole.join("sweep")), sharded);
}
