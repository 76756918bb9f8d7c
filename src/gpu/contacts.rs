//! The contact kernels on the device: many pair or wall contacts evaluated in one dispatch,
//! the device twins of [`evaluate_pair`](crate::contact::evaluate_pair) and
//! [`evaluate_wall`](crate::contact::evaluate_wall).

use super::GpuDevice;
use super::law::GpuLaw;
use crate::contact::{Body, PairForces};
use crate::error::Result;
use crate::geometry::WallContact;
use crate::math::Vec3;

/// The shader of both kernels.
const SOURCE: &str = include_str!("shaders/contact.wgsl");
/// f64 per pair contact in and out (`pairs` in `contact.wgsl`).
const PAIR_IN: usize = 22;
const PAIR_OUT: usize = 13;
/// f64 per wall contact in and out (`walls`).
const WALL_IN: usize = 19;
const WALL_OUT: usize = 9;
/// Invocations per workgroup (`@workgroup_size` of both kernels).
const GROUP: u32 = 64;

/// The compiled kernels and their bind group layout.
pub(super) struct Kernels {
    layout: wgpu::BindGroupLayout,
    pairs: wgpu::ComputePipeline,
    walls: wgpu::ComputePipeline,
}

impl Kernels {
    /// Compiles the shader; the error is wgpu's validation message.
    pub(super) fn new(device: &wgpu::Device) -> std::result::Result<Self, String> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("drumdem contact kernels"),
            source: wgpu::ShaderSource::Wgsl(SOURCE.into()),
        });
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("drumdem contacts"),
            entries: &[
                entry(0, wgpu::BufferBindingType::Uniform),
                entry(1, wgpu::BufferBindingType::Storage { read_only: true }),
                entry(2, wgpu::BufferBindingType::Storage { read_only: false }),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("drumdem contacts"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |entry_point| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry_point),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry_point),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let (pairs, walls) = (pipeline("pairs"), pipeline("walls"));
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(format!("the contact kernels do not compile: {e}"));
        }
        Ok(Kernels { layout, pairs, walls })
    }
}

impl GpuDevice {
    /// Evaluates the pair contacts `pairs` (body i, body j) under `law` on the device, each
    /// advancing its tangential spring in `histories` (m, aligned with `pairs`) by `dt` (s):
    /// what [`evaluate_pair`](crate::contact::evaluate_pair) gives for each, bitwise on a
    /// driver that does not fuse multiply–add. Positions are taken as they are (no periodic
    /// image); species are ignored (one law for every pair).
    ///
    /// # Errors
    /// [`Error::Gpu`] when `histories` is not as long as `pairs` or when a device operation
    /// fails.
    pub fn evaluate_pairs<L: GpuLaw>(
        &self,
        law: &L,
        pairs: &[(Body, Body)],
        histories: &mut [L::History],
        dt: f64,
    ) -> Result<Vec<PairForces>> {
        self.check_lengths(pairs.len(), histories.len())?;
        let mut out = Vec::with_capacity(pairs.len());
        let chunk = self.chunk(PAIR_IN.max(PAIR_OUT));
        for (pairs, histories) in pairs.chunks(chunk).zip(histories.chunks_mut(chunk)) {
            let mut input = Vec::with_capacity(pairs.len() * PAIR_IN);
            for ((a, b), h) in pairs.iter().zip(histories.iter()) {
                let d = a.position - b.position;
                input.extend_from_slice(&[d.x, d.y, d.z, a.radius, b.radius, a.mass, b.mass]);
                for v in [a.velocity, b.velocity, a.angular_velocity, b.angular_velocity, L::spring(h)] {
                    input.extend_from_slice(&[v.x, v.y, v.z]);
                }
            }
            let result = self.dispatch(&self.kernels.pairs, law, dt, &input, pairs.len(), PAIR_OUT)?;
            for (o, h) in result.chunks_exact(PAIR_OUT).zip(histories.iter_mut()) {
                let f = Vec3::new(o[0], o[1], o[2]);
                out.push(PairForces {
                    force_i: f,
                    force_j: -f,
                    torque_i: Vec3::new(o[3], o[4], o[5]),
                    torque_j: Vec3::new(o[6], o[7], o[8]),
                    overlap: o[9],
                });
                *h = L::with_spring(Vec3::new(o[10], o[11], o[12]));
            }
        }
        Ok(out)
    }

