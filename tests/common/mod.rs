//! Shared GPU test plumbing: one device per test binary, uploads, read-back, error scopes.
#![allow(dead_code)]

use assao_runtime::gpu;
use std::sync::OnceLock;

pub struct Gpu {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

/// The test device. There is no skipping: without an adapter the test fails and says how to
/// install lavapipe.
pub fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| {
        let (adapter, device, queue) = gpu::request_device()
            .unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
        eprintln!("GPU tests on {}", gpu::summary(&adapter));
        Gpu {
            adapter,
            device,
            queue,
        }
    })
}

impl Gpu {
    /// Runs `f` inside validation and out-of-memory error scopes and fails on any error.
    pub fn checked<T>(&self, what: &str, f: impl FnOnce() -> T) -> T {
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let out = f();
        if let Some(e) = pollster::block_on(memory.pop()) {
            panic!("{what}: wgpu out-of-memory error: {e}");
        }
        if let Some(e) = pollster::block_on(validation.pop()) {
            panic!("{what}: wgpu validation error: {e}");
        }
        out
    }

    /// An R32Float texture holding `values` (row-major).
    pub fn r32_texture(&self, size: [u32; 2], values: &[f32]) -> wgpu::Texture {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        gpu::upload_texture(
            &self.device,
            &self.queue,
            "test_depth_r32",
            size,
            wgpu::TextureFormat::R32Float,
            wgpu::TextureUsages::TEXTURE_BINDING,
            &bytes,
        )
    }

    /// An Rgba8Unorm texture of encoded normals (bytes, alpha 255).
    pub fn rgba8_texture(&self, size: [u32; 2], rgb: &[[u8; 3]]) -> wgpu::Texture {
        let bytes: Vec<u8> = rgb.iter().flat_map(|c| [c[0], c[1], c[2], 255]).collect();
        gpu::upload_texture(
            &self.device,
            &self.queue,
            "test_normals",
            size,
            wgpu::TextureFormat::Rgba8Unorm,
            wgpu::TextureUsages::TEXTURE_BINDING,
            &bytes,
        )
    }

    pub fn read(&self, texture: &wgpu::Texture, layer: u32, mip: u32) -> Vec<u8> {
        gpu::read_texture(&self.device, &self.queue, texture, layer, mip)
    }

    pub fn read_f32(&self, texture: &wgpu::Texture, layer: u32, mip: u32) -> Vec<f32> {
        self.read(texture, layer, mip)
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    }
}
