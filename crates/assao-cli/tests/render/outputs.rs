//! Outputs that cannot be finished (an interrupt, a write cut short, an unwritable path) and
//! inputs that are not regular files: nothing is left half-written, nothing waits for ever.

use super::*;

#[cfg(unix)]
#[test]
fn an_interrupted_render_exits_130_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.png");
    // About 12 s of CPU reference work: the interrupt comes long before it ends.
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_assao"))
        .current_dir(common::repo())
        .args([
            "render",
            "--scene",
            "clutter",
            "--size",
            "2048x2048",
            "--cpu",
        ])
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let done = child.wait_with_output().unwrap();
    let said = common::text(&done);
    assert_eq!(done.status.code(), Some(130), "{said}");
    assert!(said.contains("interrupted"), "{said}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[cfg(target_os = "linux")]
#[test]
fn an_image_write_cut_short_fails_and_leaves_nothing() {
    // A file-size limit of 1 KiB (SIGXFSZ ignored, so the write fails with EFBIG) stands in
    // for a full disk: the PNG (about 1.8 KB) cannot be written whole. The command must fail
    // and leave neither the image nor its temporary (image's own buffered file writer once
    // lost that error and left 1024 bytes under the name with exit 0).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ao.png");
    let done = std::process::Command::new("bash")
        .current_dir(common::repo())
        .arg("-c")
        .arg(r#"trap '' XFSZ; ulimit -f 1; exec "$0" "$@""#)
        .arg(env!("CARGO_BIN_EXE_assao"))
        .args([
            "render", "--scene", "pillars", "--size", "128x72", "--cpu", "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let said = common::text(&done);
    assert_eq!(done.status.code(), Some(1), "{said}");
    assert!(said.contains("File too large"), "{said}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn an_output_the_tool_cannot_write_is_refused_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("plain");
    std::fs::write(&file, "x").unwrap();
    let cases = [
        (dir.path().join("ao.jpg"), "an image output is PNG"),
        (dir.path().join("ao"), "an image output is PNG"),
        (file.join("ao.png"), "plain is a file, not a directory"),
        (dir.path().to_owned(), "is a directory"),
    ];
    for (out, needle) in cases {
        let o = out.to_str().unwrap();
        for args in [
            &[
                "render", "--scene", "pillars", "--size", "64x36", "--out", o,
            ][..],
            &["sheet", "--size", "16x9", "--out", o][..],
        ] {
            let done = assao(args);
            let said = common::text(&done);
            assert_eq!(done.status.code(), Some(1), "{args:?}: {said}");
            assert!(said.contains(needle), "{args:?}: {said}");
            // Refused before the engine opened.
            assert!(!said.contains("GPU:"), "{args:?}: {said}");
        }
    }
    // Output directories: a file there is refused before any work too.
    let f = file.to_str().unwrap();
    for (args, needle) in [
        (&["bench", "--quick", "--out", f][..], "--out "),
        (
            &["bench", "--quick", "--cache", f, "--out", "unused"][..],
            "--cache ",
        ),
        (&["diff", "old", "new", "--images", f][..], "--images "),
    ] {
        let said = common::text(&assao(args));
        assert!(
            said.contains(&format!("{needle}{f}: is a file, not a directory")),
            "{args:?}: {said}"
        );
        assert!(!said.contains("GPU:"), "{args:?}: {said}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[cfg(unix)]
#[test]
fn inputs_that_are_not_regular_files_are_refused_not_waited_on() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("depth.exr");
    common::mkfifo(&fifo);
    let out = dir.path().join("ao.png");
    let (f, o) = (fifo.to_str().unwrap(), out.to_str().unwrap());
    // Under `timeout`: a read of the FIFO would wait for a writer for ever.
    let limited = common::assao_within_a_minute;
    let run = limited(&[
        "run", "--depth", f, "--fov-y", "60", "--near", "0.1", "--out", o,
    ]);
    fails(&run, "depth.exr: cannot read: not a regular file");
    let depth = dir.path().join("d.png");
    image::ImageBuffer::<image::Luma<u16>, _>::from_pixel(8, 8, image::Luma([30000]))
        .save(&depth)
        .unwrap();
    let d = depth.to_str().unwrap();
    let normals = limited(&[
        "run",
        "--depth",
        d,
        "--normals",
        f,
        "--fov-y",
        "60",
        "--near",
        "0.1",
        "--out",
        o,
    ]);
    fails(&normals, "depth.exr: cannot read: not a regular file");
    let scene = limited(&["render", "--scene", f, "--out", o]);
    fails(&scene, "not a regular file and not a built-in scene");
    assert!(!out.exists());
}
