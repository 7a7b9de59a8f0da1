//! One frame: the objects the frame's steps bind, created as the manifest describes them, the
//! caller's inputs uploaded, the initial contents written, every step dispatched (compute) or
//! drawn (fragment) with what its binds and targets name, and the `output` object read back.

use crate::{Api, Error, Host};
use assao_manifest::{
    Area, Bind, BindingKind, DepthPrecision, FormatRule, Init, ModuleEntry, NormalSource,
    ObjectEntry, ObjectKind, ObjectSize, StepEntry, StorageFormat, Work,
};
use glow::HasContext;
use std::collections::BTreeMap;

/// One frame's inputs (f32 depth permutations: OpenGL ES 3.1 has no `r16f` storage images).
pub struct FrameInput<'a> {
    /// A preset of the bundle, by name.
    pub preset: &'a str,
    /// Supplied normals, W×H RGBA8; `None`: reconstructed from depth.
    pub normals: Option<&'a [[u8; 4]]>,
    pub viewport: [u32; 2],
    /// Device depth, W×H, row-major, top row first.
    pub depth: &'a [f32],
    /// The uniform buffer's bytes, laid out as the manifest's `constants` say.
    pub constants: &'a [u8],
    /// The `blur_pass_count` setting: selects the frame schedule.
    pub blur_pass_count: u32,
}

/// (internal format, upload format, upload type, channels, bytes a channel) of a format.
fn gl_format(f: StorageFormat) -> (u32, u32, u32, usize) {
    match f {
        StorageFormat::R16Float => (glow::R16F, glow::RED, glow::FLOAT, 1),
        StorageFormat::R32Float => (glow::R32F, glow::RED, glow::FLOAT, 1),
        StorageFormat::Rgba8Unorm => (glow::RGBA8, glow::RGBA, glow::UNSIGNED_BYTE, 4),
        StorageFormat::Rgba16Float => (glow::RGBA16F, glow::RGBA, glow::FLOAT, 4),
    }
}

struct Texture {
    texture: glow::Texture,
    target: u32,
    size: [u32; 2],
    levels: u32,
    format: StorageFormat,
}

enum Object {
    Texture(Texture),
    Buffer(glow::Buffer, u32),
    Sampler(glow::Sampler),
}

/// The GL objects of one frame, deleted when it ends.
struct Objects<'g> {
    gl: &'g glow::Context,
    map: BTreeMap<String, Object>,
    framebuffer: Option<glow::Framebuffer>,
    vertex_array: Option<glow::VertexArray>,
}

impl Drop for Objects<'_> {
    fn drop(&mut self) {
        // SAFETY: objects of the current context, no longer used.
        unsafe {
            for o in self.map.values() {
                match *o {
                    Object::Texture(ref t) => self.gl.delete_texture(t.texture),
                    Object::Buffer(b, _) => self.gl.delete_buffer(b),
                    Object::Sampler(s) => self.gl.delete_sampler(s),
                }
            }
            if let Some(f) = self.framebuffer {
                self.gl.delete_framebuffer(f);
            }
            if let Some(v) = self.vertex_array {
                self.gl.delete_vertex_array(v);
            }
        }
    }
}

fn bytes_of<T: Copy>(v: &[T]) -> &[u8] {
    // SAFETY: plain-old-data slices (f32, [u8; 4]) viewed as bytes.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<u8>(), std::mem::size_of_val(v)) }
}

