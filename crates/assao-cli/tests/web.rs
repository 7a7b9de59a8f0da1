//! The web page (`web/index.html`, `web/assao.js`) in a real browser: headless Chromium runs
//! the default bundle's compute path through its own WebGPU (Dawn/Tint on SwiftShader) and
//! the fragment path through WebGL2 (ANGLE on SwiftShader), from the bundle directory alone,
//! on frames written by `assao inputs` (clutter at 96×64, left-handed standard depth; room_corner
//! at 80×48, right-handed reversed infinite depth), and each AO is compared here with
//! the CPU oracle's file of the same stage (compute for WebGPU, fragment for WebGL2).
//!
//! Chromium must be installed (Debian package `chromium`); without it the tests fail, they
//! never skip. Everything is served by a small HTTP/1.1 file server on 127.0.0.1 that lives
//! as long as its test; the page's `hold` URL (answered after 300 ms) keeps one request in
//! flight while the page works, because headless Chromium's virtual time
//! (`--virtual-time-budget`) stands still while a fetch is pending but races ahead while the
//! page only waits on the GPU, and `--dump-dom` would otherwise print the page before the
//! results. All ten runs (5 presets × supplied and reconstructed normals, both paths) share
//! one Chromium start (12 s on a 2-core machine); the rejected-shader test starts a second
//! one (5 s), in parallel.
//!
//! Tolerances, chosen from what was measured (Chromium 156.0.8078.159, SwiftShader for both
//! APIs): every preset and normal source agreed with the oracle within 1/255 on 100 % of the
//! pixels (98.2 to 99.7 % equal), the largest difference 1/255, on both paths — SwiftShader filters rgba8unorm
//! through the sampler (Low's compute blur and apply) as precisely as the oracle, and the
//! adaptive preset's importance map came out the same, so none of the foreign-host
//! allowances for a sampler's filter precision (97 % within 1/255, `tests/foreign/mod.rs`) or
//! for an importance step (16/255) was needed. The test holds every run to the project's
//! final-output tolerance (`tests/gpu_vs_cpu.rs`): within 1/255 on 99.9 % of the pixels,
//! never beyond 3/255, which leaves room for a Chromium update whose Tint or SwiftShader
//! rounds a float differently (an 8-bit rounding boundary gives 1 step, a tap offset at a
//! rounding half a few steps on single pixels) and no more. The oracle's frame must be
//! shadowed (below 230/255) over a tenth of its pixels, so that a page that wrote nothing
//! fails.

mod common;

use assao_manifest::{Manifest, NormalSource, Stage, Target};
use common::{assao, ok, repo};
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

const PRESETS: [&str; 5] = ["lowest", "low", "medium", "high", "highest"];
/// The second frame's scene (right-handed, reversed, infinite depth).
const SECOND_SCENE: &str = "room_corner";
const NORMALS: [&str; 2] = ["supplied", "reconstructed"];
/// Within 1/255 on this share of the pixels, never beyond `MAX_DIFF` (see the module docs).
const WITHIN_1: f64 = 0.999;
const MAX_DIFF: u8 = 3;
/// The longest a Chromium run may take before it is killed and the test fails.
const CHROMIUM_DEADLINE: Duration = Duration::from_secs(100);

/// One test's served directory: `web/` (copied from the repository), `bundle/` (the default
/// bundle), `inputs/` (one frame), and the server, stopped (then the directory removed) when
/// the test ends.
struct Fixture {
    server: Server,
    root: tempfile::TempDir,
}

impl Fixture {
    fn new() -> Fixture {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path();
        ok(&assao(&[
            "build",
            "--out",
            dir.join("bundle").to_str().unwrap(),
        ]));
        ok(&assao(&[
            "inputs",
            "--scene",
            "clutter",
            "--size",
            "96x64",
            "--out",
            dir.join("inputs").to_str().unwrap(),
        ]));
        // A second scene in an engine's other depth convention.
        ok(&assao(&[
            "inputs",
            "--scene",
            SECOND_SCENE,
            "--size",
            "80x48",
            "--rh",
            "--reversed-z",
            "--infinite",
            "--out",
            dir.join("inputs-rh").to_str().unwrap(),
        ]));
        copy_dir(&repo().join("web"), &dir.join("web"));
        let server = Server::start(dir.to_owned());
        Fixture { server, root }
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let path = entry.path();
        if path.is_dir() {
            copy_dir(&path, &to.join(entry.file_name()));
        } else {
            std::fs::copy(&path, to.join(entry.file_name())).unwrap();
        }
    }
}

