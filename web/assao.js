// Runs an ASSAO bundle in the browser from the bundle directory alone: the compute path
// through WebGPU (the bundle's `.wgsl` modules) and the fragment path through WebGL2 (its
// `.es300.vert` / `.es300.frag` pairs), on one frame written by `assao inputs`, and compares
// each result with the CPU oracle's AO of the same stage.
//
// Everything the effect needs is read from `manifest.json`: the objects (size, layers, MIP
// levels, format, initial contents), every binding's kind, the frame's steps, what each step
// binds and how large its dispatch or draw is. The uniform buffer's bytes come from the
// inputs directory; this file ports no formula of the effect.
//
// URL parameters: bundle=<bundle dir URL>, inputs=<inputs dir URL>, preset=<name>[,<name>...]
// (default high), normals=supplied|reconstructed[,...] (default supplied),
// path=webgpu|webgl2|both (default both). A list runs every preset x normals pair in turn.
//
// When done, `<pre id="results">` holds JSON: {"done": true, "preset", "normals", "webgpu",
// "webgl2"} for the first run and, with several runs, "runs": [{preset, normals, webgpu,
// webgl2}, ...]. Each path is {"adapter"|"renderer": ..., "ao": base64 of W x H bytes,
// "within1", "max_diff"} or {"error": "..."}: whatever the browser's shader compilers or
// validation reject is reported there with the module's slug.

const GPU_FORMATS = {
  R32Float: 'r32float',
  R16Float: 'r16float',
  Rgba8Unorm: 'rgba8unorm',
  Rgba16Float: 'rgba16float',
};

// Bytes of one texel whose every channel is 1.0, per format.
const ONE_TEXEL = {
  R32Float: [0x00, 0x00, 0x80, 0x3f],
  R16Float: [0x00, 0x3c],
  Rgba8Unorm: [255, 255, 255, 255],
  Rgba16Float: [0x00, 0x3c, 0x00, 0x3c, 0x00, 0x3c, 0x00, 0x3c],
};

// ---------------------------------------------------------------------------------------
// The manifest's vocabulary.

/** A serde enum value as [variant, data]: unit variants are strings, others `{V: data}`. */
function variant(v) {
  if (typeof v === 'string') return [v, null];
  const [k] = Object.keys(v);
  return [k, v[k]];
}

function half([w, h]) {
  return [Math.ceil(w / 2), Math.ceil(h / 2)];
}

/** An object's texture size in texels for `viewport`, or null for buffers and samplers. */
function texelSize(size, viewport) {
  const [k, d] = variant(size);
  switch (k) {
    case 'Viewport':
    case 'AtLeastViewport':
      return viewport;
    case 'Half':
      return half(viewport);
    case 'Quarter':
      return half(half(viewport));
    case 'Texels':
      return d;
    default:
      return null;
  }
}

/** `Mips::count`: Levels(n) is n; UpTo(n) is min(n, floor(log2(max(w, h))) + 1). */
function mipCount(mips, [w, h]) {
  const [k, n] = variant(mips);
  if (k === 'Levels') return n;
  return Math.min(n, 32 - Math.clz32(Math.max(w, h, 1)));
}

function levelSize([w, h], level) {
  return [Math.max(1, w >> level), Math.max(1, h >> level)];
}

/** The storage format of a texture object in this permutation (the host's choice for the
 *  caller's inputs: depth as R32Float, normals as Rgba8Unorm). */
function objectFormat(object, perm) {
  const [k, d] = variant(object.format);
  if (k === 'Fixed') return d;
  if (k === 'DepthPrecision') return perm.depth_format;
  if (k === 'Caller') return object.name === 'source_depth' ? 'R32Float' : 'Rgba8Unorm';
  throw new Error(`object \`${object.name}\` has no texture format`);
}

function need(value, what) {
  if (value === undefined || value === null) throw new Error(`the manifest has no ${what}`);
  return value;
}

/** The preset's F32-depth permutation for `normals`, and the frame its blur setting runs in
 *  `stage` ("Compute" or "Fragment"). */
function framePlan(manifest, presetName, normals, stage) {
  const preset = need(manifest.presets.find((p) => p.name === presetName), `preset \`${presetName}\``);
  const source = normals === 'reconstructed' ? 'Reconstructed' : 'Supplied';
  const perm = need(
    preset.permutations.find((p) => p.normals === source && p.depth === 'F32'),
    `F32 permutation of \`${presetName}\` with ${normals} normals`,
  );
  const plan = need(perm.stages.find((s) => s.stage === stage), `${stage} stage in \`${perm.slug}\``);
  const blurs = preset.settings.blur_pass_count;
  const frame = need(
    plan.frames.find((f) => f.blur_passes.includes(blurs)),
    `${stage} frame of \`${perm.slug}\` for ${blurs} blur passes`,
  );
  return { preset, perm, frame };
}

function moduleOf(manifest, slug) {
  return need(manifest.modules.find((m) => m.slug === slug), `module \`${slug}\``);
}

function bindingOf(module, at) {
  return need(module.bindings.find((b) => b.binding === at), `binding ${at} in \`${module.slug}\``);
}

/** A module's file of `target`, or an error saying why the bundle has none. */
function targetFile(module, target) {
  const t = need(module.targets.find((x) => x.target === target), `${target} target in \`${module.slug}\``);
  if (!t.file) throw new Error(`\`${module.slug}\` has no ${target} file: ${t.skipped ?? 'skipped'}`);
  return t;
}

/** Reads the `vec2<u32>` field `name` of the uniform buffer's bytes. */
function constantsField(manifest, constants, name) {
  const f = need(manifest.constants.fields.find((x) => x.name === name), `constants field \`${name}\``);
  if (f.wgsl_type !== 'vec2<u32>') throw new Error(`constants field \`${name}\` is ${f.wgsl_type}, not vec2<u32>`);
  const view = new DataView(constants.buffer, constants.byteOffset, constants.byteLength);
  return [view.getUint32(f.offset, true), view.getUint32(f.offset + 4, true)];
}

