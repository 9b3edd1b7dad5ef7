//! Sharded runs (`--shard K/N`, `--resume`) and `gearopt merge` through the
//! binary: the merged outputs equal the unsharded run's byte for byte
//! (N = 1, 2, 3, 7 on sweep, recommend and study; decline, bifurcation),
//! interrupted and truncated shards resume to the same part, and merges of
//! incomplete, duplicated, missing or foreign parts are refused with the
//! file named.

use assert_cmd::Command;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn gearopt() -> Command {
    Command::cargo_bin("gearopt").unwrap()
}

/// Every file under `dir` (relative path -> bytes), part files left out.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                if !rel.contains("part-") {
                    out.insert(rel, std::fs::read(&p).unwrap());
                }
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn run_ok(dir: &Path, args: &[&str]) -> Vec<u8> {
    let out = gearopt().current_dir(dir).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "gearopt {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn run_err(dir: &Path, args: &[&str]) -> String {
    let out = gearopt().current_dir(dir).args(args).output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "gearopt {}: expected exit 2, stderr {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn with(base: &[&str], more: &[&str]) -> Vec<String> {
    base.iter().chain(more).map(|s| s.to_string()).collect()
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// The unsharded run of `args` with `--out OUT` (`out` under `dir`) and,
/// for each N, the N shards (each into its own folder `shards-N/K`, as array
/// tasks on different nodes would) merged into the same `OUT`: the merge's
/// stdout and files equal the unsharded run's. `json` adds `--json` to both.
fn sharded_equals_unsharded(
    args: &[&str],
    out: &str,
    counts: &[usize],
    json: bool,
) -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let flag: &[&str] = if json {
        &["--json", "--quiet"]
    } else {
        &["--quiet"]
    };
    let mut full = with(args, &["--out", out]);
    full.extend(flag.iter().map(|s| s.to_string()));
    let want_stdout = run_ok(dir, &strs(&full));
    let out_dir = if out.ends_with(".md") {
        Path::new(out).parent().unwrap().to_path_buf()
    } else {
        PathBuf::from(out)
    };
    let want = tree(&dir.join(&out_dir));
    assert!(!want.is_empty());
    std::fs::rename(dir.join(&out_dir), dir.join("reference")).unwrap();
    for &n in counts {
        let mut parts = Vec::new();
        for k in 0..n {
            let folder = format!("shards-{n}/{k}");
            let shard = format!("{k}/{n}");
            let a = with(args, &["--out", &folder, "--shard", &shard, "--quiet"]);
            let said = String::from_utf8(run_ok(dir, &strs(&a))).unwrap();
            assert!(said.contains(&format!("shard {k} of {n}")), "{said}");
            parts.push(format!("{folder}/part-{k}-of-{n}.jsonl"));
        }
        // In any order.
        parts.reverse();
        let mut m = vec!["merge".to_string()];
        m.extend(parts);
        m.extend(with(&["--out", out], flag));
        let got_stdout = run_ok(dir, &strs(&m));
        assert_eq!(
            String::from_utf8_lossy(&got_stdout),
            String::from_utf8_lossy(&want_stdout),
            "{n} shards: stdout differs"
        );
        let got = tree(&dir.join(&out_dir));
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            want.keys().collect::<Vec<_>>(),
            "{n} shards: other files"
        );
        for (name, bytes) in &want {
            assert!(got[name] == *bytes, "{n} shards: {name} differs");
        }
        std::fs::remove_dir_all(dir.join(&out_dir)).unwrap();
    }
    tmp
}

const MAP: [&str; 5] = ["sweep", "--omega1", "0.6:0.9:0.05", "--phi2", "0:0.5:0.125"];

#[test]
fn sweep_map_merges_to_the_unsharded_outputs() {
    // Independent points: shards cut rows of the speed x phi2 map.
    sharded_equals_unsharded(&MAP, "map", &[1, 2, 3, 7], true);
    sharded_equals_unsharded(&MAP, "map", &[3], false);
}

#[test]
fn continuation_sweeps_merge_to_the_unsharded_outputs() {
    let both = with(&MAP, &["--direction", "both"]);
    sharded_equals_unsharded(&strs(&both), "both", &[1, 2, 3, 7], true);
    sharded_equals_unsharded(&strs(&both), "both", &[2], false);
}

