//! Warnings: what the loaders tolerate is one line each on stderr, counted in the stats JSON,
//! and `--deny-warnings` makes it exit 2.

#[path = "common/cli.rs"]
mod cli;

use cli::*;

const OBJ: &str =
    "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl grey\nf 1 2 3\nl 1 2\nl 2 3\n";

#[test]
fn tolerated_problems_are_warned_once_each_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.obj"), OBJ).unwrap();
    let args = ["render", "a.obj", "-q", "--size", "8x8", "-o", "a.png"];
    let run = whitted(
        dir.path(),
        &[&args[..], &["--stats-json", "s.json"]].concat(),
    );
    assert!(run.status.success(), "{}", stderr(&run));
    let err = stderr(&run);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 3, "{err}");
    assert!(
        lines[0].starts_with("whitted: warning: a.obj: MTL file "),
        "{err}"
    );
    assert!(
        lines[1].starts_with("whitted: warning: a.obj:5: no material named 'grey'"),
        "{err}"
    );
    assert_eq!(
        lines[2],
        "whitted: warning: a.obj:7: 2 line and point elements (l, p) skipped"
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("s.json")).unwrap()).unwrap();
    assert_eq!(json["warnings"], 3);
    assert_eq!(json["textures"]["count"], 0);

    std::fs::remove_file(dir.path().join("a.png")).unwrap();
    let run = whitted(dir.path(), &[&args[..], &["--deny-warnings"]].concat());
    assert_eq!(run.status.code(), Some(2), "{}", stderr(&run));
    assert!(stderr(&run).ends_with("whitted: error: 3 warnings and --deny-warnings\n"));
    assert!(!dir.path().join("a.png").exists(), "nothing written");
}