/** An Area as [min x, min y, max x, max y]; `levelOf(object, k)` gives a MIP level's size. */
function areaRect(manifest, constants, area, levelOf) {
  const [k, d] = variant(area);
  if (k === 'Size') return [0, 0, ...constantsField(manifest, constants, d)];
  if (k === 'Rect') return [...constantsField(manifest, constants, d[0]), ...constantsField(manifest, constants, d[1])];
  if (k === 'Level') return [0, 0, ...levelOf(d[0], d[1])];
  throw new Error(`unknown area ${JSON.stringify(area)}`);
}

/** Every object a frame's steps bind or render to (fallbacks included), and `output`. */
function objectsOfFrame(frame) {
  const names = new Set(['output']);
  for (const step of frame.steps) {
    for (const b of [...step.binds, ...(step.targets ?? [])]) {
      names.add(b.object);
      if (b.fallback) names.add(b.fallback);
    }
  }
  return names;
}

// ---------------------------------------------------------------------------------------
// Loading.

async function fetchOk(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`${url}: HTTP ${r.status}`);
  return r;
}

const fetchJson = async (url) => (await fetchOk(url)).json();
const fetchText = async (url) => (await fetchOk(url)).text();
const fetchBytes = async (url) => new Uint8Array(await (await fetchOk(url)).arrayBuffer());

function dirUrl(param) {
  return new URL(param.endsWith('/') ? param : `${param}/`, location.href);
}

/** The shader sources of a bundle, fetched once each. */
class Sources {
  constructor(base) {
    this.base = base;
    this.cache = new Map();
  }
  text(file) {
    if (!this.cache.has(file)) this.cache.set(file, fetchText(new URL(file, this.base)));
    return this.cache.get(file);
  }
}

// ---------------------------------------------------------------------------------------
// WebGPU: the compute path.

class WebGpuHost {
  static async open() {
    if (!navigator.gpu) throw new Error('navigator.gpu is missing: this browser has no WebGPU here');
    const adapter = await navigator.gpu.requestAdapter();
    if (!adapter) throw new Error('navigator.gpu.requestAdapter() returned null: no WebGPU adapter');
    const info = adapter.info ?? {};
    const name = [info.vendor, info.architecture, info.device, info.description].filter(Boolean).join(' / ');
    const device = await adapter.requestDevice();
    const host = new WebGpuHost(device, name || 'unknown adapter');
    device.addEventListener('uncapturederror', (e) => host.uncaptured.push(e.error.message));
    device.lost.then((l) => host.uncaptured.push(`device lost (${l.reason}): ${l.message}`));
    return host;
  }

  constructor(device, adapter) {
    this.device = device;
    this.adapter = adapter;
    this.pipelines = new Map();
    this.uncaptured = [];
    this.sampler = device.createSampler({
      magFilter: 'linear',
      minFilter: 'linear',
      mipmapFilter: 'nearest',
      addressModeU: 'clamp-to-edge',
      addressModeV: 'clamp-to-edge',
      addressModeW: 'clamp-to-edge',
    });
  }

  /** Runs `f` inside validation, out-of-memory and internal error scopes; any error they
   *  caught is thrown, prefixed with `what`. */
  async scoped(what, f) {
    const d = this.device;
    d.pushErrorScope('validation');
    d.pushErrorScope('out-of-memory');
    d.pushErrorScope('internal');
    let value;
    let thrown;
    try {
      value = await f();
    } catch (e) {
      thrown = e;
    }
    const errors = (await Promise.all([d.popErrorScope(), d.popErrorScope(), d.popErrorScope()])).filter(Boolean);
    if (thrown) throw thrown;
    if (errors.length) throw new Error(`${what}: ${errors.map((e) => e.message).join('\n')}`);
    return value;
  }

  layoutEntry(b) {
    const [k, d] = variant(b.kind);
    const entry = { binding: b.binding, visibility: GPUShaderStage.COMPUTE };
    const dim = (x) => (x === 'D2' ? '2d' : '2d-array');
    switch (k) {
      case 'Uniform':
        return { ...entry, buffer: { type: 'uniform', minBindingSize: d.size } };
      case 'Texture':
        return {
          ...entry,
          texture: { sampleType: d.filterable ? 'float' : 'unfilterable-float', viewDimension: dim(d.dim) },
        };
      case 'StorageTexture':
        return {
          ...entry,
          storageTexture: { access: 'write-only', format: GPU_FORMATS[d.format], viewDimension: dim(d.dim) },
        };
      case 'Sampler':
        return { ...entry, sampler: { type: 'filtering' } };
      case 'LoadCounter':
        return { ...entry, buffer: { type: d.read_write ? 'storage' : 'read-only-storage' } };
      default:
        throw new Error(`binding kind ${k} in \`${b.name}\``);
    }
  }

