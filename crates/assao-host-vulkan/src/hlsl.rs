//! The bundle's HLSL through a second, independent compiler: glslang's HLSL front end
//! (`glslangValidator -D -V`) turns a module's `.sm51.hlsl` or `.sm60.hlsl` into SPIR-V, which
//! `spirv-opt --legalize-hlsl` legalises (HLSL front ends emit opaque values in `Private`
//! variables, here the `static const SamplerState` naga declares per sampler, until
//! legalisation propagates them; DXC does the same internally; lavapipe crashes on the
//! unlegalised module), and
//! the descriptor bindings follow the manifest's HLSL registers: `bN`, `tN`, `uN` (space S) is
//! binding N of set S, as glslang maps registers. naga's sampler heap (`SamplerState
//! nagaSamplerHeap[2048]` at `s0, space0`, which would collide with `b0`) and the group's
//! sampler index buffer (`t0, space255`, past any device's descriptor sets) are moved to the
//! first free bindings of set 0 by rewriting their two decorations, found by the names the
//! manifest gives (`hlsl_sampler_heap`).

use crate::Error;
use std::path::Path;
use std::process::Command;

/// A register as the manifest writes it, `t1` or `b0, space2`: (class, index, space).
pub fn register(text: &str) -> Option<(char, u32, u32)> {
    let (reg, space) = match text.split_once(',') {
        Some((r, s)) => (r.trim(), s.trim().strip_prefix("space")?.parse().ok()?),
        None => (text.trim(), 0),
    };
    let mut chars = reg.chars();
    let class = chars.next()?;
    Some((class, chars.as_str().parse().ok()?, space))
}

