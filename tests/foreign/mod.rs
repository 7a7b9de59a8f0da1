//! Shared by the foreign-host tests (`host_vulkan.rs`, `host_gl.rs`): a bundle written once,
//! the cases (preset, normals, depth convention, size, precision, scissor, blur setting), their
//! inputs from a built-in scene and the CPU oracle's AO to compare each host's with.
//!
//! The uniform buffer's bytes come from the toolkit's packer (`assao_model::uniforms`), as the
//! scene and the oracle make the other inputs: a host ports no formula, it takes the buffer
//! size, the fields that size its dispatches and draws and everything else from the manifest.
//!
//! Tolerances, as the GPU-vs-oracle tests' (`tests/gpu_vs_cpu.rs` says where they come from):
//! the final output within 1/255 on 99.9 % of pixels, never beyond 3/255; where the blur and
//! apply filter through a sampler (Low in compute: the API filters rgba8unorm at its own
//! precision, the oracle exactly) within 1/255 on 97 %; the adaptive preset, compared here with
//! the oracle's own importance map rather than the GPU's (an 8-bit importance one step off
//! changes a texel's tap count), within 1/255 on 99 %, never beyond 16/255. The oracle's frame
//! must be shadowed over a tenth of its pixels, so that a host that wrote nothing fails.
#![allow(dead_code)]

use assao_model::bindings::slice_normals_in;
use assao_model::uniforms::{pack_constants, FrameInputs, Projection};
use assao_model::{DepthPrecision, Features, NormalSource, Preset, Stage};
use assao_reference::oracle;
use assao_reference::scene::{DepthConvention, FarPlane, Handedness, Scene, ZRange};
use std::path::Path;
use std::sync::OnceLock;

/// The default bundle, written once for every test of a file.
pub fn bundle() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    let dir = DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let inputs = assao_compiler::BundleInputs::builtin().unwrap();
        let bundle = assao_compiler::Bundle::build(&inputs, &|| {}).unwrap();
        bundle.write(&dir.path().join("bundle")).unwrap();
        dir
    });
    Box::leak(dir.path().join("bundle").into_boxed_path())
}

/// A scene with occlusion over much of the frame at these small sizes (corners, stacked
/// boxes and spheres): the comparison is over shadowed pixels, not over sky and open floor.
pub const SCENE: &str = "clutter";

pub const PRESETS: [&str; 5] = ["lowest", "low", "medium", "high", "highest"];

pub const STANDARD: DepthConvention = DepthConvention {
    handedness: Handedness::Left,
    z: ZRange::Standard,
    far: FarPlane::Finite,
};
pub const REVERSED: DepthConvention = DepthConvention {
    handedness: Handedness::Right,
    z: ZRange::Reversed,
    far: FarPlane::Infinite,
};

#[derive(Clone, Debug)]
pub struct Case {
    pub preset: &'static str,
    pub supplied: bool,
    pub conv: DepthConvention,
    pub size: [u32; 2],
    pub depth: DepthPrecision,
    pub scissor: Option<[u32; 4]>,
    pub blur: Option<u32>,
}

/// A case at the odd default size, f32 depths, no scissor, the preset's blur setting.
pub fn case(preset: &'static str, supplied: bool, conv: DepthConvention) -> Case {
    Case {
        preset,
        supplied,
        conv,
        size: [67, 45],
        depth: DepthPrecision::F32,
        scissor: None,
        blur: None,
    }
}

/// Every preset × supplied or reconstructed normals × standard or reversed Z.
pub fn every_preset() -> Vec<Case> {
    let mut cases = Vec::new();
    for preset in PRESETS {
        for supplied in [true, false] {
            for conv in [STANDARD, REVERSED] {
                cases.push(case(preset, supplied, conv));
            }
        }
    }
    cases
}

/// What a host is given for one frame.
pub struct Input<'a> {
    pub preset: &'static str,
    pub normals: Option<&'a [[u8; 4]]>,
    pub depth_precision: DepthPrecision,
    pub viewport: [u32; 2],
    pub depth: &'a [f32],
    pub constants: &'a [u8],
    pub blur_pass_count: u32,
}

/// What a host returns for a case: the AO (W×H bytes) and, when it can read them back, the
/// normals it reconstructed (W×H RGBA8, as the `reconstructed_normals` object holds them).
pub struct HostFrame {
    pub ao: Vec<u8>,
    pub reconstructed_normals: Option<Vec<u8>>,
}

impl From<Vec<u8>> for HostFrame {
    fn from(ao: Vec<u8>) -> HostFrame {
        HostFrame {
            ao,
            reconstructed_normals: None,
        }
    }
}