  /** The compute pipeline of a module: its WGSL file and a bind group layout built from the
   *  manifest's bindings. Tint's messages and validation errors are thrown with the slug. */
  async pipeline(manifest, sources, slug) {
    if (this.pipelines.has(slug)) return this.pipelines.get(slug);
    const module = moduleOf(manifest, slug);
    const target = targetFile(module, 'Wgsl');
    const entry = need(target.entry_points.find((e) => e.stage === 'Compute'), `compute entry point of \`${slug}\``);
    const code = await sources.text(target.file);
    const made = await this.scoped(`\`${slug}\` (${target.file})`, async () => {
      const shader = this.device.createShaderModule({ label: slug, code });
      const info = await shader.getCompilationInfo();
      const where = (m) => `${target.file}:${m.lineNum}:${m.linePos}: ${m.message}`;
      const errors = info.messages.filter((m) => m.type === 'error');
      if (errors.length) throw new Error(`Tint rejected \`${slug}\`:\n${errors.map(where).join('\n')}`);
      const warnings = info.messages.filter((m) => m.type === 'warning').map(where);
      const layout = this.device.createBindGroupLayout({
        label: slug,
        entries: module.bindings.map((b) => this.layoutEntry(b)),
      });
      let pipeline;
      try {
        pipeline = await this.device.createComputePipelineAsync({
          label: slug,
          layout: this.device.createPipelineLayout({ bindGroupLayouts: [layout] }),
          compute: { module: shader, entryPoint: entry.name },
        });
      } catch (e) {
        throw new Error(`compute pipeline of \`${slug}\` rejected: ${e.message}`);
      }
      return { module, layout, pipeline, warnings };
    });
    this.pipelines.set(slug, made);
    return made;
  }

  /** One frame of the compute path: the `output` object's R channel (W x H bytes) and the
   *  compiler's warnings for the frame's modules. */
  async run(manifest, sources, inputs, presetName, normals) {
    const { perm, frame } = framePlan(manifest, presetName, normals, 'Compute');
    const device = this.device;
    const viewport = [inputs.width, inputs.height];
    const [W, H] = viewport;
    const constants = inputs.constants;
    if (constants.byteLength !== manifest.constants.size) {
      throw new Error(`the uniform buffer has ${constants.byteLength} bytes, the manifest says ${manifest.constants.size}`);
    }
    for (const step of frame.steps) await this.pipeline(manifest, sources, step.module);

    // Which objects are bound as storage textures (their usage needs STORAGE_BINDING).
    const storage = new Set();
    for (const step of frame.steps) {
      const module = moduleOf(manifest, step.module);
      for (const b of step.binds) {
        if (variant(bindingOf(module, b.at).kind)[0] === 'StorageTexture') {
          storage.add(b.object);
          if (b.fallback) storage.add(b.fallback);
        }
      }
    }

    const created = [];
    return this.scoped(`the compute frame of \`${perm.slug}\``, async () => {
      try {
        const objects = new Map();
        for (const name of objectsOfFrame(frame)) {
          const o = need(manifest.objects.find((x) => x.name === name), `object \`${name}\``);
          objects.set(name, this.create(manifest, o, perm, viewport, storage.has(name), created));
        }
        this.upload(objects, inputs, constants);
        const levelOf = (name, k) => levelSize(need(objects.get(name), `object \`${name}\``).size, k);
        const depthLevels = objects.get('depths')?.levels ?? 0;

        const encoder = device.createCommandEncoder({ label: perm.slug });
        for (const step of frame.steps) {
          if (step.needs_levels != null && depthLevels < step.needs_levels) continue;
          const { module, layout, pipeline } = this.pipelines.get(step.module);
          const [k, work] = variant(step.work);
          if (k !== 'Dispatch') throw new Error(`compute step \`${step.module}\` is not a dispatch`);
          const r = areaRect(manifest, constants, work.extent, levelOf);
          const groups = [
            Math.ceil((r[2] - r[0]) / work.per_group[0]),
            Math.ceil((r[3] - r[1]) / work.per_group[1]),
            work.z,
          ];
          const entries = step.binds.map((b) => ({
            binding: b.at,
            resource: this.resource(objects, b, bindingOf(module, b.at)),
          }));
          const group = await this.scoped(`bind group of \`${step.module}\``, () =>
            device.createBindGroup({ label: step.module, layout, entries }),
          );
          const pass = encoder.beginComputePass({ label: step.module });
          pass.setPipeline(pipeline);
          pass.setBindGroup(0, group);
          if (groups.every((g) => g > 0)) pass.dispatchWorkgroups(...groups);
          pass.end();
        }
        const out = need(objects.get('output'), 'object `output`');
        const bytesPerRow = Math.ceil((W * 4) / 256) * 256;
        const readback = device.createBuffer({ size: bytesPerRow * H, usage: GPUBufferUsage.COPY_DST | GPUBufferUsage.MAP_READ });
        created.push(readback);
        encoder.copyTextureToBuffer({ texture: out.texture }, { buffer: readback, bytesPerRow, rowsPerImage: H }, [W, H, 1]);
        device.queue.submit([encoder.finish()]);
        await readback.mapAsync(GPUMapMode.READ);
        const rows = new Uint8Array(readback.getMappedRange());
        const ao = new Uint8Array(W * H);
        for (let y = 0; y < H; y++) for (let x = 0; x < W; x++) ao[y * W + x] = rows[y * bytesPerRow + x * 4];
        readback.unmap();
        if (this.uncaptured.length) throw new Error(this.uncaptured.splice(0).join('\n'));
        const slugs = new Set(frame.steps.map((s) => s.module));
        return { ao, warnings: [...slugs].flatMap((s) => this.pipelines.get(s).warnings) };
      } finally {
        for (const c of created) c.destroy();
      }
    });
  }

