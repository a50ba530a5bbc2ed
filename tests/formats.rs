//! docs/formats.md is what `cservo` writes: small real runs (an experiment case under ideal
//! perception, a campaign of 3 poses, `track` on 3 frames of ViSP's cube, `landmark` on ViSP's
//! AprilTag image) and, for each file the page documents in a table, the documented fields or
//! columns against the file's own, both ways; the files of each output folder against the page's
//! list of files, both ways (a file described as written "with" an option may be absent).

use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

const MBT: &str = "/usr/share/visp-images-data/ViSP-images/mbt";
const APRILTAG: &str = "/usr/share/visp-images-data/ViSP-images/AprilTag/AprilTag.pgm";

/// A table of the page: its heading (the last `##` or `###` above it), its header and rows.
struct Table {
    heading: String,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

fn tables(page: &str) -> Vec<Table> {
    let cells = |line: &str| -> Vec<String> {
        let line = line.trim().replace("\\|", "\u{1}");
        line.trim_matches('|').split('|').map(|c| c.trim().replace('\u{1}', "|")).collect()
    };
    let lines: Vec<&str> = page.lines().collect();
    let mut found = Vec::new();
    let mut heading = String::new();
    let mut k = 0;
    while k < lines.len() {
        let line = lines[k];
        if let Some(title) = line.strip_prefix("### ").or_else(|| line.strip_prefix("## ")) {
            heading = title.trim().to_owned();
        }
        if line.starts_with('|') && lines.get(k + 1).is_some_and(|l| l.starts_with("|---")) {
            let header = cells(line);
            let mut rows = Vec::new();
            k += 2;
            // A blank line between two rows does not end a table; one before a new header does.
            let rows_go_on = |k: usize| {
                lines[k].trim().is_empty()
                    && lines.get(k + 1).is_some_and(|l| l.starts_with('|'))
                    && !lines.get(k + 2).is_some_and(|l| l.starts_with("|---"))
            };
            while k < lines.len() && (lines[k].starts_with('|') || rows_go_on(k)) {
                if lines[k].starts_with('|') {
                    rows.push(cells(lines[k]));
                }
                k += 1;
            }
            found.push(Table { heading: heading.clone(), header, rows });
            continue;
        }
        k += 1;
    }
    found
}

fn page() -> Vec<Table> {
    tables(&std::fs::read_to_string("docs/formats.md").expect("docs/formats.md"))
}

/// The table under `heading` whose first header cell is `first`.
fn table<'a>(page: &'a [Table], heading: &str, first: &str) -> &'a Table {
    page.iter()
        .find(|t| t.heading == heading && t.header[0] == first)
        .unwrap_or_else(|| panic!("docs/formats.md: no table `{first}` under `{heading}`"))
}

/// The names a cell gives: each backquoted name (`a, b` is two; `q1 … q6` and `case0`…`case3`
/// are ranges).
fn names(cell: &str) -> Vec<String> {
    let range = |from: &str, to: &str| -> Vec<String> {
        let stem = from.trim_end_matches(|c: char| c.is_ascii_digit());
        let number = |n: &str| n[stem.len()..].parse::<usize>().expect("a numbered range");
        (number(from)..=number(to)).map(|i| format!("{stem}{i}")).collect()
    };
    let mut out: Vec<String> = Vec::new();
    let mut open_range = false;
    for (k, part) in cell.split('`').enumerate() {
        if k % 2 == 0 {
            open_range = k > 0 && part.trim() == "…";
            continue;
        }
        for name in part.split(',').map(str::trim).filter(|n| !n.is_empty()) {
            match (name.split_once(" … "), open_range) {
                (Some((from, to)), _) => out.extend(range(from, to)),
                (None, true) => {
                    let from = out.pop().expect("a range's start");
                    out.extend(range(&from, name));
                    open_range = false;
                }
                (None, false) => out.push(name.to_owned()),
            }
        }
    }
    out
}

/// Every name the first column of a table documents.
fn documented(table: &Table) -> BTreeSet<String> {
    table.rows.iter().flat_map(|row| names(&row[0])).collect()
}

fn set(items: impl IntoIterator<Item = impl Into<String>>) -> BTreeSet<String> {
    items.into_iter().map(Into::into).collect()
}