    /// Evaluates the wall contacts `contacts` (the body, its contact with a wall) under
    /// `law` on the device, each advancing its spring in `histories` (aligned) by `dt` (s):
    /// (force, torque) on each body, what [`evaluate_wall`](crate::contact::evaluate_wall)
    /// gives, bitwise on a driver that does not fuse multiply–add.
    ///
    /// # Errors
    /// As [`evaluate_pairs`](Self::evaluate_pairs).
    pub fn evaluate_walls<L: GpuLaw>(
        &self,
        law: &L,
        contacts: &[(Body, WallContact)],
        histories: &mut [L::History],
        dt: f64,
    ) -> Result<Vec<(Vec3, Vec3)>> {
        self.check_lengths(contacts.len(), histories.len())?;
        let mut out = Vec::with_capacity(contacts.len());
        let chunk = self.chunk(WALL_IN.max(WALL_OUT));
        for (contacts, histories) in contacts.chunks(chunk).zip(histories.chunks_mut(chunk)) {
            let mut input = Vec::with_capacity(contacts.len() * WALL_IN);
            for ((body, wall), h) in contacts.iter().zip(histories.iter()) {
                let (n, u) = (wall.normal, wall.wall_velocity);
                input.extend_from_slice(&[n.x, n.y, n.z, wall.overlap, u.x, u.y, u.z, body.radius, body.mass]);
                for v in [body.velocity, body.angular_velocity, L::spring(h)] {
                    input.extend_from_slice(&[v.x, v.y, v.z]);
                }
                input.push(if wall.frictional { 1.0 } else { 0.0 });
            }
            let result = self.dispatch(&self.kernels.walls, law, dt, &input, contacts.len(), WALL_OUT)?;
            for (o, h) in result.chunks_exact(WALL_OUT).zip(histories.iter_mut()) {
                out.push((Vec3::new(o[0], o[1], o[2]), Vec3::new(o[3], o[4], o[5])));
                *h = L::with_spring(Vec3::new(o[6], o[7], o[8]));
            }
        }
        Ok(out)
    }

    fn check_lengths(&self, contacts: usize, histories: usize) -> Result<()> {
        if contacts != histories {
            return Err(self.error(format!("{contacts} contacts but {histories} histories: one history per contact")));
        }
        Ok(())
    }

    /// The most contacts of `per` f64 one dispatch takes: within the storage binding limit
    /// and the workgroup count limit.
    fn chunk(&self, per: usize) -> usize {
        let limits = self.device.limits();
        let by_bytes = limits.max_storage_buffer_binding_size as usize / (8 * per);
        let by_groups = limits.max_compute_workgroups_per_dimension as usize * GROUP as usize;
        by_bytes.min(by_groups).min(u32::MAX as usize).max(1)
    }

    /// Runs `kernel` over `count` contacts of input `input`, returning `count * out_per` f64.
    fn dispatch<L: GpuLaw>(
        &self,
        kernel: &wgpu::ComputePipeline,
        law: &L,
        dt: f64,
        input: &[f64],
        count: usize,
        out_per: usize,
    ) -> Result<Vec<f64>> {
        if count == 0 {
            return Ok(Vec::new());
        }
        let device = &self.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let uniform =
            buffer_with(device, &self.queue, "law", &law.params().bytes(dt, count as u32), wgpu::BufferUsages::UNIFORM);
        let input = buffer_with(device, &self.queue, "inputs", &to_bytes(input), wgpu::BufferUsages::STORAGE);
        let size = (count * out_per * 8) as u64;
        let output = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("outputs"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("contacts"),
            layout: &self.kernels.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: input.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: output.as_entire_binding() },
            ],
        });
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("contacts") });
        {
            let mut pass =
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: None });
            pass.set_pipeline(kernel);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups((count as u32).div_ceil(GROUP), 1, 1);
        }
        encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, size);
        self.queue.submit([encoder.finish()]);
        let (sender, receiver) = std::sync::mpsc::channel();
        readback.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = sender.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| self.error(format!("waiting for the device: {e}")))?;
        if let Some(e) = pollster::block_on(oom.pop()) {
            return Err(self.error(format!("out of device memory: {e}")));
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(self.error(format!("a dispatch failed: {e}")));
        }
        match receiver.recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(self.error(format!("reading the results back: {e}"))),
            Err(_) => return Err(self.error("reading the results back: the device never answered")),
        }
        let view = readback.get_mapped_range(..).map_err(|e| self.error(format!("reading the results back: {e}")))?;
        let out = view.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))).collect();
        drop(view);
        readback.unmap();
        Ok(out)
    }
}

fn to_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A buffer of `usage` holding `bytes`, written by the queue before the next submission.
fn buffer_with(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    bytes: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.len() as u64,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&buffer, 0, bytes);
    buffer
}