  /** An object as the manifest describes it. */
  create(manifest, o, perm, viewport, storage, created) {
    const device = this.device;
    const [kind] = variant(o.kind);
    if (kind === 'Texture2D' || kind === 'Texture2DArray') {
      const size = need(texelSize(o.size, viewport), `texture size of \`${o.name}\``);
      const levels = mipCount(o.mips, size);
      const format = objectFormat(o, perm);
      let usage = GPUTextureUsage.TEXTURE_BINDING | GPUTextureUsage.COPY_DST | GPUTextureUsage.COPY_SRC;
      if (storage) usage |= GPUTextureUsage.STORAGE_BINDING;
      const texture = device.createTexture({
        label: o.name,
        size: [size[0], size[1], o.layers],
        mipLevelCount: levels,
        format: need(GPU_FORMATS[format], `WebGPU format for ${format}`),
        usage,
      });
      created.push(texture);
      return { object: o, texture, size, levels, layers: o.layers, format };
    }
    if (kind === 'UniformBuffer' || kind === 'StorageBuffer') {
      const [sk, sd] = variant(o.size);
      let bytes;
      let stride = 0;
      if (sk === 'ConstantsLayout') bytes = manifest.constants.size;
      else if (sk === 'Bytes') bytes = sd;
      else if (sk === 'Blocks') {
        const align = device.limits.minUniformBufferOffsetAlignment;
        stride = Math.ceil(Math.max(sd.size, 16) / align) * align;
        bytes = sd.count * stride;
      } else throw new Error(`buffer size of \`${o.name}\``);
      const usage =
        (kind === 'UniformBuffer' ? GPUBufferUsage.UNIFORM : GPUBufferUsage.STORAGE) | GPUBufferUsage.COPY_DST;
      const buffer = device.createBuffer({ label: o.name, size: Math.ceil(bytes / 4) * 4, usage });
      created.push(buffer);
      return { object: o, buffer, stride, blocks: sk === 'Blocks' ? sd : null };
    }
    if (kind === 'LinearClampSampler') return { object: o, sampler: this.sampler };
    throw new Error(`object kind ${kind} of \`${o.name}\``);
  }

  /** The caller's inputs, the uniform buffer, draw parameters and initial contents. */
  upload(objects, inputs, constants) {
    const q = this.device.queue;
    const [W, H] = [inputs.width, inputs.height];
    for (const [name, o] of objects) {
      if (name === 'source_depth') {
        q.writeTexture({ texture: o.texture }, inputs.depth, { bytesPerRow: W * 4, rowsPerImage: H }, [W, H, 1]);
      } else if (name === 'normals') {
        q.writeTexture({ texture: o.texture }, inputs.normals, { bytesPerRow: W * 4, rowsPerImage: H }, [W, H, 1]);
      } else if (name === 'constants') {
        q.writeBuffer(o.buffer, 0, constants);
      } else if (o.blocks) {
        const data = new Int32Array((o.blocks.count * o.stride) / 4);
        for (let s = 0; s < o.blocks.count; s++) data[(s * o.stride) / 4] = s;
        q.writeBuffer(o.buffer, 0, data);
      }
      const init = o.object.init;
      if (init === 'Zero' && o.buffer) q.writeBuffer(o.buffer, 0, new Uint8Array(o.buffer.size));
      if ((init === 'Ones' || init === 'Zero') && o.texture) {
        const texel = init === 'Ones' ? ONE_TEXEL[o.format] : new Array(ONE_TEXEL[o.format].length).fill(0);
        for (let level = 0; level < o.levels; level++) {
          const [w, h] = levelSize(o.size, level);
          const data = new Uint8Array(w * h * o.layers * texel.length);
          for (let i = 0; i < data.length; i++) data[i] = texel[i % texel.length];
          q.writeTexture(
            { texture: o.texture, mipLevel: level },
            data,
            { bytesPerRow: w * texel.length, rowsPerImage: h },
            [w, h, o.layers],
          );
        }
      }
    }
  }

  /** The resource a bind names: a view of one level (or all) and one layer (or all) of a
   *  texture, a buffer (one block of a blocks buffer), or the sampler. */
  resource(objects, b, binding) {
    let o = need(objects.get(b.object), `object \`${b.object}\``);
    const [k, d] = variant(binding.kind);
    if (k === 'Sampler') return o.sampler;
    if (k === 'Uniform' || k === 'LoadCounter') {
      if (b.block != null) return { buffer: o.buffer, offset: b.block * o.stride, size: o.blocks.size };
      return { buffer: o.buffer };
    }
    let level = b.level;
    if (level != null && level >= o.levels && b.fallback) {
      o = need(objects.get(b.fallback), `object \`${b.fallback}\``);
      level = 0;
    }
    if (level != null && level >= o.levels) throw new Error(`level ${level} of \`${o.object.name}\` (${o.levels} levels)`);
    const single = b.layer != null;
    return o.texture.createView({
      dimension: single || d.dim === 'D2' ? '2d' : '2d-array',
      baseMipLevel: level ?? 0,
      mipLevelCount: level != null ? 1 : o.levels,
      baseArrayLayer: b.layer ?? 0,
      arrayLayerCount: single || d.dim === 'D2' ? 1 : o.layers,
    });
  }
}

// ---------------------------------------------------------------------------------------
// WebGL2: the fragment path.

const GL_ERRORS = { 0x0500: 'INVALID_ENUM', 0x0501: 'INVALID_VALUE', 0x0502: 'INVALID_OPERATION', 0x0505: 'OUT_OF_MEMORY', 0x0506: 'INVALID_FRAMEBUFFER_OPERATION', 0x9242: 'CONTEXT_LOST_WEBGL' };

class WebGl2Host {
  static open() {
    const canvas = document.createElement('canvas');
    canvas.width = canvas.height = 1;
    const gl = canvas.getContext('webgl2', { antialias: false, depth: false, stencil: false, preserveDrawingBuffer: false });
    if (!gl) throw new Error('canvas.getContext("webgl2") returned null: no WebGL2 here');
    return new WebGl2Host(gl);
  }

