//! Property tests of `assao run`'s readers: depth and normal images (16-bit PNG, 8-bit PNG,
//! EXR of f32 and f16 channels) with bytes set, inserted, deleted or cut, and PNG chunks'
//! CRCs made right again half the time so that the decoder reads past them. No input panics,
//! and every error names the file. `ASSAO_FUZZ_CASES` sets the cases (default 10⁴; the long
//! run of `docs/testing.md` uses more).

use super::{load_depth, load_normals};
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("ASSAO_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

/// Small valid images of every kind the readers take, encoded in memory once:
/// (extension, bytes).
static SEEDS: std::sync::LazyLock<Vec<(&'static str, Vec<u8>)>> = std::sync::LazyLock::new(seeds);

fn seeds() -> Vec<(&'static str, Vec<u8>)> {
    let (w, h) = (7u32, 5u32);
    let encode = |img: image::DynamicImage, format| {
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, format).unwrap();
        out.into_inner()
    };
    let depth16 =
        image::ImageBuffer::from_fn(w, h, |x, y| image::Luma([(x * 9000 + y * 300) as u16]));
    let normals8 =
        image::RgbImage::from_fn(w, h, |x, y| image::Rgb([x as u8 * 30, y as u8 * 40, 200]));
    let rgb32 = image::Rgb32FImage::from_fn(w, h, |x, y| {
        image::Rgb([x as f32 / 7.0, y as f32 / 5.0, 0.5])
    });
    // An EXR with one f16 channel `Z`, as some engines dump depth.
    let mut z16 = std::io::Cursor::new(Vec::new());
    {
        use exr::prelude::*;
        let channel = AnyChannel::new(
            "Z",
            FlatSamples::F16((0..w * h).map(|i| f16::from_f32(i as f32 / 35.0)).collect()),
        );
        let layer = Layer::new(
            (w as usize, h as usize),
            LayerAttributes::named("depth"),
            Encoding::FAST_LOSSLESS,
            AnyChannels::sort(vec![channel].into()),
        );
        Image::from_layer(layer)
            .write()
            .to_buffered(&mut z16)
            .unwrap();
    }
    vec![
        ("png", encode(depth16.into(), image::ImageFormat::Png)),
        ("png", encode(normals8.into(), image::ImageFormat::Png)),
        ("exr", encode(rgb32.into(), image::ImageFormat::OpenExr)),
        ("exr", z16.into_inner()),
    ]
}

/// One edit of a file's bytes, at a share of its length.
#[derive(Clone, Debug)]
enum Edit {
    Set { at: f64, byte: u8 },
    Insert { at: f64, bytes: Vec<u8> },
    Delete { at: f64, len: usize },
    Cut { at: f64 },
}

fn edit() -> impl Strategy<Value = Edit> {
    let byte = prop_oneof![any::<u8>(), Just(0u8), Just(0xff), Just(0x7f), Just(0x80)];
    prop_oneof![
        4 => (0.0..1.0f64, byte).prop_map(|(at, byte)| Edit::Set { at, byte }),
        1 => (0.0..1.0f64, proptest::collection::vec(any::<u8>(), 1..9))
            .prop_map(|(at, bytes)| Edit::Insert { at, bytes }),
        1 => (0.0..1.0f64, 1usize..17).prop_map(|(at, len)| Edit::Delete { at, len }),
        1 => (0.0..1.0f64).prop_map(|at| Edit::Cut { at }),
    ]
}

fn mutate(mut bytes: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let at = |share: f64, n: usize| ((share * n as f64) as usize).min(n);
        match e {
            Edit::Set { at: share, byte } => {
                if !bytes.is_empty() {
                    let i = at(*share, bytes.len() - 1);
                    bytes[i] = *byte;
                }
            }
            Edit::Insert {
                at: share,
                bytes: new,
            } => {
                let i = at(*share, bytes.len());
                bytes.splice(i..i, new.iter().copied());
            }
            Edit::Delete { at: share, len } => {
                let i = at(*share, bytes.len());
                bytes.drain(i..(i + len).min(bytes.len()));
            }
            Edit::Cut { at: share } => bytes.truncate(at(*share, bytes.len())),
        }
    }
    bytes
}

/// CRC-32 (ISO-HDLC, PNG's), bit by bit: a handful of short chunks per case.
fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Rewrites the CRC of every whole chunk of a PNG, so that a decoder checks the content.
fn fix_png_crcs(bytes: &mut [u8]) {
    let mut at = 8;
    while at + 12 <= bytes.len() {
        let len = u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        let Some(end) = (at + 8).checked_add(len).filter(|e| e + 4 <= bytes.len()) else {
            return;
        };
        let crc = crc32(&bytes[at + 4..end]);
        bytes[end..end + 4].copy_from_slice(&crc.to_be_bytes());
        at = end + 4;
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_depth_and_normal_images_load_or_fail_naming_the_file(
        seed in 0usize..4,
        edits in proptest::collection::vec(edit(), 1..6),
        fix_crcs in any::<bool>(),
    ) {
        thread_local! {
            static DIR: tempfile::TempDir = tempfile::tempdir().unwrap();
        }
        let (ext, bytes) = &SEEDS[seed];
        let mut bytes = mutate(bytes.clone(), &edits);
        if *ext == "png" && fix_crcs {
            fix_png_crcs(&mut bytes);
        }
        let path = DIR.with(|d| d.path().join(format!("fuzzed.{ext}")));
        std::fs::write(&path, &bytes).unwrap();
        let results = [load_depth(&path).map(drop), load_normals(&path).map(drop)];
        for e in results.into_iter().filter_map(Result::err) {
            let message = format!("{e:#}");
            prop_assert!(message.contains(&*path.to_string_lossy()), "{message}");
        }
    }
}

#[test]
fn the_seeds_load() {
    let dir = tempfile::tempdir().unwrap();
    for (i, (ext, bytes)) in SEEDS.iter().enumerate() {
        let path = dir.path().join(format!("seed{i}.{ext}"));
        std::fs::write(&path, bytes).unwrap();
        // Each seed is the depth or the normals kind; the 8-bit PNG is normals only.
        let depth = load_depth(&path);
        let normals = load_normals(&path);
        assert!(depth.is_ok() || i == 1, "seed {i}: {:?}", depth.err());
        assert!(
            normals.is_ok() || i == 0 || i == 3,
            "seed {i}: {:?}",
            normals.err()
        );
    }
}
