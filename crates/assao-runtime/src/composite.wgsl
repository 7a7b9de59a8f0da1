// Composite of the effect's AO texture into a caller's colour target (the article's
// DrawOpaque = true: opaque; false: multiply). A full-screen triangle; the render pass's
// scissor limits it to the user scissor.
@group(0) @binding(0) var ao: texture_2d<f32>;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let t = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(t.x * 2.0 - 1.0, 1.0 - t.y * 2.0, 0.0, 1.0);
}

@fragment
fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    let v = textureLoad(ao, vec2<i32>(p.xy), 0).x;
    return vec4<f32>(v, v, v, 1.0);
}
