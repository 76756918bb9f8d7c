//! A drum on the device: its state uploaded from a CPU simulation, the force pass
//! ([`GpuDevice::drum_forces`]) and steps of AB3 ([`GpuDevice::run_steps`], in `step.rs`),
//! the results downloaded back (`shaders/drum.wgsl`).

use super::GpuDevice;
use super::buffers::{self, Binding};
use super::law::GpuLaw;
use crate::error::Result;
use crate::geometry::{Drum, Ends, Geometry};
use crate::integrator::Integrator;
use crate::math::Vec3;
use crate::simulation::Simulation;

const SOURCE: &str = concat!(include_str!("shaders/law.wgsl"), include_str!("shaders/drum.wgsl"));

/// f64 per particle of the state buffer: x, v, w, r, m.
const PARTICLE: usize = 11;
/// f64 per pair of the results the gather reads.
const PAIR_RESULT: usize = 10;
/// Bytes of `struct Drum` in the shader: 10 f64, 4 u32.
const DRUM_BYTES: usize = 96;

/// The drum kernels.
pub(super) struct DrumKernels {
    layout: wgpu::BindGroupLayout,
    pub(super) pairs: wgpu::ComputePipeline,
    pub(super) gather: wgpu::ComputePipeline,
    pub(super) gather_update: wgpu::ComputePipeline,
    pub(super) finish: wgpu::ComputePipeline,
}

impl DrumKernels {
    pub(super) fn new(device: &wgpu::Device) -> std::result::Result<Self, String> {
        use Binding::*;
        let mut bindings = vec![Read, Read, Uniform, ReadWrite, Read, Read, ReadWrite, ReadWrite, ReadWrite];
        bindings.extend([ReadWrite, Read, ReadWrite, ReadWrite, ReadWrite, ReadWrite]);
        let entries = ["pair_forces", "gather", "gather_update", "finish_step"];
        let (layout, mut kernels) = buffers::pipelines(device, "drum kernels", SOURCE, &bindings, &entries)?;
        let finish = kernels.pop().expect("four kernels");
        let gather_update = kernels.pop().expect("four kernels");
        let gather = kernels.pop().expect("four kernels");
        let pairs = kernels.pop().expect("four kernels");
        Ok(DrumKernels { layout, pairs, gather, gather_update, finish })
    }
}

/// What the device's force pass gives ([`GpuDevice::drum_forces`]), in the simulation's
/// particle order.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DrumForces {
    /// Per particle, the force of the evaluation (contacts, walls, gravity), N.
    pub forces: Vec<Vec3>,
    /// Per particle, the torque about its centre, N m.
    pub torques: Vec<Vec3>,
    /// Per listed pair, the tangential spring after the evaluation, m.
    pub pair_springs: Vec<Vec3>,
    /// Per particle, its tangential spring against the shell after the evaluation, m.
    pub wall_springs: Vec<Vec3>,
}

pub(super) fn vec3s(values: &[f64], per: usize, at: usize) -> Vec<Vec3> {
    values.chunks_exact(per).map(|c| Vec3::new(c[at], c[at + 1], c[at + 2])).collect()
}

/// A drum's state on the device: every buffer the kernels bind, and the bind group.
pub(super) struct DeviceDrum {
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) particles: wgpu::Buffer,
    pub(super) pair_springs: wgpu::Buffer,
    pub(super) wall_springs: wgpu::Buffer,
    pub(super) totals: wgpu::Buffer,
    pub(super) history: wgpu::Buffer,
    pub(super) images: wgpu::Buffer,
    pub(super) control: wgpu::Buffer,
    pub(super) group: wgpu::BindGroup,
    /// The shell's history slot and the slots per particle.
    pub(super) shell: (usize, usize),
    /// Bytes of device memory the buffers hold.
    pub(super) bytes: u64,
}