/// Compiles `file`'s entry point `entry` of glslang stage `stage` (`comp`, `vert`, `frag`) to
/// SPIR-V words with glslang.
pub fn compile(file: &Path, entry: &str, stage: &str) -> Result<Vec<u32>, Error> {
    static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let out = std::env::temp_dir().join(format!("assao-hlsl-{}-{n}.spv", std::process::id()));
    let run = Command::new("glslangValidator")
        .args(["-D", "-V", "--hlsl-offsets", "-S", stage, "-e", entry, "-o"])
        .arg(&out)
        .arg(file)
        .output();
    let result = match run {
        Err(e) => Err(Error::Vulkan(format!(
            "cannot run glslangValidator (Debian: glslang-tools): {e}"
        ))),
        Ok(o) => {
            let log = format!(
                "{}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
            // A wrong entry point is only a warning to glslang.
            if !o.status.success() || log.contains("Entry point not found") {
                Err(Error::Bundle {
                    path: file.display().to_string(),
                    message: format!("glslang rejected it: {}", log.trim()),
                })
            } else {
                legalize(&out, file)
                    .and_then(|()| std::fs::read(&out))
                    .map_err(|e| Error::Bundle {
                        path: out.display().to_string(),
                        message: e.to_string(),
                    })
                    .and_then(|bytes| {
                        ash::util::read_spv(&mut std::io::Cursor::new(bytes)).map_err(|e| {
                            Error::Bundle {
                                path: file.display().to_string(),
                                message: format!("glslang wrote no SPIR-V: {e}"),
                            }
                        })
                    })
            }
        }
    };
    let _ = std::fs::remove_file(&out);
    result
}

/// `spirv-opt --legalize-hlsl` on `spv`, in place.
fn legalize(spv: &Path, file: &Path) -> std::io::Result<()> {
    let o = Command::new("spirv-opt")
        .arg("--legalize-hlsl")
        .arg(spv)
        .arg("-o")
        .arg(spv)
        .output()
        .map_err(|e| {
            std::io::Error::other(format!("cannot run spirv-opt (Debian: spirv-tools): {e}"))
        })?;
    if o.status.success() {
        Ok(())
    } else {
        Err(std::io::Error::other(format!(
            "spirv-opt could not legalise {}: {}",
            file.display(),
            String::from_utf8_lossy(&o.stderr).trim()
        )))
    }
}

const OP_NAME: u32 = 5;
const OP_DECORATE: u32 = 71;
const DECORATION_BINDING: u32 = 33;
const DECORATION_DESCRIPTOR_SET: u32 = 34;

/// The string literal starting at `words[0]` (nul-terminated, little-endian bytes).
fn literal(words: &[u32]) -> String {
    let bytes: Vec<u8> = words
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .take_while(|&b| b != 0)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Sets the descriptor set and binding of every variable named `name` to `(set, binding)`;
/// the number of decorations rewritten.
pub fn rebind(words: &mut [u32], name: &str, (set, binding): (u32, u32)) -> usize {
    let all = instructions(words);
    let ids: Vec<u32> = all
        .iter()
        .filter(|&&(at, op, count)| op == OP_NAME && literal(&words[at + 2..at + count]) == name)
        .map(|&(at, _, _)| words[at + 1])
        .collect();
    let mut rewritten = 0;
    for (at, op, count) in all {
        if op == OP_DECORATE && count == 4 && ids.contains(&words[at + 1]) {
            match words[at + 2] {
                DECORATION_DESCRIPTOR_SET => words[at + 3] = set,
                DECORATION_BINDING => words[at + 3] = binding,
                _ => continue,
            }
            rewritten += 1;
        }
    }
    rewritten
}

const OP_TYPE_ARRAY: u32 = 28;
const OP_TYPE_POINTER: u32 = 32;
const OP_CONSTANT: u32 = 43;
const OP_VARIABLE: u32 = 59;

/// Every instruction: (offset, opcode, word count).
fn instructions(words: &[u32]) -> Vec<(usize, u32, usize)> {
    let mut out = Vec::new();
    let mut at = 5;
    while at < words.len() {
        let count = (words[at] >> 16) as usize;
        if count == 0 || at + count > words.len() {
            break;
        }
        out.push((at, words[at] & 0xffff, count));
        at += count;
    }
    out
}

/// Gives the array type of the variable named `name` the length `len`: a new `OpConstant`
/// of the old length's type, inserted before the `OpTypeArray`, which then takes it (other
/// users of the old constant keep it).
pub fn shorten_array(words: &mut Vec<u32>, name: &str, len: u32) -> Result<(), String> {
    let all = instructions(words);
    let find = |op: u32, pred: &dyn Fn(usize) -> bool| {
        all.iter()
            .find(|&&(at, o, _)| o == op && pred(at))
            .map(|&(at, _, _)| at)
    };
    let missing = |what: &str| format!("glslang's SPIR-V has no {what} for `{name}`");
    let ids: Vec<u32> = all
        .iter()
        .filter(|&&(at, op, count)| op == OP_NAME && literal(&words[at + 2..at + count]) == name)
        .map(|&(at, _, _)| words[at + 1])
        .collect();
    let var =
        find(OP_VARIABLE, &|at| ids.contains(&words[at + 2])).ok_or_else(|| missing("variable"))?;
    let pointer = words[var + 1];
    let ptr = find(OP_TYPE_POINTER, &|at| words[at + 1] == pointer)
        .ok_or_else(|| missing("pointer type"))?;
    let array_id = words[ptr + 3];
    let array = find(OP_TYPE_ARRAY, &|at| words[at + 1] == array_id)
        .ok_or_else(|| missing("array type"))?;
    let length = words[array + 3];
    let constant =
        find(OP_CONSTANT, &|at| words[at + 2] == length).ok_or_else(|| missing("array length"))?;
    let uint = words[constant + 1];
    let id = words[3];
    words[3] += 1;
    words[array + 3] = id;
    words.splice(array..array, [(4 << 16) | OP_CONSTANT, uint, id, len]);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::register;

    #[test]
    fn registers_parse_as_the_manifest_writes_them() {
        assert_eq!(register("t1"), Some(('t', 1, 0)));
        assert_eq!(register("b0, space2"), Some(('b', 0, 2)));
        assert_eq!(register("u13"), Some(('u', 13, 0)));
        assert_eq!(register("sampler heap"), None);
        assert_eq!(register("t0, spacex"), None);
    }
}