impl Case {
    /// Runs the case through `host` for a bundle stage, and the oracle; a failure description,
    /// if any. Where the host gives back the normals it reconstructed, the oracle is run again
    /// on those for the comparison, as the wgpu GPU tests do: a real GPU's arithmetic in the
    /// reconstruction differs from the oracle's (`tests/common`'s `oracle_on_gpu_inputs`).
    pub fn check<R: Into<HostFrame>>(
        &self,
        stage: Stage,
        host: impl FnOnce(&Input) -> Result<R, String>,
    ) -> Option<String> {
        let preset = Preset::builtin_named(self.preset).unwrap();
        let mut settings = preset.settings;
        if let Some(b) = self.blur {
            settings.blur_pass_count = b;
        }
        let render = Scene::builtin_named(SCENE)
            .unwrap()
            .render(self.size, self.conv);
        let engine = render.engine_normals();
        let (encoded, matrix) = (&engine.encoded, engine.world_to_view);
        let rgba: Vec<[u8; 4]> = engine
            .bytes
            .iter()
            .map(|b| [b[0], b[1], b[2], 255])
            .collect();
        let normals = if self.supplied {
            NormalSource::Supplied
        } else {
            NormalSource::Reconstructed
        };
        let projection = render.projection.to_cols_array_2d();
        let oracle_input = oracle::Input {
            f16_rounding: oracle::F16Rounding::TowardZero,
            depth: &render.device_depth,
            depth_size: self.size,
            viewport: self.size,
            normals: self.supplied.then_some(encoded.as_slice()),
            normals_unpack: [2.0, -1.0],
            normals_world_to_view: matrix,
            projection,
            scissor: self.scissor,
            preset: &preset,
            settings: &settings,
            depth_precision: self.depth,
            f16_normals: slice_normals_in(stage, NormalSource::Supplied, preset.features),
        };
        let mut cpu = oracle::run(&oracle_input).expect("oracle");
        let constants = pack_constants(
            &preset,
            &settings,
            &FrameInputs {
                viewport: self.size,
                scissor: self.scissor,
                projection: Projection::from_columns(projection).unwrap(),
                normals,
                normals_unpack: [2.0, -1.0],
                normals_world_to_view: matrix,
                depth: self.depth,
            },
        )
        .unwrap();
        let name = format!(
            "{stage} {} {normals} {}x{} {}{}{} {} {:?} blur {}",
            self.preset,
            self.size[0],
            self.size[1],
            self.conv.handedness.name(),
            if self.conv.z == ZRange::Reversed {
                " reversed-z"
            } else {
                ""
            },
            if self.conv.far == FarPlane::Infinite {
                " infinite"
            } else {
                ""
            },
            self.depth,
            self.scissor,
            settings.blur_pass_count
        );
        let ao = match host(&Input {
            preset: self.preset,
            normals: self.supplied.then_some(rgba.as_slice()),
            depth_precision: self.depth,
            viewport: self.size,
            depth: &render.device_depth,
            constants: &constants,
            blur_pass_count: settings.blur_pass_count,
        }) {
            Ok(frame) => frame.into(),
            Err(e) => return Some(format!("{name}: {e}")),
        };
        let HostFrame {
            ao,
            reconstructed_normals,
        } = ao;
        if let (false, Some(bytes)) = (self.supplied, reconstructed_normals) {
            let host_normals: Vec<[f32; 3]> = bytes
                .chunks_exact(4)
                .map(|t| [t[0], t[1], t[2]].map(|v| v as f32 / 255.0))
                .collect();
            cpu = oracle::run(&oracle::Input {
                normals: Some(&host_normals),
                normals_unpack: [2.0, -1.0],
                normals_world_to_view: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                // The host's reconstructed normals are read as stored, never rounded to f16.
                f16_normals: false,
                ..oracle_input
            })
            .expect("oracle");
        }
        let sampled = stage == Stage::Compute
            && !preset.features.contains(Features::SMART_BLUR)
            && preset.name != "lowest";
        let (within, max) = if preset.features.contains(Features::ADAPTIVE) {
            (0.99, 16)
        } else if sampled {
            // The non-smart blur and apply filter through the sampler (Lowest's fused apply
            // and the fragment path filter by hand).
            (0.97, 3)
        } else {
            (0.999, 3)
        };
        let diffs: Vec<u8> = ao
            .iter()
            .zip(&cpu.output.data)
            .map(|(a, b)| a.abs_diff(*b))
            .collect();
        if diffs.len() != cpu.output.data.len() {
            return Some(format!(
                "{name}: {} AO bytes, want {}",
                ao.len(),
                diffs.len()
            ));
        }
        let close = diffs.iter().filter(|&&d| d <= 1).count() as f64 / diffs.len() as f64;
        let worst = diffs.iter().copied().max().unwrap_or(0);
        let shadowed =
            cpu.output.data.iter().filter(|&&v| v < 230).count() as f64 / diffs.len() as f64;
        assert!(
            shadowed > 0.1,
            "{name}: only {:.1} % of pixels are shadowed",
            100.0 * shadowed
        );
        eprintln!(
            "{name}: {:.2} % within 1/255, max {worst}, {:.0} % of pixels below 230/255",
            100.0 * close,
            100.0 * shadowed
        );
        (close < within || worst > max).then(|| {
            format!(
                "{name}: {:.3} % within 1/255 (want {:.1} %), max {worst} (want <= {max})",
                100.0 * close,
                100.0 * within
            )
        })
    }
}

/// Panics with every failure, after running every case.
pub fn assert_all(failures: impl IntoIterator<Item = Option<String>>) {
    let failures: Vec<String> = failures.into_iter().flatten().collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