/// The documented names against the written ones, both ways; `optional` documented names may be
/// absent from this run.
fn agree(what: &str, documented: &BTreeSet<String>, written: &BTreeSet<String>, optional: &[&str]) {
    let undocumented: Vec<_> = written.difference(documented).collect();
    let unwritten: Vec<_> = documented.difference(written).filter(|n| !optional.contains(&n.as_str())).collect();
    assert!(undocumented.is_empty(), "{what}: written but not in docs/formats.md: {undocumented:?}");
    assert!(unwritten.is_empty(), "{what}: in docs/formats.md but not written: {unwritten:?}");
}

fn csv_header(path: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    set(text.lines().next().unwrap_or_default().split(','))
}

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn keys(value: &Value) -> BTreeSet<String> {
    value.as_object().map(|m| set(m.keys().cloned())).unwrap_or_default()
}

/// Whether `name` matches a documented file `pattern`: `N…` a number, `LAW`, `<…>` a name.
fn matches(pattern: &str, name: &str) -> bool {
    fn go(p: &[u8], n: &[u8]) -> bool {
        let word = |c: &u8| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == b'_';
        let (number, rest) = if p.first() == Some(&b'N') {
            (true, &p[p.iter().take_while(|c| **c == b'N').count()..])
        } else if p.starts_with(b"LAW") {
            (false, &p[3..])
        } else if p.first() == Some(&b'<') {
            let end = p.iter().position(|c| *c == b'>').map_or(p.len(), |e| e + 1);
            (false, &p[end..])
        } else {
            return match (p.first(), n.first()) {
                (None, None) => true,
                (Some(a), Some(b)) if a == b => go(&p[1..], &n[1..]),
                _ => false,
            };
        };
        let run = n.iter().take_while(|c| if number { c.is_ascii_digit() } else { word(c) }).count();
        (1..=run).any(|k| go(rest, &n[k..]))
    }
    go(pattern.as_bytes(), name.as_bytes())
}

/// Every file under `dir`, relative, `/`-separated.
fn files(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(folder) = stack.pop() {
        for entry in std::fs::read_dir(&folder).expect("folder").map(|e| e.expect("entry").path()) {
            if entry.is_dir() {
                stack.push(entry);
            } else {
                out.push(entry.strip_prefix(dir).expect("inside").to_string_lossy().replace('\\', "/"));
            }
        }
    }
    out
}

/// The files of a run against the page's list, both ways: every file written is listed, and
/// every file listed is written unless its description starts with "with" (an option, images).
fn agree_files(what: &str, list: &Table, dir: &Path, absent_here: &[&str]) {
    let listed: Vec<(String, bool)> = list
        .rows
        .iter()
        .flat_map(|row| {
            let optional = row[1].starts_with("with ");
            names(&row[0]).into_iter().map(move |n| (n.trim_start_matches("DIR/").to_owned(), optional))
        })
        .collect();
    let written = files(dir);
    for file in &written {
        assert!(
            listed.iter().any(|(p, _)| matches(p, file)),
            "{what}: {file} is written but not listed in docs/formats.md"
        );
    }
    for (pattern, optional) in &listed {
        let here = written.iter().any(|f| matches(pattern, f));
        assert!(
            here || *optional || absent_here.contains(&pattern.as_str()),
            "{what}: {pattern} is listed but not written"
        );
    }
}