impl Host {
    /// Runs one frame of `input.preset` and returns the AO (the `output` object's R channel),
    /// W×H bytes, row-major.
    pub fn run_frame(&mut self, input: &FrameInput) -> Result<Vec<u8>, Error> {
        let normals = if input.normals.is_some() {
            NormalSource::Supplied
        } else {
            NormalSource::Reconstructed
        };
        let stage = self.api.stage();
        let (perm, frame) = self
            .manifest
            .frame(
                input.preset,
                normals,
                DepthPrecision::F32,
                stage,
                input.blur_pass_count,
            )
            .map_err(Error::Missing)?;
        let depth_format = perm.depth_format;
        let steps = frame.steps.clone();
        self.manifest
            .check_inputs(
                input.viewport,
                input.depth.len(),
                input.normals.map(<[_]>::len),
                input.constants.len(),
            )
            .map_err(Error::Missing)?;
        // Programs first: a module whose files this API cannot compile fails before any
        // object is made.
        let mut programs = Vec::new();
        for step in &steps {
            programs.push(self.program(&step.module)?);
        }
        if stage == assao_manifest::Stage::Fragment
            && !self
                .gl
                .supported_extensions()
                .contains("GL_EXT_color_buffer_float")
        {
            return Err(Error::Gl(format!(
                "{} lacks GL_EXT_color_buffer_float: float render targets (the depths) need it",
                self.api.name()
            )));
        }

        let mut names: Vec<&String> = steps
            .iter()
            .flat_map(|s| s.binds.iter().chain(&s.targets))
            .flat_map(|b| std::iter::once(&b.object).chain(&b.fallback))
            .collect();
        let output = "output".to_owned();
        names.push(&output);
        names.sort();
        names.dedup();
        let mut objects = Objects {
            gl: &self.gl,
            map: BTreeMap::new(),
            framebuffer: None,
            vertex_array: None,
        };
        for name in names {
            let entry = self
                .manifest
                .object(name)
                .ok_or_else(|| Error::Missing(format!("object `{name}`")))?;
            let object = self.create(entry, input.viewport, depth_format)?;
            objects.map.insert(name.clone(), object);
        }
        self.check("creating the objects")?;
        self.upload(&objects, "source_depth", bytes_of(input.depth));
        if let Some(n) = input.normals {
            self.upload(&objects, "normals", bytes_of(n));
        }
        if let Some(Object::Buffer(b, _)) = objects.map.get("constants") {
            // SAFETY: the buffer was created with this size.
            unsafe {
                self.gl.bind_buffer(glow::UNIFORM_BUFFER, Some(*b));
                self.gl
                    .buffer_sub_data_u8_slice(glow::UNIFORM_BUFFER, 0, input.constants);
            }
        }
        self.check("uploading the inputs")?;
        // SAFETY: objects of the current context.
        unsafe {
            objects.framebuffer = Some(self.gl.create_framebuffer().map_err(Error::Gl)?);
            objects.vertex_array = Some(self.gl.create_vertex_array().map_err(Error::Gl)?);
        }

        let field = |name: &str| self.manifest.constants.read_uvec2(input.constants, name);
        let level_size = |name: &str, level: u32| -> Option<[u32; 2]> {
            match objects.map.get(name)? {
                Object::Texture(t) => {
                    Some([(t.size[0] >> level).max(1), (t.size[1] >> level).max(1)])
                }
                _ => None,
            }
        };
        let depth_levels = match objects.map.get("depths") {
            Some(Object::Texture(t)) => t.levels,
            _ => 0,
        };
        for (step, program) in steps.iter().zip(programs) {
            if step.needs_levels.is_some_and(|n| depth_levels < n) {
                continue;
            }
            let module = self.manifest.module(&step.module).expect("linked above");
            self.run_step(&objects, module, step, program, &field, &level_size)?;
            self.check(&format!("step `{}`", step.module))?;
        }
        let ao = self.read_output(&objects, input.viewport)?;
        self.check("reading the output")?;
        Ok(ao)
    }

