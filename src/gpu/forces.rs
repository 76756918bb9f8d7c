//! The force pass of a drum on the device: every listed pair, then per particle the gather
//! of its pairs in ascending pair order, the shell and end plates, gravity
//! (`shaders/forces.wgsl`). It reads a CPU simulation's state and pair list as they stand
//! before a step, and gives the forces that step's evaluation gives, bit for bit where the
//! driver does not fuse multiply–add.

use super::GpuDevice;
use super::buffers::{self, Binding};
use super::law::GpuLaw;
use crate::error::Result;
use crate::geometry::{Drum, Ends, Geometry};
use crate::integrator::Integrator;
use crate::math::Vec3;
use crate::simulation::Simulation;

const SOURCE: &str = concat!(include_str!("shaders/law.wgsl"), include_str!("shaders/forces.wgsl"));

/// f64 per particle of the state buffer (x, v, w, r, m) and of the totals (f, t).
const PARTICLE: usize = 11;
/// f64 per pair of the results the gather reads.
const PAIR_RESULT: usize = 10;

/// The force pass's kernels.
pub(super) struct ForceKernels {
    layout: wgpu::BindGroupLayout,
    pairs: wgpu::ComputePipeline,
    gather: wgpu::ComputePipeline,
}

impl ForceKernels {
    pub(super) fn new(device: &wgpu::Device) -> std::result::Result<Self, String> {
        use Binding::*;
        let bindings = [Uniform, Uniform, Uniform, Read, Read, Read, ReadWrite, ReadWrite, ReadWrite, ReadWrite];
        let (layout, mut kernels) =
            buffers::pipelines(device, "force-pass kernels", SOURCE, &bindings, &["pair_forces", "gather"])?;
        let gather = kernels.pop().expect("two kernels");
        let pairs = kernels.pop().expect("two kernels");
        Ok(ForceKernels { layout, pairs, gather })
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

fn vec3s(values: &[f64], per: usize, at: usize) -> Vec<Vec3> {
    values.chunks_exact(per).map(|c| Vec3::new(c[at], c[at + 1], c[at + 2])).collect()
}

impl GpuDevice {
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
        let shell_slot = contacts.slot_of[Drum::<E>::SHELL.0 as usize] as usize;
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
        let springs: Vec<f64> = contacts
            .pair_history
            .iter()
            .flat_map(|h| {
                let s = L::spring(h);
                [s.x, s.y, s.z]
            })
            .collect();
        let wall_springs: Vec<f64> = (0..n)
            .flat_map(|i| {
                let s = L::spring(&contacts.wall_history[i * slots + shell_slot]);
                [s.x, s.y, s.z]
            })
            .collect();

        let mut uniform = [0u8; 64];
        let g = model.gravity;
        for (k, x) in [drum.radius, drum.length, drum.omega, g.x, g.y, g.z].iter().enumerate() {
            uniform[8 * k..8 * k + 8].copy_from_slice(&x.to_le_bytes());
        }
        let periodic = u32::from(drum.period().is_some());
        for (k, x) in [periodic, n as u32, m as u32].iter().enumerate() {
            uniform[48 + 4 * k..52 + 4 * k].copy_from_slice(&x.to_le_bytes());
        }

        let scopes = self.scopes();
        use wgpu::BufferUsages as U;
        let dt = sim.dt;
        let pair_law = self.upload("pair law", &model.law.params().bytes(dt, m as u32), U::UNIFORM);
        let wall_law = self.upload("wall law", &model.wall_law.params().bytes(dt, n as u32), U::UNIFORM);
        let drum_block = self.upload("drum", &uniform, U::UNIFORM);
        let state = self.upload("particles", &buffers::f64_bytes(&state), U::STORAGE);
        let pairs = self.upload("pairs", &buffers::u32_bytes(&pairs), U::STORAGE);
        let incidence = self.upload("incidence", &buffers::u32_bytes(&incidence), U::STORAGE);
        let pair_springs = self.upload("pair springs", &buffers::f64_bytes(&springs), U::STORAGE);
        let results = self.upload("pair results", &vec![0u8; m * PAIR_RESULT * 8], U::STORAGE);
        let wall = self.upload("wall springs", &buffers::f64_bytes(&wall_springs), U::STORAGE);
        let totals = self.upload("totals", &vec![0u8; n * 6 * 8], U::STORAGE);
        let group = self.bind(
            &self.forces.layout,
            &[&pair_law, &wall_law, &drum_block, &state, &pairs, &incidence, &pair_springs, &results, &wall, &totals],
        );
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("forces") });
        for (kernel, count) in [(&self.forces.pairs, m), (&self.forces.gather, n)] {
            if count == 0 {
                continue;
            }
            let (x, y) = buffers::grid(&self.device, count);
            let mut pass =
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: None });
            pass.set_pipeline(kernel);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(x, y, 1);
        }
        let mut out = self.finish(encoder, &[(&totals, 6 * n), (&pair_springs, 3 * m), (&wall, 3 * n)], scopes)?;
        let wall_out = out.pop().expect("three buffers");
        let pair_out = out.pop().expect("three buffers");
        let totals = out.pop().expect("three buffers");
        Ok(DrumForces {
            forces: vec3s(&totals, 6, 0),
            torques: vec3s(&totals, 6, 3),
            pair_springs: vec3s(&pair_out, 3, 0),
            wall_springs: vec3s(&wall_out, 3, 0),
        })
    }
}