fn cservo(args: &[&str]) {
    let output = Command::new(env!("CARGO_BIN_EXE_cservo")).args(args).output().expect("cservo runs");
    assert!(output.status.success(), "cservo {args:?}: {}", String::from_utf8_lossy(&output.stderr));
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cservo_formats_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn text(path: &Path) -> &str {
    path.to_str().expect("a UTF-8 path")
}

#[test]
fn the_names_of_a_cell_and_the_file_patterns_read_as_meant() {
    assert_eq!(names("`tx, ty, tz`"), ["tx", "ty", "tz"]);
    assert_eq!(names("`q1 … q3`, `a`"), ["q1", "q2", "q3", "a"]);
    assert_eq!(names("`case0`…`case2`, `damped_qp`"), ["case0", "case1", "case2", "damped_qp"]);
    assert!(matches("caseN/weights_<group>.png", "case3/weights_eye_in_hand.png"));
    assert!(matches("caseN/frames/iter_NNNN.png", "case0/frames/iter_0042.png"));
    assert!(!matches("caseN/log.jsonl", "case3/log.json"));
    assert!(matches("max_weight_LAW.png", "max_weight_case1.png") && !matches("runs.csv", "poses.csv"));
}

#[test]
fn an_experiment_writes_what_the_page_documents() {
    let page = page();
    let out = scratch("experiment");
    cservo(&["experiment", "--case", "3", "--perception", "ideal", "--quiet", "--out", text(&out)]);
    let case = out.join("case3");
    // `fig3_injection.png` and the top-level files; the loop's under caseN/.
    agree_files("experiment", table(&page, "`experiment`", "file"), &out, &[]);
    let log = std::fs::read_to_string(case.join("log.jsonl")).expect("log.jsonl");
    let lines: Vec<Value> = log.lines().map(|l| serde_json::from_str(l).expect("a JSON line")).collect();
    assert!(!lines.is_empty());
    let written = lines.iter().flat_map(keys).collect();
    agree("log.jsonl", &documented(table(&page, "`log.jsonl`", "field")), &written, &[]);
    for (k, line) in lines.iter().enumerate() {
        for field in ["weighting", "h_min", "injection"] {
            if let Some(map) = line.get(field) {
                let empty = map
                    .as_object()
                    .is_none_or(|m| m.is_empty() || m.values().any(|v| v.as_object().is_some_and(|g| g.is_empty())));
                assert!(!empty, "log.jsonl line {k}: `{field}` is documented as left out when empty: {map}");
            }
        }
    }
    let groups = documented(table(&page, "`log.jsonl`", "group"));
    for group in keys(&lines[0]["weights"]) {
        assert!(groups.contains(&group), "log.jsonl: group {group} is not documented");
    }
    let fields = json(&case.join("log_fields.json"));
    // Each group's rows and units as the page's table gives them (`…`: the first rows of many).
    let group_table = table(&page, "`log.jsonl`", "group");
    for (group, described) in fields["groups"].as_object().expect("log_fields.json's groups") {
        let row = group_table.rows.iter().find(|r| names(&r[0]) == [group.clone()]).expect("a documented group");
        let rows: Vec<&str> = row[1].split('`').nth(1).unwrap_or_default().split_whitespace().collect();
        let written: Vec<&str> = described["rows"].as_array().expect("rows").iter().filter_map(Value::as_str).collect();
        match rows.split_last() {
            _ if rows.len() == 3 && rows[1] == "…" => {
                assert_eq!(written, names(&format!("`{} … {}`", rows[0], rows[2])), "{group}: the rows")
            }
            Some((&"…", first)) => {
                assert!(written.starts_with(first), "{group}: rows {written:?}, documented {rows:?}")
            }
            _ => assert_eq!(written, rows, "{group}: the rows"),
        }
        let units: Vec<&str> = row[2].split(", ").collect();
        if units.len() == written.len() {
            let written: Vec<&str> =
                described["units"].as_array().expect("units").iter().filter_map(Value::as_str).collect();
            assert_eq!(written, units, "{group}: the units");
        }
    }
    agree("log_fields.json", &documented(table(&page, "`log_fields.json`", "field")), &keys(&fields), &[]);
    let summary = json(&case.join("summary.json"));
    let documented_summary = documented(table(&page, "`summary.json` of `experiment`, `compare`, `bench`", "field"));
    agree("experiment's summary.json", &documented_summary, &keys(&summary), &["detail"]);
    assert_eq!(summary["law"], "case3", "the law by its id");
    let row = |name: &str| {
        let table = table(&page, "`summary.json` of `experiment`, `compare`, `bench`", "field");
        let row = table.rows.iter().find(|r| names(&r[0]).contains(&name.to_owned())).expect("documented");
        set(names(&row[2]))
    };
    agree("summary.json's `conditions`", &row("conditions"), &keys(&summary["conditions"]), &[]);
    for (group, figures) in summary["constraints"].as_object().expect("constraints") {
        agree(&format!("summary.json's `constraints.{group}`"), &row("constraints"), &keys(figures), &[]);
    }
    std::fs::remove_dir_all(&out).expect("clean");
}

/// The law ids, as the page lists them for `runs.csv`'s `law`.
fn law_ids(page: &[Table]) -> BTreeSet<String> {
    let runs = table(page, "`campaign`", "column of `runs.csv`");
    let row = runs.rows.iter().find(|r| r[0] == "`law`").expect("runs.csv's `law`");
    set(names(&row[2]))
}

#[test]
fn compare_writes_what_the_page_documents_with_laws_by_their_ids() {
    let page = page();
    let out = scratch("compare");
    cservo(&["compare", "--perception", "ideal", "--quiet", "--out", text(&out)]);
    agree_files("compare", table(&page, "`compare`", "file"), &out, &[]);
    let csv = out.join("compare.csv");
    agree("compare.csv", &documented(table(&page, "`compare.csv`", "column")), &csv_header(&csv), &[]);
    let ids = law_ids(&page);
    let text = std::fs::read_to_string(&csv).expect("compare.csv");
    for row in text.lines().skip(1) {
        let law = row.split(',').next().unwrap_or_default();
        assert!(ids.contains(law), "compare.csv names its law `{law}`, not one of the ids {ids:?}");
        assert_eq!(json(&out.join(law).join("summary.json"))["law"], law, "the folder, the row and the summary agree");
    }
    std::fs::remove_dir_all(&out).expect("clean");
}

#[test]
fn a_campaign_writes_what_the_page_documents() {
    let page = page();
    let out = scratch("campaign");
    cservo(&["campaign", "--law", "case0,case1", "--poses", "3", "--threads", "1", "--quiet", "--out", text(&out)]);
    // `LAW/…` are written with --pair only.
    agree_files("campaign", table(&page, "`campaign`", "file"), &out, &[]);
    agree(
        "runs.csv",
        &documented(table(&page, "`campaign`", "column of `runs.csv`")),
        &csv_header(&out.join("runs.csv")),
        &[],
    );
    agree(
        "poses.csv",
        &documented(table(&page, "`campaign`", "column of `poses.csv`")),
        &csv_header(&out.join("poses.csv")),
        &["q1", "q2", "q3", "q4", "q5", "q6"],
    );
    let summary = json(&out.join("summary.json"));
    agree(
        "campaign's summary.json",
        &documented(table(&page, "`campaign`", "field of `summary.json`")),
        &keys(&summary),
        &["detail", "missing_pairs"],
    );
    let spec = &summary["campaign"];
    agree(
        "summary.json's `campaign`",
        &documented(table(&page, "`campaign`", "field of `summary.json`'s `campaign`")),
        &keys(spec),
        &[],
    );
    assert!(
        spec["gain"].as_array().is_some_and(|g| g.iter().all(Value::is_number)),
        "the gain as numbers: {}",
        spec["gain"]
    );
    let laws = summary["laws"].as_array().expect("laws");
    assert_eq!(laws.iter().map(|l| l["law"].as_str().unwrap_or("")).collect::<Vec<_>>(), ["case0", "case1"]);
    for law in laws {
        agree(
            "summary.json's `laws[]`",
            &documented(table(&page, "`campaign`", "field of `summary.json`'s `laws`")),
            &keys(law),
            &[],
        );
    }
    // What is listed is written: the weights' histogram of each law that weighs constraints.
    assert!(out.join("max_weight_case1.png").is_file() && !out.join("max_weight_case0.png").exists());
    agree(
        "timing.json",
        &documented(table(&page, "`campaign`", "field of `timing.json`")),
        &keys(&json(&out.join("timing.json"))),
        &[],
    );
    std::fs::remove_dir_all(&out).expect("clean");
}

#[test]
fn an_images_campaign_states_its_speed_bound_in_si() {
    // The bound is stated however the campaign runs: no run needed beyond one pair.
    let out = scratch("campaign_bound");
    cservo(&[
        "campaign",
        "--law",
        "case1",
        "--poses",
        "2",
        "--max-velocity",
        "0.2,45",
        "--max-iterations",
        "1",
        "--quiet",
        "--out",
        text(&out),
    ]);
    let bound = json(&out.join("summary.json"))["campaign"]["max_velocity"].clone();
    let (v, w) = (bound[0].as_f64().expect("m/s"), bound[1].as_f64().expect("rad/s"));
    assert!((v - 0.2).abs() < 1e-12 && (w - 45f64.to_radians()).abs() < 1e-12, "m/s and rad/s: {bound}");
    std::fs::remove_dir_all(&out).expect("clean");
}

#[test]
fn track_writes_what_the_page_documents() {
    let page = page();
    let out = scratch("track");
    let images = format!("{MBT}/cube/image%04d.pgm");
    let (model, camera, init) = (format!("{MBT}/cube.cao"), format!("{MBT}/cube.xml"), format!("{MBT}/cube.0.pos"));
    cservo(&[
        "track",
        "--images",
        &images,
        "--last",
        "2",
        "--model",
        &model,
        "--camera",
        &camera,
        "--init",
        &init,
        "--quiet",
        "--out",
        text(&out),
    ]);
    agree_files("track", table(&page, "`track`", "file"), &out, &[]);
    agree(
        "track's poses.csv",
        &documented(table(&page, "`track`", "column of `poses.csv`")),
        &csv_header(&out.join("poses.csv")),
        &[],
    );
    agree(
        "track's summary.json",
        &documented(table(&page, "`track`", "field of `summary.json`")),
        &keys(&json(&out.join("summary.json"))),
        &["detail"],
    );
    std::fs::remove_dir_all(&out).expect("clean");
}

#[test]
fn landmark_writes_what_the_page_documents() {
    let page = page();
    let dir = scratch("landmark");
    let images = dir.join("images");
    std::fs::create_dir_all(&images).expect("images");
    std::fs::copy(APRILTAG, images.join("AprilTag.pgm")).expect("ViSP's AprilTag image (visp-images-data)");
    let camera = dir.join("camera.xml");
    std::fs::write(
        &camera,
        "<?xml version=\"1.0\"?><root><camera><name>c</name><image_width>640</image_width><image_height>480</image_height>\
         <model><type>perspectiveProjWithoutDistortion</type><px>615.1674805</px><py>615.1675415</py>\
         <u0>312.1889954</u0><v0>243.4373779</v0></model></camera></root>",
    )
    .expect("camera");
    let target = dir.join("tag8.toml");
    std::fs::write(&target, "[tag]\nfamily = \"tag36h11\"\nid = 8\nsize = 0.053\n").expect("target");
    let out = dir.join("out");
    cservo(&[
        "landmark",
        "--images",
        text(&images),
        "--camera",
        text(&camera),
        "--target",
        text(&target),
        "--quiet",
        "--out",
        text(&out),
    ]);
    agree_files("landmark", table(&page, "`landmark`", "file"), &out, &[]);
    agree(
        "landmark.csv",
        &documented(table(&page, "`landmark`", "column of `landmark.csv`")),
        &csv_header(&out.join("landmark.csv")),
        &[],
    );
    agree(
        "dots.csv",
        &documented(table(&page, "`landmark`", "column of `dots.csv`")),
        &csv_header(&out.join("dots.csv")),
        &[],
    );
    agree(
        "landmark's summary.json",
        &documented(table(&page, "`landmark`", "field of `summary.json`")),
        &keys(&json(&out.join("summary.json"))),
        &["detail"],
    );
    std::fs::remove_dir_all(&dir).expect("clean");
}

#[test]
fn the_summaries_of_track_and_landmark_name_the_same_things_alike() {
    let page = page();
    let track = documented(table(&page, "`track`", "field of `summary.json`"));
    let landmark = documented(table(&page, "`landmark`", "field of `summary.json`"));
    for shared in ["status", "detail", "images", "stream_kind", "frames", "frames_ok", "frames_lost"] {
        assert!(track.contains(shared) && landmark.contains(shared), "`{shared}` in both summaries");
    }
}

/// One flag set: every command with an output folder takes `--out` and `--force`, every command
/// that shows progress takes `--quiet`, the parallel ones `--threads`, each with the same meaning
/// (as the page's conventions say).
#[test]
fn the_commands_share_one_flag_set() {
    use clap::Args as _;
    use constrained_servo::commands::{bench, campaign, compare, experiment, landmark, toy, track};
    let command = |name: &'static str, add: fn(clap::Command) -> clap::Command| (name, add(clap::Command::new(name)));
    let commands = [
        command("experiment", experiment::Args::augment_args),
        command("compare", compare::Args::augment_args),
        command("bench", bench::Args::augment_args),
        command("track", track::Args::augment_args),
        command("landmark", landmark::Args::augment_args),
        command("campaign", campaign::RunArgs::augment_args),
        command("toy", toy::Args::augment_args),
    ];
    let help = |command: &clap::Command, id: &str| {
        command
            .get_arguments()
            .find(|a| a.get_id() == id)
            .map(|a| a.get_help().map(|h| h.to_string()).unwrap_or_default())
    };
    let progress = ["experiment", "compare", "track", "landmark", "campaign"];
    let parallel = ["campaign", "bench"];
    let mut quiet = BTreeSet::new();
    for (name, command) in &commands {
        assert!(help(command, "out").is_some() && help(command, "force").is_some(), "{name}: --out and --force");
        match help(command, "quiet") {
            Some(text) => {
                assert!(progress.contains(name), "{name} takes --quiet but shows no progress");
                quiet.insert(text);
            }
            None => assert!(!progress.contains(name), "{name} shows progress: it takes --quiet"),
        }
        assert_eq!(help(command, "threads").is_some(), parallel.contains(name), "{name} --threads");
    }
    assert_eq!(quiet.len(), 1, "--quiet says the same everywhere: {quiet:?}");
}