    fn create(
        &self,
        o: &ObjectEntry,
        viewport: [u32; 2],
        depth_format: StorageFormat,
    ) -> Result<Object, Error> {
        let gl = &self.gl;
        // SAFETY: objects of the current context, created from the manifest's sizes.
        unsafe {
            Ok(match o.kind {
                ObjectKind::Texture2D | ObjectKind::Texture2DArray => {
                    let size = o
                        .size
                        .texels(viewport)
                        .ok_or_else(|| Error::Missing(format!("texture size of `{}`", o.name)))?;
                    let levels = o.mips.count(size);
                    let format = match o.format {
                        FormatRule::Fixed(f) => f,
                        FormatRule::DepthPrecision => depth_format,
                        // The host's own choice for what the caller supplies.
                        FormatRule::Caller if o.name == "source_depth" => StorageFormat::R32Float,
                        FormatRule::Caller => StorageFormat::Rgba8Unorm,
                        FormatRule::None => {
                            return Err(Error::Missing(format!("format of `{}`", o.name)))
                        }
                    };
                    let (internal, upload, ty, channels) = gl_format(format);
                    let array = o.kind == ObjectKind::Texture2DArray;
                    let target = if array {
                        glow::TEXTURE_2D_ARRAY
                    } else {
                        glow::TEXTURE_2D
                    };
                    let texture = gl.create_texture().map_err(Error::Gl)?;
                    gl.bind_texture(target, Some(texture));
                    let (sw, sh) = (size[0] as i32, size[1] as i32);
                    if array {
                        gl.tex_storage_3d(target, levels as i32, internal, sw, sh, o.layers as i32);
                    } else {
                        gl.tex_storage_2d(target, levels as i32, internal, sw, sh);
                    }
                    for (p, v) in [
                        (glow::TEXTURE_MIN_FILTER, glow::NEAREST),
                        (glow::TEXTURE_MAG_FILTER, glow::NEAREST),
                        (glow::TEXTURE_WRAP_S, glow::CLAMP_TO_EDGE),
                        (glow::TEXTURE_WRAP_T, glow::CLAMP_TO_EDGE),
                    ] {
                        gl.tex_parameter_i32(target, p, v as i32);
                    }
                    if o.init == Init::Ones {
                        gl.pixel_store_i32(glow::UNPACK_ALIGNMENT, 1);
                        for level in 0..levels {
                            let (lw, lh) = ((sw >> level).max(1), (sh >> level).max(1));
                            let n = (lw * lh) as usize * channels;
                            let ones: Vec<u8> = if ty == glow::FLOAT {
                                bytes_of(&vec![1.0f32; n]).to_vec()
                            } else {
                                vec![255; n]
                            };
                            for layer in 0..o.layers as i32 {
                                let data = glow::PixelUnpackData::Slice(Some(&ones));
                                if array {
                                    gl.tex_sub_image_3d(
                                        target,
                                        level as i32,
                                        0,
                                        0,
                                        layer,
                                        lw,
                                        lh,
                                        1,
                                        upload,
                                        ty,
                                        data,
                                    );
                                } else {
                                    gl.tex_sub_image_2d(
                                        target,
                                        level as i32,
                                        0,
                                        0,
                                        lw,
                                        lh,
                                        upload,
                                        ty,
                                        data,
                                    );
                                }
                            }
                        }
                    }
                    Object::Texture(Texture {
                        texture,
                        target,
                        size,
                        levels,
                        format,
                    })
                }
                ObjectKind::UniformBuffer | ObjectKind::StorageBuffer => {
                    let target = if o.kind == ObjectKind::UniformBuffer {
                        glow::UNIFORM_BUFFER
                    } else {
                        glow::SHADER_STORAGE_BUFFER
                    };
                    let mut bytes = match o.size {
                        ObjectSize::ConstantsLayout => {
                            vec![0u8; self.manifest.constants.size as usize]
                        }
                        ObjectSize::Bytes(n) => vec![0; n as usize],
                        ObjectSize::Blocks { count, size } => {
                            vec![0; (count * self.block_stride(size)) as usize]
                        }
                        _ => return Err(Error::Missing(format!("buffer size of `{}`", o.name))),
                    };
                    if let (Init::BlockIndex, ObjectSize::Blocks { count, size }) = (o.init, o.size)
                    {
                        let stride = self.block_stride(size) as usize;
                        for b in 0..count as usize {
                            bytes[b * stride..b * stride + 4]
                                .copy_from_slice(&(b as i32).to_le_bytes());
                        }
                    }
                    let buffer = gl.create_buffer().map_err(Error::Gl)?;
                    gl.bind_buffer(target, Some(buffer));
                    gl.buffer_data_u8_slice(target, &bytes, glow::DYNAMIC_DRAW);
                    Object::Buffer(buffer, bytes.len() as u32)
                }
                ObjectKind::LinearClampSampler => {
                    let s = gl.create_sampler().map_err(Error::Gl)?;
                    for (p, v) in [
                        (glow::TEXTURE_MIN_FILTER, glow::LINEAR_MIPMAP_NEAREST),
                        (glow::TEXTURE_MAG_FILTER, glow::LINEAR),
                        (glow::TEXTURE_WRAP_S, glow::CLAMP_TO_EDGE),
                        (glow::TEXTURE_WRAP_T, glow::CLAMP_TO_EDGE),
                        (glow::TEXTURE_WRAP_R, glow::CLAMP_TO_EDGE),
                    ] {
                        gl.sampler_parameter_i32(s, p, v as i32);
                    }
                    Object::Sampler(s)
                }
            })
        }
    }

