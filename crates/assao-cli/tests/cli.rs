//! The `assao build` command end to end: byte-identical rebuilds, `--check`, atomic writes,
//! refusing to overwrite what is not a bundle, and errors that name file, line and field.

mod common;

use common::{assao, ok};
use std::path::Path;

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn two_builds_are_byte_identical_and_check_says_up_to_date() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    ok(&assao(&["build", "--out", a.to_str().unwrap()]));
    ok(&assao(&["build", "--out", b.to_str().unwrap()]));
    let (fa, fb) = (files(&a), files(&b));
    assert!(fa.len() > 100, "{}", fa.len());
    assert!(fa == fb, "two builds of the same inputs differ");
    // No absolute path or temporary name leaks into the outputs.
    let tmp_text = tmp.path().to_string_lossy().into_owned();
    for (name, bytes) in &fa {
        assert!(
            !String::from_utf8_lossy(bytes).contains(&tmp_text),
            "{name} contains a path"
        );
    }
    // Rebuilding over an existing bundle replaces it and leaves nothing beside it.
    ok(&assao(&["build", "--out", a.to_str().unwrap()]));
    let mut siblings: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    siblings.sort();
    assert_eq!(siblings, ["a", "b"]);

    let text = ok(&assao(&["build", "--check", a.to_str().unwrap()]));
    assert!(text.contains("up to date"), "{text}");

    // A stale file, an extra file and a missing file are each reported, with exit code 1.
    let module = fa
        .iter()
        .find(|(n, _)| n.ends_with(".sm51.hlsl"))
        .unwrap()
        .0
        .clone();
    std::fs::write(a.join(&module), "stale").unwrap();
    std::fs::write(a.join("modules/extra.wgsl"), "").unwrap();
    let missing = fa
        .iter()
        .find(|(n, _)| n.ends_with(".msl"))
        .unwrap()
        .0
        .clone();
    std::fs::remove_file(a.join(&missing)).unwrap();
    let out = assao(&["build", "--check", a.to_str().unwrap()]);
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains(&format!("changed: {module}")), "{text}");
    assert!(text.contains("extra: modules/extra.wgsl"), "{text}");
    assert!(text.contains(&format!("missing: {missing}")), "{text}");
    assert!(text.contains("out of date"), "{text}");
}