#[test]
fn decline_and_bifurcation_merge_to_the_unsharded_outputs() {
    sharded_equals_unsharded(
        &["decline", "--omega1", "0.6:0.9:0.1", "--phi2-points", "4"],
        "decline",
        &[1, 3],
        true,
    );
    sharded_equals_unsharded(
        &[
            "bifurcation",
            "--param",
            "phi2",
            "--range",
            "0:0.5:0.05",
            "--omega1",
            "0.7",
            "--points",
            "10",
        ],
        "bif",
        &[2, 7],
        true,
    );
}

/// A recommend on the spur reducer with a coarse objective: seconds, not minutes.
const CHEAP: [&str; 8] = [
    "--design",
    concat!(env!("CARGO_MANIFEST_DIR"), "/designs/spur-reducer.toml"),
    "--set",
    "advisor.speeds=5",
    "--set",
    "advisor.directions=\"up\"",
    "--set",
    "advisor.grid_points=4",
];

#[test]
fn recommend_merges_to_the_unsharded_report() {
    let args = with(
        &[
            "recommend",
            "--ratio",
            "2.57",
            "--pool",
            "2",
            "--references",
            "1",
            "--top",
            "1",
        ],
        &CHEAP,
    );
    sharded_equals_unsharded(&strs(&args), "rec/recommendation.md", &[1, 2, 3, 7], true);
    sharded_equals_unsharded(&strs(&args), "rec/recommendation.md", &[2], false);
}

#[test]
fn study_merges_to_the_unsharded_catalogue() {
    let args = with(
        &[
            "study",
            "--ratios",
            "2.5:3.5:0.5",
            "--pool",
            "1",
            "--references",
            "1",
            "--top",
            "1",
        ],
        &CHEAP,
    );
    let tmp = sharded_equals_unsharded(&strs(&args), "study", &[1, 2, 3, 7], true);
    // The catalogue names every ratio and links its report.
    let s = tmp.path().join("reference");
    let md = std::fs::read_to_string(s.join("study.md")).unwrap();
    assert!(
        md.starts_with("# Ratio study: 3 ratios from 2.5 to 3.5"),
        "{md}"
    );
    assert!(md.contains("## Decision"));
    for r in ["2.5", "3.0", "3.5"] {
        assert!(
            md.contains(&format!("[ratio-{r}/recommendation.md]")),
            "{r}"
        );
        let report =
            std::fs::read_to_string(s.join(format!("ratio-{r}/recommendation.md"))).unwrap();
        assert!(report.contains(&format!("ratio {r}")), "{r}");
        // The footer names the study's command line, not a shard's.
        assert!(
            report.contains("with `gearopt study --ratios 2.5:3.5:0.5"),
            "{r}"
        );
    }
    let csv = std::fs::read_to_string(s.join("study.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    let svg = std::fs::read_to_string(s.join("study.svg")).unwrap();
    assert!(svg.contains("weighted RMS mesh velocity (mm/s)") && svg.contains("gear mass (kg)"));
}

/// A sweep shard and its part's bytes.
fn part_of(dir: &Path, args: &[&str], shard: &str, folder: &str) -> Vec<u8> {
    let a = with(args, &["--out", folder, "--shard", shard, "--quiet"]);
    run_ok(dir, &strs(&a));
    let (k, n) = shard.split_once('/').unwrap();
    std::fs::read(dir.join(folder).join(format!("part-{k}-of-{n}.jsonl"))).unwrap()
}

#[test]
fn a_truncated_part_resumes_to_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let full = part_of(dir, &MAP, "1/3", "a");
    let path = dir.join("a/part-1-of-3.jsonl");
    // Cut inside the fourth result line: the cut line and the rest are lost.
    let cut = full
        .iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .nth(3)
        .unwrap()
        .0
        + 40;
    std::fs::write(&path, &full[..cut]).unwrap();
    let err = run_err(dir, &["merge", "a/part-1-of-3.jsonl", "--out", "m"]);
    assert!(err.contains("part-1-of-3.jsonl"), "{err}");
    let a = with(
        &MAP,
        &["--out", "a", "--shard", "1/3", "--resume", "--quiet"],
    );
    let said = String::from_utf8(run_ok(dir, &strs(&a))).unwrap();
    assert!(said.contains("3 kept"), "{said}");
    assert!(
        std::fs::read(&path).unwrap() == full,
        "resumed part differs"
    );
    // A journal left by an interrupted run resumes the same way.
    std::fs::remove_file(&path).unwrap();
    std::fs::write(dir.join("a/part-1-of-3.jsonl.partial"), &full[..cut]).unwrap();
    run_ok(dir, &strs(&a));
    assert!(std::fs::read(&path).unwrap() == full);
    assert!(!dir.join("a/part-1-of-3.jsonl.partial").exists());
    // Resuming with the part of another study is refused, naming it.
    let other = ["sweep", "--omega1", "0.6:0.9:0.1", "--phi2", "0:0.5:0.125"];
    let b = with(&other, &["--out", "a", "--shard", "1/3", "--resume"]);
    let err = run_err(dir, &strs(&b));
    assert!(
        err.contains("cannot resume") && err.contains("part-1-of-3.jsonl"),
        "{err}"
    );
}

#[cfg(unix)]
#[test]
fn a_shard_killed_by_sigterm_resumes_to_the_same_part() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let args = [
        "sweep",
        "--omega1",
        "0.5:1.5:0.005",
        "--phi2",
        "0:0.5:0.025",
        "--transient-periods",
        "2000",
    ];
    let want = part_of(dir, &args, "0/2", "ref");
    let bin = assert_cmd::cargo::cargo_bin("gearopt");
    let mut child = std::process::Command::new(&bin)
        .current_dir(dir)
        .args(args)
        .args(["--out", "cut", "--shard", "0/2", "--quiet"])
        .env("RAYON_NUM_THREADS", "1")
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let journal = dir.join("cut/part-0-of-2.jsonl.partial");
    // Wait for the journal to hold a few results (the header plus lines).
    let start = std::time::Instant::now();
    loop {
        let lines = std::fs::read(&journal)
            .map(|b| b.iter().filter(|c| **c == b'\n').count())
            .unwrap_or(0);
        if lines >= 3 {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the shard ended before it could be interrupted: {status}");
        }
        assert!(start.elapsed().as_secs() < 120, "no journal");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(143));
    assert!(journal.exists(), "the journal survives the signal");
    assert!(!dir.join("cut/part-0-of-2.jsonl").exists());
    let a = with(
        &args,
        &["--out", "cut", "--shard", "0/2", "--resume", "--quiet"],
    );
    let said = String::from_utf8(run_ok(dir, &strs(&a))).unwrap();
    assert!(!said.contains(" 0 kept"), "{said}");
    assert!(std::fs::read(dir.join("cut/part-0-of-2.jsonl")).unwrap() == want);
}