  constructor(gl) {
    this.gl = gl;
    this.floatTargets = gl.getExtension('EXT_color_buffer_float');
    const debug = gl.getExtension('WEBGL_debug_renderer_info');
    const renderer = debug ? gl.getParameter(debug.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
    this.renderer = `${renderer} (${gl.getParameter(gl.VERSION)})`;
    this.align = gl.getParameter(gl.UNIFORM_BUFFER_OFFSET_ALIGNMENT);
    this.programs = new Map();
    this.vao = gl.createVertexArray();
    // Point reads only (texelFetch); a sampler object per filter overrides texture state.
    this.samplers = {};
    for (const [name, filter] of [['nearest', gl.NEAREST], ['linear', gl.LINEAR]]) {
      const s = gl.createSampler();
      gl.samplerParameteri(s, gl.TEXTURE_MIN_FILTER, filter);
      gl.samplerParameteri(s, gl.TEXTURE_MAG_FILTER, filter);
      for (const w of [gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T, gl.TEXTURE_WRAP_R]) gl.samplerParameteri(s, w, gl.CLAMP_TO_EDGE);
      this.samplers[name] = s;
    }
    this.formats = {
      R32Float: { internal: gl.R32F, float: true },
      R16Float: { internal: gl.R16F, float: true },
      Rgba8Unorm: { internal: gl.RGBA8, float: false },
      Rgba16Float: { internal: gl.RGBA16F, float: true },
    };
  }

  check(what) {
    const e = this.gl.getError();
    if (e !== this.gl.NO_ERROR) throw new Error(`WebGL error ${GL_ERRORS[e] ?? e} in ${what}`);
  }

  compile(type, source, file, warnings) {
    const gl = this.gl;
    const s = gl.createShader(type);
    gl.shaderSource(s, source);
    gl.compileShader(s);
    const log = (gl.getShaderInfoLog(s) ?? '').trim();
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) {
      gl.deleteShader(s);
      throw new Error(`ANGLE rejected ${file}:\n${log}`);
    }
    if (log) warnings.push(`${file}: ${log}`);
    return s;
  }

