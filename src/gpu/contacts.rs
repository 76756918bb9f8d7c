//! The contact kernels on the device: many pair or wall contacts evaluated in one dispatch,
//! the device twins of [`evaluate_pair`](crate::contact::evaluate_pair) and
//! [`evaluate_wall`](crate::contact::evaluate_wall).

use super::GpuDevice;
use super::buffers::{self, Binding};
use super::law::GpuLaw;
use crate::contact::{Body, PairForces};
use crate::error::Result;
use crate::geometry::WallContact;
use crate::math::Vec3;

/// The shader of both kernels.
const SOURCE: &str = concat!(include_str!("shaders/law.wgsl"), include_str!("shaders/contacts.wgsl"));
/// f64 per pair contact in and out (`pairs` in `shaders/contacts.wgsl`).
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
        use Binding::*;
        let (layout, mut kernels) =
            buffers::pipelines(device, "contact kernels", SOURCE, &[Uniform, Read, ReadWrite], &["pairs", "walls"])?;
        let walls = kernels.pop().expect("two kernels");
        let pairs = kernels.pop().expect("two kernels");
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
    /// [`Error::Gpu`](crate::error::Error::Gpu) when `histories` is not as long as `pairs` or
    /// when a device operation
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
        if law.table().1.len() > 1 {
            return Err(self.error(
                "a pair table needs the particles' species: the single-contact kernels take one law \
                 (the drum's kernels take tables)",
            ));
        }
        let scopes = self.scopes();
        let uniform = self.upload("law", &law.params().bytes(dt, count as u32), wgpu::BufferUsages::UNIFORM);
        let input = self.upload("inputs", &buffers::f64_bytes(input), wgpu::BufferUsages::STORAGE);
        let output = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("outputs"),
            size: (count * out_per * 8) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let group = self.bind(&self.kernels.layout, &[&uniform, &input, &output]);
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("contacts") });
        {
            let mut pass =
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: None });
            pass.set_pipeline(kernel);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups((count as u32).div_ceil(GROUP), 1, 1);
        }
        Ok(buffers::f64s(&self.finish(encoder, &[(&output, 8 * count * out_per)], scopes)?[0]))
    }
}
