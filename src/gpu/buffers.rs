//! Buffers, layouts, pipelines and read-backs: what every dispatch of the backend repeats.

use super::GpuDevice;
use crate::error::Result;

/// How a kernel binds a buffer.
#[derive(Clone, Copy)]
pub(super) enum Binding {
    Uniform,
    Read,
    ReadWrite,
}

/// The bind group layout of `bindings` (binding k is `bindings[k]`) and the compute
/// pipelines of the entry points `entries` of the WGSL `source`; the error is wgpu's
/// validation message.
pub(super) fn pipelines(
    device: &wgpu::Device,
    label: &str,
    source: &str,
    bindings: &[Binding],
    entries: &[&str],
) -> std::result::Result<(wgpu::BindGroupLayout, Vec<wgpu::ComputePipeline>), String> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let entries_of: Vec<_> = bindings
        .iter()
        .enumerate()
        .map(|(k, b)| wgpu::BindGroupLayoutEntry {
            binding: k as u32,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: match b {
                    Binding::Uniform => wgpu::BufferBindingType::Uniform,
                    Binding::Read => wgpu::BufferBindingType::Storage { read_only: true },
                    Binding::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    let layout =
        device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries: &entries_of });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipelines = entries
        .iter()
        .map(|entry_point| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry_point),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry_point),
                compilation_options: Default::default(),
                cache: None,
            })
        })
        .collect();
    if let Some(e) = pollster::block_on(scope.pop()) {
        let info = pollster::block_on(module.get_compilation_info());
        let messages: Vec<String> = info
            .messages
            .iter()
            .map(|m| match &m.location {
                Some(at) => format!("line {}:{}: {}", at.line_number, at.line_position, m.message),
                None => m.message.clone(),
            })
            .collect();
        return Err(format!("the {label} do not compile: {e}; {}", messages.join("; ")));
    }
    Ok((layout, pipelines))
}

/// The little-endian bytes of `values`.
pub(super) fn f64_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// The little-endian bytes of `values`.
pub(super) fn u32_bytes(values: &[u32]) -> Vec<u8> {
    values.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// The f64 of little-endian `bytes`.
pub(super) fn f64s(bytes: &[u8]) -> Vec<f64> {
    bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))).collect()
}

/// The u32 of little-endian `bytes`.
pub(super) fn u32s(bytes: &[u8]) -> Vec<u32> {
    bytes.chunks_exact(4).map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes"))).collect()
}

/// Workgroups of 64 for `count` invocations, as a grid of at most the device's limit per
/// dimension (the kernels index it with `index_of`).
pub(super) fn grid(device: &wgpu::Device, count: usize) -> (u32, u32) {
    let groups = count.div_ceil(64).max(1);
    let per = device.limits().max_compute_workgroups_per_dimension.max(1) as usize;
    let x = groups.min(per);
    (x as u32, groups.div_ceil(x) as u32)
}

impl GpuDevice {
    /// A buffer of `usage` holding `bytes` (at least 8 bytes, so that an empty array still
    /// binds), written by the queue before the next submission.
    pub(super) fn upload(&self, label: &str, bytes: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        let size = bytes.len().max(8) as u64;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: usage | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        if !bytes.is_empty() {
            self.queue.write_buffer(&buffer, 0, bytes);
        }
        buffer
    }

    /// A bind group of `buffers` (binding k is `buffers[k]`) for `layout`.
    pub(super) fn bind(&self, layout: &wgpu::BindGroupLayout, buffers: &[&wgpu::Buffer]) -> wgpu::BindGroup {
        let entries: Vec<_> = buffers
            .iter()
            .enumerate()
            .map(|(k, b)| wgpu::BindGroupEntry { binding: k as u32, resource: b.as_entire_binding() })
            .collect();
        self.device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout, entries: &entries })
    }

    /// Submits `encoder` with copies of the first `bytes[k]` bytes of `buffers[k]` (a
    /// multiple of 4) to the host, waits, and returns them; device errors (validation,
    /// memory) become [`Error::Gpu`](crate::Error::Gpu).
    pub(super) fn finish(
        &self,
        mut encoder: wgpu::CommandEncoder,
        buffers: &[(&wgpu::Buffer, usize)],
        scopes: (wgpu::ErrorScopeGuard, wgpu::ErrorScopeGuard),
    ) -> Result<Vec<Vec<u8>>> {
        let device = &self.device;
        let readbacks: Vec<_> = buffers
            .iter()
            .map(|&(buffer, bytes)| {
                let size = bytes.max(8) as u64;
                let readback = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("readback"),
                    size,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                if bytes > 0 {
                    encoder.copy_buffer_to_buffer(buffer, 0, &readback, 0, bytes as u64);
                }
                readback
            })
            .collect();
        self.queue.submit([encoder.finish()]);
        let (sender, receiver) = std::sync::mpsc::channel();
        for readback in &readbacks {
            let sender = sender.clone();
            readback.map_async(wgpu::MapMode::Read, .., move |r| {
                let _ = sender.send(r);
            });
        }
        drop(sender);
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| self.error(format!("waiting for the device: {e}")))?;
        let (validation, memory) = scopes;
        if let Some(e) = pollster::block_on(memory.pop()) {
            return Err(self.error(format!("out of device memory: {e}")));
        }
        if let Some(e) = pollster::block_on(validation.pop()) {
            return Err(self.error(format!("a dispatch failed: {e}")));
        }
        for _ in 0..readbacks.len() {
            match receiver.recv() {
                Ok(Ok(())) => {}
                Ok(Err(e)) => return Err(self.error(format!("reading the results back: {e}"))),
                Err(_) => return Err(self.error("reading the results back: the device never answered")),
            }
        }
        let mut out = Vec::with_capacity(readbacks.len());
        for (readback, &(_, bytes)) in readbacks.iter().zip(buffers) {
            let view =
                readback.get_mapped_range(..).map_err(|e| self.error(format!("reading the results back: {e}")))?;
            out.push(view[..bytes].to_vec());
            drop(view);
            readback.unmap();
        }
        Ok(out)
    }

    /// The error scopes a submission's checks pop (validation, then memory).
    pub(super) fn scopes(&self) -> (wgpu::ErrorScopeGuard, wgpu::ErrorScopeGuard) {
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        (validation, self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory))
    }
}