  /** The program of a fragment module: its ES 3.00 pair, linked, with the GL names of its
   *  bindings. */
  async program(manifest, sources, slug) {
    if (this.programs.has(slug)) return this.programs.get(slug);
    const gl = this.gl;
    const module = moduleOf(manifest, slug);
    const vert = targetFile(module, 'GlslEs300Vertex');
    const frag = targetFile(module, 'GlslEs300Fragment');
    const [vs, fs] = await Promise.all([sources.text(vert.file), sources.text(frag.file)]);
    const p = gl.createProgram();
    const warnings = [];
    gl.attachShader(p, this.compile(gl.VERTEX_SHADER, vs, vert.file, warnings));
    gl.attachShader(p, this.compile(gl.FRAGMENT_SHADER, fs, frag.file, warnings));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) {
      throw new Error(`ANGLE did not link \`${slug}\`:\n${gl.getProgramInfoLog(p)}`);
    }
    const linkLog = (gl.getProgramInfoLog(p) ?? '').trim();
    if (linkLog) warnings.push(`${slug} (link): ${linkLog}`);
    const names = new Map();
    for (const t of [vert, frag]) for (const e of t.entry_points) for (const n of e.gl_names ?? []) names.set(n.binding, n);
    const made = { module, program: p, names, source: vs + fs, warnings };
    // Uniform blocks take binding point = the WGSL binding index; samplers a texture unit each.
    gl.useProgram(p);
    let unit = 0;
    made.units = new Map();
    for (const b of module.bindings) {
      const [k] = variant(b.kind);
      const n = names.get(b.binding);
      if (k === 'Sampler') continue;
      if (!n) throw new Error(`\`${slug}\` has no GL name for binding ${b.binding} (${b.name})`);
      if (!made.source.includes(n.name)) throw new Error(`\`${slug}\`: GL name \`${n.name}\` is not in its GLSL`);
      if (k === 'Uniform') {
        const index = gl.getUniformBlockIndex(p, n.name);
        if (index !== gl.INVALID_INDEX) gl.uniformBlockBinding(p, index, b.binding);
      } else if (k === 'Texture') {
        const loc = gl.getUniformLocation(p, n.name);
        if (loc !== null) gl.uniform1i(loc, unit);
        made.units.set(b.binding, { unit, filter: n.sampler != null ? 'linear' : 'nearest' });
        unit++;
      } else {
        throw new Error(`\`${slug}\`: binding kind ${k} has no WebGL2 equivalent`);
      }
    }
    gl.useProgram(null);
    this.check(`setting up \`${slug}\``);
    this.programs.set(slug, made);
    return made;
  }

  /** One frame of the fragment path: the `output` object's R channel and the compilers'
   *  warnings for the frame's programs. */
  async run(manifest, sources, inputs, presetName, normals) {
    const gl = this.gl;
    const { perm, frame } = framePlan(manifest, presetName, normals, 'Fragment');
    const viewport = [inputs.width, inputs.height];
    const [W, H] = viewport;
    const constants = inputs.constants;
    for (const step of frame.steps) await this.program(manifest, sources, step.module);
    gl.getError();

    const created = { textures: [], buffers: [], fbos: [] };
    try {
      const objects = new Map();
      for (const name of objectsOfFrame(frame)) {
        const o = need(manifest.objects.find((x) => x.name === name), `object \`${name}\``);
        objects.set(name, this.create(o, perm, viewport, created));
      }
      for (const step of frame.steps) {
        for (const t of step.targets ?? []) {
          const o = objects.get(t.object);
          if (this.formats[o.format].float && !this.floatTargets) {
            throw new Error(
              `EXT_color_buffer_float is not available: \`${step.module}\` renders into \`${t.object}\` (${o.format}), which WebGL2 cannot without it`,
            );
          }
        }
      }
      this.upload(objects, inputs, constants, created);
      this.check('creating and uploading the objects');
      const levelOf = (name, k) => levelSize(need(objects.get(name), `object \`${name}\``).size, k);
      const depthLevels = objects.get('depths')?.levels ?? 0;

      gl.bindVertexArray(this.vao);
      gl.disable(gl.BLEND);
      gl.disable(gl.DEPTH_TEST);
      gl.disable(gl.CULL_FACE);
      for (const step of frame.steps) {
        if (step.needs_levels != null && depthLevels < step.needs_levels) continue;
        const prog = this.programs.get(step.module);
        const [k, work] = variant(step.work);
        if (k !== 'Draw') throw new Error(`fragment step \`${step.module}\` is not a draw`);
        gl.useProgram(prog.program);
        const bound = [];
        for (const b of step.binds) {
          const binding = bindingOf(prog.module, b.at);
          const [bk, bd] = variant(binding.kind);
          let o = need(objects.get(b.object), `object \`${b.object}\``);
          if (bk === 'Uniform') {
            const offset = b.block != null ? b.block * o.stride : 0;
            const size = b.block != null ? o.blocks.size : o.bytes;
            gl.bindBufferRange(gl.UNIFORM_BUFFER, b.at, o.buffer, offset, size);
          } else if (bk === 'Texture') {
            let level = b.level;
            if (level != null && level >= o.levels && b.fallback) {
              o = need(objects.get(b.fallback), `object \`${b.fallback}\``);
              level = 0;
            }
            if (b.layer != null) throw new Error(`\`${step.module}\` binds one layer of \`${b.object}\`: no WebGL2 view for that`);
            const wantArray = bd.dim === 'D2Array';
            if (wantArray !== (o.target === gl.TEXTURE_2D_ARRAY)) {
              throw new Error(`\`${step.module}\` binding ${b.at} is ${bd.dim} but \`${o.object.name}\` is not`);
            }
            const { unit, filter } = prog.units.get(b.at);
            gl.activeTexture(gl.TEXTURE0 + unit);
            gl.bindTexture(o.target, o.texture);
            // A view of one level (or all): texelFetch's lod counts from the base level.
            gl.texParameteri(o.target, gl.TEXTURE_BASE_LEVEL, level ?? 0);
            gl.texParameteri(o.target, gl.TEXTURE_MAX_LEVEL, level ?? o.levels - 1);
            gl.bindSampler(unit, this.samplers[filter]);
            bound.push([unit, o.target]);
          }
        }
        const fbo = gl.createFramebuffer();
        created.fbos.push(fbo);
        gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, fbo);
        const buffers = [];
        for (const t of step.targets ?? []) {
          this.attach(gl.DRAW_FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + t.at, need(objects.get(t.object), `object \`${t.object}\``), t);
          buffers[t.at] = gl.COLOR_ATTACHMENT0 + t.at;
        }
        gl.drawBuffers(Array.from(buffers, (x) => x ?? gl.NONE));
        const status = gl.checkFramebufferStatus(gl.DRAW_FRAMEBUFFER);
        if (status !== gl.FRAMEBUFFER_COMPLETE) throw new Error(`\`${step.module}\`: framebuffer incomplete (0x${status.toString(16)})`);
        const size = areaRect(manifest, constants, work.size, levelOf);
        gl.viewport(0, 0, size[2], size[3]);
        if (work.scissor) {
          const r = areaRect(manifest, constants, work.scissor, levelOf);
          gl.enable(gl.SCISSOR_TEST);
          gl.scissor(r[0], r[1], r[2] - r[0], r[3] - r[1]);
        } else {
          gl.disable(gl.SCISSOR_TEST);
        }
        gl.drawArrays(gl.TRIANGLES, 0, 3);
        this.check(`drawing \`${step.module}\``);
        for (const [unit, target] of bound) {
          gl.activeTexture(gl.TEXTURE0 + unit);
          gl.bindTexture(target, null);
          gl.bindSampler(unit, null);
        }
        gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, null);
      }
      gl.disable(gl.SCISSOR_TEST);
      gl.useProgram(null);

      const out = need(objects.get('output'), 'object `output`');
      const fbo = gl.createFramebuffer();
      created.fbos.push(fbo);
      gl.bindFramebuffer(gl.READ_FRAMEBUFFER, fbo);
      this.attach(gl.READ_FRAMEBUFFER, gl.COLOR_ATTACHMENT0, out, {});
      gl.readBuffer(gl.COLOR_ATTACHMENT0);
      const rgba = new Uint8Array(W * H * 4);
      gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, rgba);
      gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
      this.check('reading the output');
      const ao = new Uint8Array(W * H);
      for (let i = 0; i < W * H; i++) ao[i] = rgba[i * 4];
      const slugs = new Set(frame.steps.map((s) => s.module));
      return { ao, warnings: [...slugs].flatMap((s) => this.programs.get(s).warnings) };
    } finally {
      created.fbos.forEach((f) => gl.deleteFramebuffer(f));
      created.textures.forEach((t) => gl.deleteTexture(t));
      created.buffers.forEach((b) => gl.deleteBuffer(b));
    }
  }

  attach(target, attachment, o, t) {
    const gl = this.gl;
    if (o.target === gl.TEXTURE_2D_ARRAY) gl.framebufferTextureLayer(target, attachment, o.texture, t.level ?? 0, t.layer ?? 0);
    else gl.framebufferTexture2D(target, attachment, gl.TEXTURE_2D, o.texture, t.level ?? 0);
  }

  create(o, perm, viewport, created) {
    const gl = this.gl;
    const [kind] = variant(o.kind);
    if (kind === 'Texture2D' || kind === 'Texture2DArray') {
      const size = need(texelSize(o.size, viewport), `texture size of \`${o.name}\``);
      const levels = mipCount(o.mips, size);
      const format = objectFormat(o, perm);
      const target = kind === 'Texture2D' ? gl.TEXTURE_2D : gl.TEXTURE_2D_ARRAY;
      const texture = gl.createTexture();
      created.textures.push(texture);
      gl.bindTexture(target, texture);
      const internal = need(this.formats[format], `WebGL2 format for ${format}`).internal;
      if (target === gl.TEXTURE_2D) gl.texStorage2D(target, levels, internal, size[0], size[1]);
      else gl.texStorage3D(target, levels, internal, size[0], size[1], o.layers);
      gl.texParameteri(target, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
      gl.texParameteri(target, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
      gl.bindTexture(target, null);
      return { object: o, texture, target, size, levels, layers: o.layers, format };
    }
    if (kind === 'UniformBuffer') {
      const [sk, sd] = variant(o.size);
      let bytes;
      let stride = 0;
      if (sk === 'ConstantsLayout') bytes = null;
      else if (sk === 'Blocks') {
        stride = Math.ceil(Math.max(sd.size, 16) / this.align) * this.align;
        bytes = sd.count * stride;
      } else throw new Error(`buffer size of \`${o.name}\``);
      const buffer = gl.createBuffer();
      created.buffers.push(buffer);
      return { object: o, buffer, bytes, stride, blocks: sk === 'Blocks' ? sd : null };
    }
    throw new Error(`object \`${o.name}\` (${kind}) has no WebGL2 equivalent`);
  }

  upload(objects, inputs, constants, created) {
    const gl = this.gl;
    const [W, H] = [inputs.width, inputs.height];
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    for (const [name, o] of objects) {
      if (name === 'source_depth' || name === 'normals') {
        gl.bindTexture(gl.TEXTURE_2D, o.texture);
        if (name === 'source_depth') gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, W, H, gl.RED, gl.FLOAT, inputs.depth);
        else gl.texSubImage2D(gl.TEXTURE_2D, 0, 0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, inputs.normals);
        gl.bindTexture(gl.TEXTURE_2D, null);
      } else if (name === 'constants') {
        o.bytes = constants.byteLength;
        gl.bindBuffer(gl.UNIFORM_BUFFER, o.buffer);
        gl.bufferData(gl.UNIFORM_BUFFER, constants, gl.STATIC_DRAW);
      } else if (o.blocks) {
        // One std140 block `{ int slice; pad }` per slice, at block x the offset alignment.
        const data = new Int32Array(o.bytes / 4);
        for (let s = 0; s < o.blocks.count; s++) data[(s * o.stride) / 4] = s;
        gl.bindBuffer(gl.UNIFORM_BUFFER, o.buffer);
        gl.bufferData(gl.UNIFORM_BUFFER, data, gl.STATIC_DRAW);
      }
      const init = o.object.init;
      if (o.texture && (init === 'Ones' || init === 'Zero')) {
        const v = init === 'Ones' ? 1 : 0;
        const fbo = gl.createFramebuffer();
        created.fbos.push(fbo);
        gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, fbo);
        gl.drawBuffers([gl.COLOR_ATTACHMENT0]);
        gl.disable(gl.SCISSOR_TEST);
        for (let level = 0; level < o.levels; level++) {
          for (let layer = 0; layer < o.layers; layer++) {
            this.attach(gl.DRAW_FRAMEBUFFER, gl.COLOR_ATTACHMENT0, o, { level, layer });
            gl.clearBufferfv(gl.COLOR, 0, [v, v, v, v]);
          }
        }
        gl.bindFramebuffer(gl.DRAW_FRAMEBUFFER, null);
      }
    }
    gl.bindBuffer(gl.UNIFORM_BUFFER, null);
  }
}