#[test]
fn merges_of_wrong_part_sets_are_refused_naming_the_files() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    for k in 0..3 {
        part_of(dir, &MAP, &format!("{k}/3"), "p");
    }
    part_of(dir, &MAP, "0/2", "q");
    let other = ["sweep", "--omega1", "0.6:0.9:0.1", "--phi2", "0:0.5:0.125"];
    part_of(dir, &other, "1/3", "o");
    // A merge of `parts` is refused with a message holding every `needle`.
    let refused = |parts: &[&str], needles: &[&str]| {
        let mut args = vec!["merge"];
        args.extend(parts);
        args.extend(["--out", "m"]);
        let err = run_err(dir, &args);
        for n in needles {
            assert!(err.contains(n), "{parts:?}: {n:?} not in {err}");
        }
    };
    // A missing shard.
    refused(
        &["p/part-0-of-3.jsonl", "p/part-2-of-3.jsonl"],
        &["missing", "part-1-of-3.jsonl"],
    );
    // A duplicated shard.
    std::fs::create_dir_all(dir.join("dup")).unwrap();
    std::fs::copy(
        dir.join("p/part-1-of-3.jsonl"),
        dir.join("dup/part-1-of-3.jsonl"),
    )
    .unwrap();
    refused(
        &[
            "p/part-0-of-3.jsonl",
            "p/part-1-of-3.jsonl",
            "dup/part-1-of-3.jsonl",
            "p/part-2-of-3.jsonl",
        ],
        &["given twice", "dup/part-1-of-3.jsonl"],
    );
    // Parts of two studies, and parts of another shard count.
    refused(
        &[
            "p/part-0-of-3.jsonl",
            "o/part-1-of-3.jsonl",
            "p/part-2-of-3.jsonl",
        ],
        &["different studies", "o/part-1-of-3.jsonl"],
    );
    refused(
        &["p/part-0-of-3.jsonl", "q/part-0-of-2.jsonl"],
        &["different studies"],
    );
    // An edited version, a file that is not a part.
    let text = std::fs::read_to_string(dir.join("p/part-2-of-3.jsonl")).unwrap();
    std::fs::write(
        dir.join("o/part-2-of-3.jsonl"),
        text.replacen("\"version\":\"", "\"version\":\"9", 1),
    )
    .unwrap();
    let err = run_err(dir, &["merge", "o/part-2-of-3.jsonl", "--out", "m"]);
    assert!(
        err.contains("version") || err.contains("different studies"),
        "{err}"
    );
    std::fs::write(dir.join("junk.jsonl"), "hello\n").unwrap();
    let err = run_err(dir, &["merge", "junk.jsonl", "--out", "m"]);
    assert!(
        err.contains("junk.jsonl") && err.contains("not a gearopt part file"),
        "{err}"
    );
    let err = run_err(dir, &["merge", "nowhere.jsonl", "--out", "m"]);
    assert!(err.contains("nowhere.jsonl"), "{err}");
    assert!(!dir.join("m").exists(), "a refused merge writes nothing");
}