    /// A uniform block's stride: its size rounded up to the uniform offset alignment.
    fn block_stride(&self, size: u32) -> u32 {
        // SAFETY: a plain query on the current context.
        let align = unsafe {
            self.gl
                .get_parameter_i32(glow::UNIFORM_BUFFER_OFFSET_ALIGNMENT)
        };
        size.next_multiple_of(align.max(1) as u32)
    }

    fn upload(&self, objects: &Objects, name: &str, bytes: &[u8]) {
        if let Some(Object::Texture(t)) = objects.map.get(name) {
            let (_, format, ty, _) = gl_format(t.format);
            // SAFETY: the bytes cover level 0 (checked against the viewport by the caller).
            unsafe {
                self.gl.bind_texture(t.target, Some(t.texture));
                self.gl.pixel_store_i32(glow::UNPACK_ALIGNMENT, 1);
                self.gl.tex_sub_image_2d(
                    t.target,
                    0,
                    0,
                    0,
                    t.size[0] as i32,
                    t.size[1] as i32,
                    format,
                    ty,
                    glow::PixelUnpackData::Slice(Some(bytes)),
                );
            }
        }
    }

    /// The texture a bind names, with its level range as the bind says (the fallback's level
    /// 0 when the object lacks the level).
    fn texture<'o>(
        &self,
        objects: &'o Objects,
        b: &Bind,
    ) -> Result<(&'o Texture, Option<u32>), Error> {
        let texture = |name: &str| match objects.map.get(name) {
            Some(Object::Texture(t)) => Ok(t),
            _ => Err(Error::Missing(format!("texture `{name}`"))),
        };
        let t = texture(&b.object)?;
        match (b.level, &b.fallback) {
            (Some(l), Some(fallback)) if l >= t.levels => Ok((texture(fallback)?, Some(0))),
            (Some(l), _) if l >= t.levels => Err(Error::Missing(format!(
                "level {l} of `{}` ({} levels)",
                b.object, t.levels
            ))),
            (level, _) => Ok((t, level)),
        }
    }

    /// Binds a sampled texture on `unit` with the bind's level range.
    unsafe fn bind_sampled(&self, unit: u32, t: &Texture, level: Option<u32>) {
        let gl = &self.gl;
        let (base, max) = level.map_or((0, t.levels - 1), |l| (l, l));
        gl.active_texture(glow::TEXTURE0 + unit);
        gl.bind_texture(t.target, Some(t.texture));
        gl.tex_parameter_i32(t.target, glow::TEXTURE_BASE_LEVEL, base as i32);
        gl.tex_parameter_i32(t.target, glow::TEXTURE_MAX_LEVEL, max as i32);
    }

    fn run_step(
        &self,
        objects: &Objects,
        module: &ModuleEntry,
        step: &StepEntry,
        program: glow::Program,
        field: &impl Fn(&str) -> Option<[u32; 2]>,
        level_size: &impl Fn(&str, u32) -> Option<[u32; 2]>,
    ) -> Result<(), Error> {
        let gl = &self.gl;
        let binding = |at: u32| {
            module
                .bindings
                .iter()
                .find(|x| x.binding == at)
                .ok_or_else(|| Error::Missing(format!("binding {at} in `{}`", module.slug)))
        };
        // The GLSL names naga gave the bindings, by binding index.
        let gl_names: BTreeMap<u32, (&str, Option<u32>)> = self
            .api
            .targets()
            .iter()
            .filter_map(|&t| module.target(t))
            .flat_map(|t| &t.entry_points)
            .flat_map(|e| &e.gl_names)
            .map(|n| (n.binding, (n.name.as_str(), n.sampler)))
            .collect();
        let buffer = |b: &Bind| match objects.map.get(&b.object) {
            Some(&Object::Buffer(buf, size)) => Ok((buf, size)),
            _ => Err(Error::Missing(format!("buffer `{}`", b.object))),
        };
        let sampler = objects.map.values().find_map(|o| match o {
            Object::Sampler(s) => Some(*s),
            _ => None,
        });
        // SAFETY: every object bound exists in the current context; sizes and levels come
        // from the objects themselves.
        unsafe {
            gl.use_program(Some(program));
            match (self.api, &step.work) {
                (
                    Api::Gl45 | Api::Gles31,
                    Work::Dispatch {
                        extent,
                        per_group,
                        z,
                    },
                ) => {
                    for b in &step.binds {
                        let x = binding(b.at)?;
                        let unit = x.glsl_binding.map(u32::from);
                        match (x.kind, unit) {
                            (BindingKind::Sampler, _) => {}
                            (BindingKind::Uniform { .. }, Some(unit)) => {
                                gl.bind_buffer_base(glow::UNIFORM_BUFFER, unit, Some(buffer(b)?.0))
                            }
                            (BindingKind::LoadCounter { .. }, Some(unit)) => gl.bind_buffer_base(
                                glow::SHADER_STORAGE_BUFFER,
                                unit,
                                Some(buffer(b)?.0),
                            ),
                            (BindingKind::Texture { .. }, Some(unit)) => {
                                let (t, level) = self.texture(objects, b)?;
                                self.bind_sampled(unit, t, level);
                                let filtered = gl_names.get(&b.at).is_some_and(|n| n.1.is_some());
                                gl.bind_sampler(unit, if filtered { sampler } else { None });
                            }
                            (BindingKind::StorageTexture { .. }, Some(unit)) => {
                                let (t, level) = self.texture(objects, b)?;
                                let layered = t.target == glow::TEXTURE_2D_ARRAY;
                                gl.bind_image_texture(
                                    unit,
                                    Some(t.texture),
                                    level.unwrap_or(0) as i32,
                                    layered,
                                    0,
                                    glow::WRITE_ONLY,
                                    gl_format(t.format).0,
                                );
                            }
                            (_, None) => {
                                return Err(Error::Missing(format!(
                                    "GLSL binding of `{}` in `{}`",
                                    x.name, module.slug
                                )))
                            }
                        }
                    }
                    let r = area(extent, field, level_size)?;
                    let groups = [
                        (r[2] - r[0]).div_ceil(per_group[0]),
                        (r[3] - r[1]).div_ceil(per_group[1]),
                        *z,
                    ];
                    if groups.iter().all(|&g| g > 0) {
                        gl.dispatch_compute(groups[0], groups[1], groups[2]);
                    }
                    gl.memory_barrier(glow::ALL_BARRIER_BITS);
                }
                (Api::Gles30, Work::Draw { size, scissor }) => {
                    let mut unit = 0;
                    for b in &step.binds {
                        let x = binding(b.at)?;
                        let name = gl_names.get(&b.at).map(|n| n.0).ok_or_else(|| {
                            Error::Missing(format!(
                                "GLSL name of `{}` in `{}`",
                                x.name, module.slug
                            ))
                        })?;
                        match x.kind {
                            BindingKind::Uniform { size } => {
                                let (buf, total) = buffer(b)?;
                                let index =
                                    gl.get_uniform_block_index(program, name).ok_or_else(|| {
                                        Error::Missing(format!(
                                            "uniform block `{name}` in `{}`",
                                            module.slug
                                        ))
                                    })?;
                                gl.uniform_block_binding(program, index, b.at);
                                let (offset, len) = match b.block {
                                    Some(block) => (block * self.block_stride(size), size),
                                    None => (0, total),
                                };
                                gl.bind_buffer_range(
                                    glow::UNIFORM_BUFFER,
                                    b.at,
                                    Some(buf),
                                    offset as i32,
                                    len as i32,
                                );
                            }
                            BindingKind::Texture { .. } => {
                                let (t, level) = self.texture(objects, b)?;
                                let location = gl.get_uniform_location(program, name);
                                gl.uniform_1_i32(location.as_ref(), unit as i32);
                                self.bind_sampled(unit, t, level);
                                gl.bind_sampler(unit, None);
                                unit += 1;
                            }
                            other => {
                                return Err(Error::Gl(format!(
                                    "`{}` binds {other:?}, which OpenGL ES 3.0 has no slot for",
                                    module.slug
                                )))
                            }
                        }
                    }
                    gl.bind_framebuffer(glow::FRAMEBUFFER, objects.framebuffer);
                    let mut buffers = Vec::new();
                    for b in &step.targets {
                        let (t, level) = self.texture(objects, b)?;
                        let attachment = glow::COLOR_ATTACHMENT0 + b.at;
                        let level = level.unwrap_or(0) as i32;
                        if t.target == glow::TEXTURE_2D_ARRAY {
                            gl.framebuffer_texture_layer(
                                glow::FRAMEBUFFER,
                                attachment,
                                Some(t.texture),
                                level,
                                b.layer.unwrap_or(0) as i32,
                            );
                        } else {
                            gl.framebuffer_texture_2d(
                                glow::FRAMEBUFFER,
                                attachment,
                                glow::TEXTURE_2D,
                                Some(t.texture),
                                level,
                            );
                        }
                        buffers.push(attachment);
                    }
                    // Attachments of an earlier draw that this one does not write.
                    for at in buffers.len() as u32..8 {
                        gl.framebuffer_texture_2d(
                            glow::FRAMEBUFFER,
                            glow::COLOR_ATTACHMENT0 + at,
                            glow::TEXTURE_2D,
                            None,
                            0,
                        );
                    }
                    gl.draw_buffers(&buffers);
                    let status = gl.check_framebuffer_status(glow::FRAMEBUFFER);
                    if status != glow::FRAMEBUFFER_COMPLETE {
                        return Err(Error::Gl(format!(
                            "the render targets of `{}` are incomplete (0x{status:04x})",
                            module.slug
                        )));
                    }
                    let r = area(size, field, level_size)?;
                    gl.viewport(0, 0, (r[2] - r[0]) as i32, (r[3] - r[1]) as i32);
                    match scissor {
                        Some(s) => {
                            let s = area(s, field, level_size)?;
                            gl.enable(glow::SCISSOR_TEST);
                            gl.scissor(
                                s[0] as i32,
                                s[1] as i32,
                                (s[2] - s[0]) as i32,
                                (s[3] - s[1]) as i32,
                            );
                        }
                        None => gl.disable(glow::SCISSOR_TEST),
                    }
                    gl.bind_vertex_array(objects.vertex_array);
                    gl.draw_arrays(glow::TRIANGLES, 0, 3);
                    gl.disable(glow::SCISSOR_TEST);
                    gl.bind_framebuffer(glow::FRAMEBUFFER, None);
                }
                (api, work) => {
                    return Err(Error::Missing(format!(
                        "a step {} can run in `{}`: {work:?}",
                        api.name(),
                        module.slug
                    )))
                }
            }
        }
        Ok(())
    }

    fn read_output(&self, objects: &Objects, viewport: [u32; 2]) -> Result<Vec<u8>, Error> {
        let Some(Object::Texture(t)) = objects.map.get("output") else {
            return Err(Error::Missing("object `output`".into()));
        };
        let [w, h] = viewport;
        let mut rgba = vec![0u8; (w * h * 4) as usize];
        let gl = &self.gl;
        // SAFETY: the framebuffer holds the output's level 0, `rgba` its size.
        unsafe {
            gl.bind_framebuffer(glow::FRAMEBUFFER, objects.framebuffer);
            gl.framebuffer_texture_2d(
                glow::FRAMEBUFFER,
                glow::COLOR_ATTACHMENT0,
                glow::TEXTURE_2D,
                Some(t.texture),
                0,
            );
            for at in 1..8 {
                gl.framebuffer_texture_2d(
                    glow::FRAMEBUFFER,
                    glow::COLOR_ATTACHMENT0 + at,
                    glow::TEXTURE_2D,
                    None,
                    0,
                );
            }
            gl.read_buffer(glow::COLOR_ATTACHMENT0);
            gl.pixel_store_i32(glow::PACK_ALIGNMENT, 1);
            gl.read_pixels(
                0,
                0,
                w as i32,
                h as i32,
                glow::RGBA,
                glow::UNSIGNED_BYTE,
                glow::PixelPackData::Slice(Some(&mut rgba)),
            );
            gl.bind_framebuffer(glow::FRAMEBUFFER, None);
        }
        Ok(rgba.chunks_exact(4).map(|p| p[0]).collect())
    }
}

fn area(
    a: &Area,
    field: &impl Fn(&str) -> Option<[u32; 2]>,
    level_size: &impl Fn(&str, u32) -> Option<[u32; 2]>,
) -> Result<[u32; 4], Error> {
    a.rect(field, level_size)
        .filter(|r| r[0] <= r[2] && r[1] <= r[3])
        .ok_or_else(|| Error::Missing(format!("the area {a:?} in the constants or objects")))
}