// ---------------------------------------------------------------------------------------
// The page.

function base64(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

function compare(ao, oracle) {
  let within = 0;
  let max = 0;
  for (let i = 0; i < ao.length; i++) {
    const d = Math.abs(ao[i] - oracle[i]);
    if (d <= 1) within++;
    if (d > max) max = d;
  }
  return { within1: within / ao.length, max_diff: max };
}

/** A W x H grey canvas of `values` (0..255). */
function greyCanvas(values, W, H) {
  const c = document.createElement('canvas');
  c.width = W;
  c.height = H;
  const ctx = c.getContext('2d');
  const img = ctx.createImageData(W, H);
  for (let i = 0; i < W * H; i++) {
    img.data.set([values[i], values[i], values[i], 255], i * 4);
  }
  ctx.putImageData(img, 0, 0);
  return c;
}

/** Device depth as grey levels, near bright and far dark, by rank among the frame's depths
 *  (an even spread of tones whatever the projection); the far plane and beyond black. */
function depthPicture(depth) {
  const valid = (d) => Number.isFinite(d) && d < 1;
  const sorted = Float32Array.from(Array.from(depth).filter(valid)).sort();
  const rank = (d) => {
    let lo = 0;
    let hi = sorted.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (sorted[mid] < d) lo = mid + 1;
      else hi = mid;
    }
    return lo / Math.max(1, sorted.length - 1);
  };
  return Array.from(depth, (d) => (valid(d) ? Math.round(250 - 200 * rank(d)) : 0));
}

function figure(row, canvas, caption, detail) {
  const f = document.createElement('figure');
  if (canvas) f.append(canvas);
  else {
    const empty = document.createElement('div');
    empty.className = 'empty';
    f.append(empty);
  }
  const c = document.createElement('figcaption');
  c.textContent = caption;
  if (detail) {
    const d = document.createElement('span');
    d.className = detail.error ? 'error' : 'stat';
    d.textContent = detail.text;
    c.append(document.createElement('br'), d);
  }
  f.append(c);
  row.append(f);
}

function pct(x) {
  return `${(100 * x).toFixed(x === 1 ? 0 : 2)} %`;
}

async function runPath(open, run) {
  try {
    const host = await open();
    return { host, ...(await run(host)) };
  } catch (e) {
    return { error: `${e.message ?? e}` };
  }
}

