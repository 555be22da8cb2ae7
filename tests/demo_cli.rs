//! `splashlab demo --out DIR` owns DIR: it refuses a folder that is not an earlier demo report
//! (exit 2, the folder untouched) before doing any work.

#[test]
fn demo_refuses_to_replace_a_folder_that_is_not_a_demo_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("notes");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("lab-book.txt"), "mine").unwrap();
    assert_cmd::Command::cargo_bin("splashlab")
        .unwrap()
        .args(["demo", "--out", out.to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("refusing to replace"))
        .stderr(predicates::str::contains("stages.json"));
    assert_eq!(std::fs::read_to_string(out.join("lab-book.txt")).unwrap(), "mine");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no staging folder left behind");
}