#[test]
fn refuses_to_overwrite_a_directory_that_is_not_a_bundle() {
    let tmp = tempfile::tempdir().unwrap();
    let precious = tmp.path().join("src");
    std::fs::create_dir(&precious).unwrap();
    std::fs::write(precious.join("main.rs"), "fn main() {}").unwrap();
    let out = assao(&["build", "--out", precious.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not an ASSAO bundle") && err.contains("refusing"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(precious.join("main.rs")).unwrap(),
        "fn main() {}"
    );
    let entries: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
    assert_eq!(
        entries.len(),
        1,
        "no temporary directory may be left behind"
    );
}

#[test]
fn a_killed_builds_leftovers_are_removed_by_the_next_build() {
    // What `assao build` leaves when killed mid-write: its temporary bundle and, while
    // swapping, the previous one, each tagged with its process id (here one that cannot run:
    // Linux's largest pid is 2^22). Another bundle's and a running process's stay.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    let dead = 4_194_305 + 7;
    let stale = [
        format!(".b.assao-tmp-{dead}"),
        format!(".b.assao-old-{dead}"),
    ];
    let kept = [
        format!(".other.assao-tmp-{dead}"),
        format!(".b.assao-tmp-{}", std::process::id()),
    ];
    for name in stale.iter().chain(&kept) {
        std::fs::create_dir_all(tmp.path().join(name).join("modules")).unwrap();
    }
    ok(&assao(&["build", "--out", out.to_str().unwrap()]));
    for name in &stale {
        assert!(!tmp.path().join(name).exists(), "{name} was left");
    }
    for name in &kept {
        assert!(tmp.path().join(name).exists(), "{name} was removed");
    }
    assert!(out.join("manifest.ron").is_file());
}

#[test]
fn a_bad_preset_fails_with_file_line_and_field_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let presets = tmp.path().join("presets");
    std::fs::create_dir(&presets).unwrap();
    std::fs::write(presets.join("ok.ron"), "(base: \"medium\")").unwrap();
    std::fs::write(
        presets.join("bad.ron"),
        "// A custom preset.\n(\n    base: \"high\",\n    settings: (sharpness: 1.5),\n)\n",
    )
    .unwrap();
    let out_dir = tmp.path().join("bundle");
    let out = assao(&[
        "build",
        "--presets",
        presets.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.ron:4:"), "{err}");
    assert!(
        err.contains("bad.ron:4:16: field `settings.sharpness`") && err.contains("[0, 1]"),
        "{err}"
    );
    assert!(!out_dir.exists());
}

#[test]
fn a_device_given_as_a_text_file_is_refused_not_read_without_end() {
    // /dev/zero would be read until memory runs out.
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("bundle");
    let o = out_dir.to_str().unwrap();
    for args in [
        &["build", "--manifest", "/dev/zero", "--out", o][..],
        &["build", "--presets", "/dev/zero", "--out", o][..],
    ] {
        let out = assao(args);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("/dev/zero: not a regular file"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(!out_dir.exists());
}

#[test]
fn a_single_preset_file_builds_only_its_modules() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("high-nomips.ron");
    std::fs::write(&file, "(base: \"high\", features: (depth_mips: false))").unwrap();
    let out_dir = tmp.path().join("bundle");
    let text = ok(&assao(&[
        "build",
        "--presets",
        file.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]));
    assert!(text.contains("1 presets"), "{text}");
    let manifest = std::fs::read_to_string(out_dir.join("manifest.ron")).unwrap();
    assert!(manifest.contains("name: \"high-nomips\""));
    assert!(
        !manifest.contains("depth-mip."),
        "no depth MIP module without depth MIPs"
    );
}

#[test]
fn check_of_a_file_and_a_missing_preset_directory_say_what_is_wrong_once() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("notes.txt");
    std::fs::write(&file, "x").unwrap();
    let out = assao(&["build", "--check", file.to_str().unwrap()]);
    assert!(!out.status.success());
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert!(text.contains("notes.txt: is not an ASSAO bundle"), "{text}");
    assert!(!text.contains("run `assao build"), "{text}");
    assert_eq!(text.matches("not an ASSAO bundle").count(), 1, "{text}");
    // A directory that is not a bundle: the same, not a list of differences.
    let other = tmp.path().join("src");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("main.rs"), "fn main() {}").unwrap();
    let out = assao(&["build", "--check", other.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", common::text(&out));
    assert!(common::text(&out).contains("src: is not an ASSAO bundle"));
    let missing = tmp.path().join("missing");
    let out = assao(&["build", "--presets", missing.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    // The cause once: the error's message holds it, so it is not also printed as a source.
    assert_eq!(err.matches("os error 2").count(), 1, "{err}");
}

#[cfg(unix)]
#[test]
fn an_interrupted_rebuild_leaves_a_whole_bundle_and_no_temporary() {
    // SIGINT at delays spread over a rebuild (about 0.8 s in a debug build): whenever it
    // lands, the command exits 130 (or 0, if it finished first), the name holds a whole
    // bundle (the same inputs give the same bytes, old or new) and nothing is left beside it.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    ok(&assao(&["build", "--out", out.to_str().unwrap()]));
    let whole = files(&out);
    let mut interrupted = 0;
    for step in 0..10 {
        let child = std::process::Command::new(env!("CARGO_BIN_EXE_assao"))
            .current_dir(common::repo())
            .args(["build", "--out"])
            .arg(&out)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(100 + 80 * step));
        let sent = std::process::Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap();
        let done = child.wait_with_output().unwrap();
        let said = common::text(&done);
        match done.status.code() {
            Some(130) => {
                interrupted += 1;
                assert!(said.contains("interrupted"), "{said}");
            }
            // Finished before the signal came (the kill then finds no process or a zombie).
            Some(0) => {}
            other => panic!("exit {other:?} after SIGINT at step {step} ({sent}): {said}"),
        }
        assert!(
            files(&out) == whole,
            "step {step}: the bundle changed or is partial"
        );
        let entries: Vec<_> = std::fs::read_dir(tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(entries, ["b"], "step {step}: left beside the bundle");
    }
    assert!(interrupted > 0, "no build was interrupted");
}

#[cfg(unix)]
#[test]
fn a_build_through_a_symbolic_link_replaces_the_bundle_it_points_to() {
    let tmp = tempfile::tempdir().unwrap();
    let (real, link) = (tmp.path().join("real"), tmp.path().join("link"));
    ok(&assao(&["build", "--out", real.to_str().unwrap()]));
    std::os::unix::fs::symlink("real", &link).unwrap();
    std::fs::write(real.join("modules/stale.wgsl"), "old").unwrap();
    ok(&assao(&["build", "--out", link.to_str().unwrap()]));
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(
        !real.join("modules/stale.wgsl").exists(),
        "the bundle was not replaced"
    );
    // A dangling link gets its bundle where it points.
    let dangling = tmp.path().join("dangling");
    std::os::unix::fs::symlink("made", &dangling).unwrap();
    ok(&assao(&["build", "--out", dangling.to_str().unwrap()]));
    assert!(tmp.path().join("made/manifest.ron").is_file());
    let mut names: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["dangling", "link", "made", "real"]);
}