#[test]
fn shards_come_from_the_scheduler_environment() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let want = part_of(dir, &MAP, "1/3", "explicit");
    // A Slurm array with ids 1..3: task id 2 is shard 1 of 3.
    let a = with(&MAP, &["--out", "slurm", "--shard", "auto", "--quiet"]);
    let out = gearopt()
        .current_dir(dir)
        .args(strs(&a))
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_MIN", "1")
        .env("SLURM_ARRAY_TASK_COUNT", "3")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::read(dir.join("slurm/part-1-of-3.jsonl")).unwrap() == want);
    // A Kubernetes Indexed Job pod.
    let a = with(&MAP, &["--out", "k8s", "--shard", "auto", "--quiet"]);
    let out = gearopt()
        .current_dir(dir)
        .args(strs(&a))
        .env("JOB_COMPLETION_INDEX", "1")
        .env("GEAROPT_SHARD_COUNT", "3")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::read(dir.join("k8s/part-1-of-3.jsonl")).unwrap() == want);
    // Outside a scheduler, and bad values: usage errors naming the flag.
    let out = gearopt()
        .current_dir(dir)
        .args(strs(&a))
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--shard auto"));
    for bad in ["3/3", "1/0", "one/3"] {
        let a = with(&MAP, &["--out", "x", "--shard", bad]);
        let err = run_err(dir, &strs(&a));
        assert!(err.contains("--shard") && err.contains(bad), "{bad}: {err}");
    }
    // A shard's summary for machines.
    let a = with(&MAP, &["--out", "j", "--shard", "1/3", "--json"]);
    let summary: serde_json::Value = serde_json::from_slice(&run_ok(dir, &strs(&a))).unwrap();
    assert_eq!(summary["shard"], 1);
    assert_eq!(summary["of"], 3);
    assert_eq!(summary["part"], "j/part-1-of-3.jsonl");
    let [a0, a1] = [&summary["items"][0], &summary["items"][1]].map(|v| v.as_u64().unwrap());
    assert!(a0 < a1 && a1 <= summary["total_items"].as_u64().unwrap());
    let a = with(&MAP, &["--out", "x", "--resume"]);
    let out = gearopt().current_dir(dir).args(strs(&a)).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "--resume needs --shard");
}

#[test]
fn parts_do_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let both = with(
        &MAP,
        &[
            "--direction",
            "both",
            "--out",
            "t",
            "--shard",
            "0/2",
            "--quiet",
        ],
    );
    let mut parts = Vec::new();
    for threads in ["1", "2", "3"] {
        let out = gearopt()
            .current_dir(dir)
            .args(strs(&both))
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(out.status.success());
        parts.push(std::fs::read(dir.join("t/part-0-of-2.jsonl")).unwrap());
    }
    assert!(parts[0] == parts[1] && parts[1] == parts[2]);
}

#[test]
fn a_map_with_an_unbounded_line_merges_to_the_unsharded_outputs() {
    // The spur reducer with 0.1 % mesh damping: the run-up of phi2 = 0.1
    // grows without bound at 11000 rpm (tests/unbounded.rs); the shards
    // carry the finding, and the merge writes what one run writes.
    let design = concat!(env!("CARGO_MANIFEST_DIR"), "/designs/spur-reducer.toml");
    let args = [
        "sweep",
        design,
        "--set",
        "mesh.damping_ratio=[0.001,0.001]",
        "--set",
        "teeth=[23,33,18,32]",
        "--speed-rpm",
        "9000:12000:250",
        "--phi2",
        "0:0.1:0.05",
        "--direction",
        "both",
    ];
    let tmp = sharded_equals_unsharded(&args, "weak", &[2, 3], true);
    let csv = std::fs::read_to_string(tmp.path().join("reference/sweep.csv")).unwrap();
    assert_eq!(csv.matches(",unbounded,").count(), 1);
}