// ---------------------------------------------------------------------------------------
// A tiny HTTP/1.1 file server: GET only, one request per connection, 404 for anything that
// is not a file under the root.

struct Server {
    port: u16,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Server {
    fn start(root: PathBuf) -> Server {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind 127.0.0.1");
        listener.set_nonblocking(true).unwrap();
        let port = listener.local_addr().unwrap().port();
        let stop = Arc::new(AtomicBool::new(false));
        let stopping = stop.clone();
        let thread = std::thread::spawn(move || {
            while !stopping.load(Ordering::Relaxed) {
                match listener.accept() {
                    Ok((stream, _)) => {
                        let root = root.clone();
                        std::thread::spawn(move || serve(&root, stream));
                    }
                    // Nothing waiting (non-blocking), or a failed accept: look again soon.
                    Err(_) => std::thread::sleep(Duration::from_millis(5)),
                }
            }
        });
        Server {
            port,
            stop,
            thread: Some(thread),
        }
    }

    fn url(&self, path: &str) -> String {
        format!("http://127.0.0.1:{}/{path}", self.port)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript; charset=utf-8",
        Some("json") => "application/json",
        Some("wgsl") => "text/wgsl; charset=utf-8",
        Some("vert" | "frag" | "ron" | "md") => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

fn serve(root: &Path, stream: TcpStream) {
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_read_timeout(Some(Duration::from_secs(10)));
    let _ = stream.set_write_timeout(Some(Duration::from_secs(10)));
    let mut reader = BufReader::new(&stream);
    let mut request = String::new();
    if reader.read_line(&mut request).is_err() {
        return;
    }
    // The headers, up to the blank line (a GET has no body).
    loop {
        let mut line = String::new();
        match reader.read_line(&mut line) {
            Ok(0) | Err(_) => return,
            Ok(_) if line == "\r\n" || line == "\n" => break,
            Ok(_) => {}
        }
    }
    let mut parts = request.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    let path = target.split(['?', '#']).next().unwrap_or("");
    let respond = |status: &str, kind: &str, body: &[u8]| {
        let head = format!(
            "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\n\
             Cache-Control: no-store\r\nConnection: close\r\n\r\n",
            body.len()
        );
        let mut s = &stream;
        let _ = s
            .write_all(head.as_bytes())
            .and_then(|()| s.write_all(body));
    };
    if method != "GET" {
        return respond("405 Method Not Allowed", "text/plain", b"GET only\n");
    }
    if path == "/hold" {
        std::thread::sleep(Duration::from_millis(300));
        return respond("200 OK", "text/plain", b"held\n");
    }
    let relative = path.trim_start_matches('/');
    let safe = !relative.split('/').any(|c| c == ".." || c.contains('\\'));
    let file = root.join(relative);
    match std::fs::read(&file) {
        Ok(body) if safe && file.is_file() => respond("200 OK", content_type(&file), &body),
        _ => respond("404 Not Found", "text/plain", b"not found\n"),
    }
}

// ---------------------------------------------------------------------------------------
// Chromium.

/// Runs headless Chromium on `url` with WebGPU and WebGL2 on SwiftShader and returns the
/// results JSON the page wrote into `<pre id="results">`.
fn run_page(url: &str) -> serde_json::Value {
    let run = common::chromium::run(
        &[
            "--disable-gpu-sandbox",
            "--virtual-time-budget=20000",
            // WebGL2: ANGLE on SwiftShader.
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            // WebGPU: Dawn on SwiftShader's Vulkan.
            "--enable-unsafe-webgpu",
            "--enable-features=Vulkan",
            "--use-vulkan=swiftshader",
            "--use-webgpu-adapter=swiftshader",
            "--dump-dom",
        ],
        url,
        CHROMIUM_DEADLINE,
    );
    let (dom, log, status) = (run.stdout, run.log, run.status);
    let tail = common::chromium::tail;
    let results = dom
        .split_once("<pre id=\"results\">")
        .and_then(|(_, rest)| rest.split_once("</pre>"))
        .map(|(text, _)| unescape(text))
        .filter(|t| !t.trim().is_empty())
        .unwrap_or_else(|| {
            panic!(
                "the page wrote no results ({status}) on {url}; the DOM:\n{}\nchromium's log:\n{}",
                tail(&dom),
                tail(&log)
            )
        });
    let value: serde_json::Value = serde_json::from_str(&results)
        .unwrap_or_else(|e| panic!("the results are not JSON ({e}): {results}"));
    assert_eq!(value["done"], true, "{value}");
    value
}

/// Undoes the HTML serialisation of a text node.
fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&nbsp;", "\u{a0}")
        .replace("&amp;", "&")
}

/// The page's URL for `presets` × `normals` on `path`, reading the bundle in `bundle` and the
/// frame in `inputs/`.
fn page_url(f: &Fixture, bundle: &str, presets: &[&str], normals: &[&str], path: &str) -> String {
    page_url_of(f, bundle, "inputs", presets, normals, path)
}

fn page_url_of(
    f: &Fixture,
    bundle: &str,
    inputs: &str,
    presets: &[&str],
    normals: &[&str],
    path: &str,
) -> String {
    f.server.url(&format!(
        "web/index.html?bundle=../{bundle}&inputs=../{inputs}&preset={}&normals={}&path={path}&hold=/hold",
        presets.join(","),
        normals.join(",")
    ))
}

/// One path's AO against the oracle file: `None` if within the tolerances, else why not.
fn compare(name: &str, result: &serde_json::Value, oracle: &[u8]) -> Option<String> {
    if let Some(e) = result["error"].as_str() {
        return Some(format!("{name}: the page reported: {e}"));
    }
    let Some(ao) = result["ao"].as_str().map(common::base64) else {
        return Some(format!("{name}: no AO in {result}"));
    };
    if ao.len() != oracle.len() {
        return Some(format!(
            "{name}: {} AO bytes, want {}",
            ao.len(),
            oracle.len()
        ));
    }
    let diffs: Vec<u8> = ao.iter().zip(oracle).map(|(a, b)| a.abs_diff(*b)).collect();
    let n = diffs.len() as f64;
    let exact = diffs.iter().filter(|&&d| d == 0).count() as f64 / n;
    let close = diffs.iter().filter(|&&d| d <= 1).count() as f64 / n;
    let worst = diffs.iter().copied().max().unwrap_or(0);
    let shadowed = oracle.iter().filter(|&&v| v < 230).count() as f64 / n;
    assert!(
        shadowed > 0.1,
        "{name}: only {:.1} % of the oracle's pixels are shadowed",
        100.0 * shadowed
    );
    eprintln!(
        "{name}: {:.2} % equal, {:.2} % within 1/255, max {worst}/255 ({:.0} % of the oracle below 230)",
        100.0 * exact,
        100.0 * close,
        100.0 * shadowed
    );
    (close < WITHIN_1 || worst > MAX_DIFF).then(|| {
        format!(
            "{name}: {:.3} % within 1/255 (want {:.1} %), max {worst} (want <= {MAX_DIFF})",
            100.0 * close,
            100.0 * WITHIN_1
        )
    })
}

/// Whether every fragment module of the preset's F32 frame has its GLSL ES 3.00 pair (the
/// adaptive preset's do not: they need a storage buffer).
fn has_es300(manifest: &Manifest, preset: &str, normals: &str) -> bool {
    let source = if normals == "supplied" {
        NormalSource::Supplied
    } else {
        NormalSource::Reconstructed
    };
    let blur = manifest.preset(preset).unwrap().settings.blur_pass_count;
    let (_, frame) = manifest
        .frame(
            preset,
            source,
            assao_manifest::DepthPrecision::F32,
            Stage::Fragment,
            blur,
        )
        .unwrap();
    frame.steps.iter().all(|s| {
        let m = manifest.module(&s.module).unwrap();
        [Target::GlslEs300Vertex, Target::GlslEs300Fragment]
            .iter()
            .all(|&t| m.target(t).is_some_and(|t| t.file.is_some()))
    })
}

#[test]
fn the_bundle_runs_in_chromium_through_webgpu_and_webgl2_and_matches_the_oracle() {
    let f = Fixture::new();
    let (failures, webgl2_runs) = check_page(&f, "inputs", &PRESETS);
    assert_eq!(
        webgl2_runs, 8,
        "the four non-adaptive presets x two normal sources run on WebGL2"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_second_scene_in_right_handed_reversed_infinite_depth_matches_the_oracle_too() {
    let f = Fixture::new();
    let (failures, webgl2_runs) = check_page(&f, "inputs-rh", &["lowest", "medium", "highest"]);
    assert_eq!(
        webgl2_runs, 4,
        "lowest and medium x two normal sources run on WebGL2"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Runs `presets` × both normal sources on both paths on the frame in `inputs/`; the failures
/// and how many WebGL2 runs were compared.
fn check_page(f: &Fixture, inputs: &str, presets: &[&str]) -> (Vec<String>, usize) {
    let dir = f.root.path();
    let manifest = Manifest::read_dir(&dir.join("bundle")).unwrap();
    let results = run_page(&page_url_of(f, "bundle", inputs, presets, &NORMALS, "both"));
    let runs = results["runs"]
        .as_array()
        .unwrap_or_else(|| panic!("no runs in {results}"));
    assert_eq!(runs.len(), presets.len() * NORMALS.len(), "{results}");
    let frame: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(inputs).join("frame.json")).unwrap())
            .unwrap();
    let mut failures = Vec::new();
    let mut webgl2_runs = 0;
    for run in runs {
        let (preset, normals) = (
            run["preset"].as_str().unwrap(),
            run["normals"].as_str().unwrap(),
        );
        if let Some(e) = run["error"].as_str() {
            failures.push(format!("{preset} {normals}: {e}"));
            continue;
        }
        let files = frame["presets"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == preset)
            .map(|p| &p[normals])
            .unwrap();
        let oracle = |stage: &str| {
            std::fs::read(dir.join(inputs).join(files[stage].as_str().unwrap())).unwrap()
        };

        let gpu = &run["webgpu"];
        if let Some(adapter) = gpu["adapter"].as_str() {
            assert!(
                adapter.to_lowercase().contains("swiftshader"),
                "WebGPU adapter {adapter}"
            );
        }
        failures.extend(compare(
            &format!("WebGPU {preset} {normals}"),
            gpu,
            &oracle("oracle_compute"),
        ));

        let gl = &run["webgl2"];
        let name = format!("WebGL2 {preset} {normals}");
        if has_es300(&manifest, preset, normals) {
            if let Some(renderer) = gl["renderer"].as_str() {
                assert!(
                    renderer.contains("SwiftShader"),
                    "WebGL2 renderer {renderer}"
                );
            }
            failures.extend(compare(&name, gl, &oracle("oracle_fragment")));
            webgl2_runs += 1;
        } else {
            // The page says why it cannot run this preset (the bundle's reason), not a
            // half-made result.
            let e = gl["error"].as_str().unwrap_or_default();
            if !(e.contains("has no GlslEs300") && e.contains("storage buffer")) {
                failures.push(format!(
                    "{name}: want the bundle's reason for no ES 3.00 files, got {gl}"
                ));
            }
        }
    }
    (failures, webgl2_runs)
}

/// Appends a line that is not WGSL (or GLSL) to one module file of a copy of the bundle.
fn break_file(bundle: &Path, file: &str) {
    let path = bundle.join(file);
    let mut text = std::fs::read_to_string(&path).unwrap();
    text.push_str("\nthis is not a shader;\n");
    std::fs::write(&path, text).unwrap();
}

#[test]
fn a_shader_that_chromium_rejects_is_reported_with_its_module_and_the_compilers_message() {
    let f = Fixture::new();
    let dir = f.root.path();
    let broken = dir.join("broken");
    copy_dir(&dir.join("bundle"), &broken);
    let manifest = Manifest::read_dir(&broken).unwrap();
    let high = manifest.preset("high").unwrap();
    let perm = high
        .permutations
        .iter()
        .find(|p| {
            p.normals == NormalSource::Supplied && p.depth == assao_manifest::DepthPrecision::F32
        })
        .unwrap();
    // The generate module of each stage.
    let generate = |stage: Stage| {
        let plan = perm.stage(stage).unwrap();
        let slug = &plan
            .passes
            .iter()
            .find(|(p, _)| *p == assao_manifest::Pass::Generate)
            .unwrap()
            .1;
        manifest.module(slug).unwrap()
    };
    let (compute, fragment) = (generate(Stage::Compute), generate(Stage::Fragment));
    let wgsl = compute.target(Target::Wgsl).unwrap().file.clone().unwrap();
    let frag = fragment
        .target(Target::GlslEs300Fragment)
        .unwrap()
        .file
        .clone()
        .unwrap();
    break_file(&broken, &wgsl);
    break_file(&broken, &frag);

    let results = run_page(&page_url(&f, "broken", &["high"], &["supplied"], "both"));
    let gpu = results["webgpu"]["error"]
        .as_str()
        .unwrap_or_else(|| panic!("no WebGPU error: {results}"));
    assert!(gpu.contains(&compute.slug) && gpu.contains(&wgsl), "{gpu}");
    assert!(gpu.contains("Tint rejected"), "{gpu}");
    let gl = results["webgl2"]["error"]
        .as_str()
        .unwrap_or_else(|| panic!("no WebGL2 error: {results}"));
    assert!(gl.contains("ANGLE rejected") && gl.contains(&frag), "{gl}");
    assert!(gl.contains("ERROR"), "the compiler's own message: {gl}");
}