impl GpuDevice {
    /// Uploads `sim`'s state, pair list, histories and, when it is AB3 at full order, its
    /// ring (`ring`: the ring and its `newer` slot).
    pub(super) fn upload_drum<L: GpuLaw, E: Ends, I: Integrator>(
        &self,
        sim: &Simulation<L, Drum<E>, I>,
        ring: Option<(&[[Vec3; 6]], u8)>,
    ) -> Result<DeviceDrum> {
        let p = &sim.particles;
        let n = p.len();
        let model = &sim.model;
        let contacts = &sim.contacts;
        let nl = &contacts.neighbours;
        let (first, second) = (nl.first(), nl.second());
        let m = first.len();
        if m >= 1 << 31 || n >= u32::MAX as usize {
            return Err(self.error(format!("{n} particles and {m} pairs: at most 2^31 pairs on the device")));
        }
        let drum = &model.geometry;
        let shell = contacts.slot_of[Drum::<E>::SHELL.0 as usize] as usize;
        let slots = contacts.wall_slots;

        let mut state = Vec::with_capacity(n * PARTICLE);
        for i in 0..n {
            for v in [p.positions[i], p.velocities[i], p.angular_velocities[i]] {
                state.extend_from_slice(&[v.x, v.y, v.z]);
            }
            state.extend_from_slice(&[p.radii[i], p.masses[i]]);
        }
        let pairs: Vec<u32> = first.iter().zip(second).flat_map(|(&a, &b)| [a, b]).collect();
        // The incidence lists by a counting sort over the pairs in order.
        let mut start = vec![0u32; n + 1];
        for (&a, &b) in first.iter().zip(second) {
            start[a as usize + 1] += 1;
            start[b as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut entries = vec![0u32; 2 * m];
        let mut at = start.clone();
        for (q, (&a, &b)) in first.iter().zip(second).enumerate() {
            let q = q as u32;
            entries[at[a as usize] as usize] = q << 1;
            at[a as usize] += 1;
            entries[at[b as usize] as usize] = (q << 1) | 1;
            at[b as usize] += 1;
        }
        let mut incidence = start;
        incidence.extend_from_slice(&entries);
        let flat = |v: Vec3| [v.x, v.y, v.z];
        let springs: Vec<f64> = contacts.pair_history.iter().flat_map(|h| flat(L::spring(h))).collect();
        let wall_springs: Vec<f64> =
            (0..n).flat_map(|i| flat(L::spring(&contacts.wall_history[i * slots + shell]))).collect();
        let reference = nl.reference();
        let mut fixed = Vec::with_capacity(6 * n);
        for i in 0..n {
            let r = reference.map_or(Vec3::repeat(f64::INFINITY), |r| r[i]);
            fixed.extend_from_slice(&[r.x, r.y, r.z, p.inv_masses[i], p.inv_inertias[i], f64::from(p.species[i])]);
        }
        let (side, pair_table) = model.law.table();
        let (wall_side, wall_table) = model.wall_law.table();
        if wall_side != side {
            return Err(self.error(format!(
                "the wall law's table has side {wall_side}, the pair law's {side}: the kernels index both alike"
            )));
        }
        let table_bytes =
            |t: &[super::law::LawParams]| -> Vec<u8> { t.iter().flat_map(|l| l.bytes(sim.dt, 0)).collect() };
        let (ring, newer) = match ring {
            Some((h, newer)) => (h.iter().flat_map(|h| h.iter().flat_map(|v| flat(*v))).collect(), newer),
            None => (vec![0.0; 18 * n], 0),
        };

        let mut uniform = [0u8; DRUM_BYTES];
        let g = model.gravity;
        let skin = nl.skin();
        let floats = [
            drum.radius,
            drum.length,
            drum.omega,
            g.x,
            g.y,
            g.z,
            sim.dt,
            0.25 * skin * skin,
            model.max_overlap_fraction,
            1.0 / 12.0,
        ];
        for (k, x) in floats.iter().enumerate() {
            uniform[8 * k..8 * k + 8].copy_from_slice(&x.to_le_bytes());
        }
        let periodic = u32::from(drum.period().is_some());
        for (k, x) in [periodic, n as u32, m as u32, side].iter().enumerate() {
            uniform[80 + 4 * k..84 + 4 * k].copy_from_slice(&x.to_le_bytes());
        }

        use wgpu::BufferUsages as U;
        let f64s = buffers::f64_bytes;
        let pair_law = self.upload("pair laws", &table_bytes(&pair_table), U::STORAGE);
        let wall_law = self.upload("wall laws", &table_bytes(&wall_table), U::STORAGE);
        let drum_block = self.upload("drum", &uniform, U::UNIFORM);
        let particles = self.upload("particles", &f64s(&state), U::STORAGE);
        let pairs = self.upload("pairs", &buffers::u32_bytes(&pairs), U::STORAGE);
        let incidence = self.upload("incidence", &buffers::u32_bytes(&incidence), U::STORAGE);
        let pair_springs = self.upload("pair springs", &f64s(&springs), U::STORAGE);
        let results = self.upload("pair results", &vec![0u8; m * PAIR_RESULT * 8], U::STORAGE);
        let wall = self.upload("wall springs", &f64s(&wall_springs), U::STORAGE);
        let totals = self.upload("totals", &vec![0u8; n * 6 * 8], U::STORAGE);
        let fixed = self.upload("fixed", &f64s(&fixed), U::STORAGE);
        let history = self.upload("history", &f64s(&ring), U::STORAGE);
        let images: Vec<u8> = p.images.iter().flat_map(|k| k.to_le_bytes()).collect();
        let images = self.upload("images", &images, U::STORAGE);
        let displacement = self.upload("partial maxima", &vec![0u8; n.div_ceil(64) * 8], U::STORAGE);
        let control = self.upload("control", &buffers::u32_bytes(&[0, 0, 0, u32::from(newer)]), U::STORAGE);
        // Every buffer, in binding order: bound as one group, and counted.
        let held = [
            &pair_law,
            &wall_law,
            &drum_block,
            &particles,
            &pairs,
            &incidence,
            &pair_springs,
            &results,
            &wall,
            &totals,
            &fixed,
            &history,
            &images,
            &displacement,
            &control,
        ];
        let bytes = held.iter().map(|b| b.size()).sum();
        let group = self.bind(&self.drum.layout, &held);
        Ok(DeviceDrum {
            n,
            m,
            particles,
            pair_springs,
            wall_springs: wall,
            totals,
            history,
            images,
            control,
            group,
            shell: (shell, slots),
            bytes,
        })
    }

    /// Records `kernel` over `count` invocations into `encoder`, a pass of its own (so that
    /// the next dispatch sees its writes).
    pub(super) fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        kernel: &wgpu::ComputePipeline,
        group: &wgpu::BindGroup,
        count: usize,
    ) {
        if count == 0 {
            return;
        }
        let (x, y) = buffers::grid(&self.device, count);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: None });
        pass.set_pipeline(kernel);
        pass.set_bind_group(0, group, &[]);
        pass.dispatch_workgroups(x, y, 1);
    }

    /// The force pass the next step of `sim` evaluates (its state, pair list and histories
    /// as they are now), computed on the device without changing `sim`: a check of the
    /// device on a scene of one's own. On a driver that does not fuse multiply–add it is the
    /// CPU's bit for bit (the forces then equal [`Particles::forces`](crate::Particles)
    /// after a step that did not rebuild the pair list).
    ///
    /// ```no_run
    /// use drumdem::prelude::*;
    /// use drumdem::gpu::GpuDevice;
    ///
    /// let mut sim = SimulationBuilder::new()
    ///     .geometry(Drum::capped(0.03, 0.03, rpm(10.0)))
    ///     .fill(Fill::lattice(500))
    ///     .build()?;
    /// sim.run_steps(1000)?;
    /// let on_gpu = GpuDevice::new()?.drum_forces(&sim)?;
    /// sim.step()?; // the same evaluation on the CPU (unless the step rebuilt the list)
    /// assert_eq!(on_gpu.forces, sim.particles().forces);
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::Gpu`](crate::Error::Gpu) when a device operation fails or the list has 2^31
    /// pairs or more.
    pub fn drum_forces<L: GpuLaw, E: Ends, I: Integrator>(
        &self,
        sim: &Simulation<L, Drum<E>, I>,
    ) -> Result<DrumForces> {
        let scopes = self.scopes();
        let d = self.upload_drum(sim, None)?;
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("forces") });
        self.record(&mut encoder, &self.drum.pairs, &d.group, d.m);
        self.record(&mut encoder, &self.drum.gather, &d.group, d.n);
        let (n, m) = (d.n, d.m);
        let out =
            self.finish(encoder, &[(&d.totals, 48 * n), (&d.pair_springs, 24 * m), (&d.wall_springs, 24 * n)], scopes)?;
        let (totals, pair_out, wall_out) = (buffers::f64s(&out[0]), buffers::f64s(&out[1]), buffers::f64s(&out[2]));
        Ok(DrumForces {
            forces: vec3s(&totals, 6, 0),
            torques: vec3s(&totals, 6, 3),
            pair_springs: vec3s(&pair_out, 3, 0),
            wall_springs: vec3s(&wall_out, 3, 0),
        })
    }
}