/** While `work` runs, keeps one request to `url` in flight: headless Chromium's virtual time
 *  (`--virtual-time-budget`) does not advance while a fetch is pending, but does while the
 *  page only waits on the GPU, so without this `--dump-dom` would print the page before the
 *  results. The server should answer `url` after a while (a few hundred ms). */
async function holding(url, work) {
  if (!url) return work();
  let done = false;
  const hold = (async () => {
    while (!done) await fetch(url, { cache: 'no-store' }).then((r) => r.arrayBuffer(), () => {});
  })();
  try {
    return await work();
  } finally {
    done = true;
    await hold;
  }
}

async function main() {
  const params = new URLSearchParams(location.search);
  const results = document.getElementById('results');
  const list = (key, fallback) => (params.get(key) || fallback).split(',').map((s) => s.trim()).filter(Boolean);
  const presets = list('preset', 'high');
  const normalsList = list('normals', 'supplied');
  const path = params.get('path') || 'both';
  if (!['webgpu', 'webgl2', 'both'].includes(path)) throw new Error(`path=${path}: want webgpu, webgl2 or both`);
  const runs = [];
  for (const preset of presets) for (const normals of normalsList) runs.push({ preset, normals });

  const bundle = dirUrl(params.get('bundle') || '../bundle');
  const inputsDir = dirUrl(params.get('inputs') || '../target/inputs');
  document.getElementById('where').textContent = `bundle ${bundle.href} · inputs ${inputsDir.href}`;
  const [manifest, frameFile] = await Promise.all([
    fetchJson(new URL('manifest.json', bundle)),
    fetchJson(new URL('frame.json', inputsDir)),
  ]);
  const W = frameFile.width;
  const H = frameFile.height;
  const depth = new Float32Array((await fetchBytes(new URL(frameFile.depth, inputsDir))).buffer);
  const normalsBytes = await fetchBytes(new URL(frameFile.normals, inputsDir));
  const sources = new Sources(bundle);

  let gpu = null;
  let gl = null;
  const openGpu = async () => (gpu ??= await WebGpuHost.open());
  const openGl = async () => (gl ??= WebGl2Host.open());
  const container = document.getElementById('runs');
  const out = [];
  for (const { preset, normals } of runs) {
    const entry = { preset, normals };
    const row = document.createElement('section');
    const title = document.createElement('h2');
    title.textContent = `${preset} · ${normals} normals`;
    row.append(title);
    const pics = document.createElement('div');
    pics.className = 'row';
    row.append(pics);
    container.append(row);
    try {
      const files = need(frameFile.presets.find((p) => p.name === preset), `preset \`${preset}\` in frame.json`)[normals];
      if (!files) throw new Error(`normals=${normals}: frame.json has supplied and reconstructed`);
      const inputs = {
        width: W,
        height: H,
        depth,
        normals: normalsBytes,
        constants: await fetchBytes(new URL(files.constants, inputsDir)),
      };
      const [oracleCompute, oracleFragment] = await Promise.all([
        fetchBytes(new URL(files.oracle_compute, inputsDir)),
        fetchBytes(new URL(files.oracle_fragment, inputsDir)),
      ]);
      figure(pics, greyCanvas(depthPicture(depth), W, H), 'input depth', null);
      const show = (label, r, oracle, id) => {
        if (r.skipped) {
          figure(pics, null, label, { text: `not run (path=${path})` });
          return { error: `not run (path=${path})` };
        }
        if (r.error) {
          figure(pics, null, label, { error: true, text: r.error });
          return { error: r.error };
        }
        const s = compare(r.ao, oracle);
        const warned = r.warnings.length ? `; ${r.warnings.length} compiler warnings` : '';
        figure(pics, greyCanvas(r.ao, W, H), label, {
          text: `${pct(s.within1)} within 1/255 of the oracle, largest difference ${s.max_diff}/255${warned}`,
        });
        const result = { [id]: id === 'adapter' ? r.host.adapter : r.host.renderer, ao: base64(r.ao), ...s };
        if (r.warnings.length) result.warnings = r.warnings;
        return result;
      };
      const g =
        path === 'webgl2'
          ? { skipped: true }
          : await runPath(openGpu, (h) => h.run(manifest, sources, inputs, preset, normals));
      entry.webgpu = show('WebGPU compute path', g, oracleCompute, 'adapter');
      const l =
        path === 'webgpu'
          ? { skipped: true }
          : await runPath(openGl, (h) => h.run(manifest, sources, inputs, preset, normals));
      entry.webgl2 = show('WebGL2 fragment path', l, oracleFragment, 'renderer');
      figure(pics, greyCanvas(oracleCompute, W, H), 'CPU oracle (compute stage)', null);
    } catch (e) {
      entry.error = `${e.message ?? e}`;
      const p = document.createElement('p');
      p.className = 'error';
      p.textContent = entry.error;
      row.append(p);
    }
    out.push(entry);
  }
  const first = out[0] ?? {};
  const result = { done: true, preset: first.preset, normals: first.normals, webgpu: first.webgpu, webgl2: first.webgl2 };
  if (first.error) result.error = first.error;
  if (out.length > 1) result.runs = out;
  results.textContent = JSON.stringify(result);
}

holding(new URLSearchParams(location.search).get('hold'), main).catch((e) => {
  const error = `${e.message ?? e}`;
  const p = document.createElement('p');
  p.className = 'error';
  p.textContent =
    `${error}\n\nTo make a bundle and a frame, at the repository root: assao build --out bundle; ` +
    'assao inputs --scene clutter --size 96x64 --out target/inputs; then serve the root ' +
    '(python3 -m http.server) and open /web/ (or pass ?bundle=…&inputs=…).';
  document.getElementById('runs').append(p);
  document.getElementById('results').textContent = JSON.stringify({ done: true, error });
});
