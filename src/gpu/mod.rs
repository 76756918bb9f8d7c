//! The GPU backend (feature `gpu`): wgpu over Vulkan, compute shaders in WGSL, in **f64**.
//!
//! This first part of the backend holds the device and the single-contact kernels: the
//! pair and wall kernels of the paper's linear law and of Hertz–Mindlin (every Coulomb form,
//! both spring updates, see [`GpuLaw`]), evaluated for many contacts at once by
//! [`GpuDevice::evaluate_pairs`] and [`GpuDevice::evaluate_walls`], the device twins of
//! [`evaluate_pair`](crate::contact::evaluate_pair) and
//! [`evaluate_wall`](crate::contact::evaluate_wall). The shaders repeat the CPU's arithmetic
//! operation by operation, so a driver that does not fuse a multiply and an add into one
//! (Mesa's lavapipe does not) gives the CPU's bits; `tests/gpu.rs` checks that bitwise. The
//! whole step on the device is the next part (`docs/gpu.md`).
//!
//! The backend needs an adapter with `SHADER_F64`; one without is refused with
//! [`Error::Gpu`] naming it, never run in f32.
//!
//! ```no_run
//! use drumdem::contact::{Body, LinearSpringDashpot, evaluate_pair};
//! use drumdem::gpu::GpuDevice;
//! use drumdem::vec3;
//!
//! let gpu = GpuDevice::new()?;
//! let law = LinearSpringDashpot::table1();
//! // Two 1 mm spheres of 10 mg, 10 µm into each other, closing at 0.2 m/s, one spinning.
//! let a = Body::new(vec3(0.0, 0.0, 0.0), vec3(0.1, 0.0, 0.0), vec3(0.0, 0.0, 3.0), 1e-3, 1e-5);
//! let b = Body::new(vec3(1.99e-3, 0.0, 0.0), vec3(-0.1, 0.0, 0.0), vec3(0.0, 0.0, 0.0), 1e-3, 1e-5);
//! let mut springs = vec![drumdem::Vec3::zeros()];
//! let on_gpu = gpu.evaluate_pairs(&law, &[(a, b)], &mut springs, 1e-5)?;
//! let mut spring = drumdem::Vec3::zeros();
//! let on_cpu = evaluate_pair(&law, &a, &b, &mut spring, 1e-5);
//! assert_eq!(on_gpu[0].force_i, on_cpu.force_i); // bitwise on a driver that does not fuse
//! # Ok::<(), drumdem::Error>(())
//! ```

mod buffers;
mod contacts;
mod drum;
mod law;
mod step;
#[cfg(test)]
mod tests;

pub use drum::DrumForces;
pub use law::GpuLaw;
#[doc(hidden)]
pub use law::LawParams;
pub use step::GpuRun;

use crate::error::{Error, Result};

/// A GPU with f64 compute: the wgpu device and queue, and the contact kernels compiled for
/// it.
pub struct GpuDevice {
    device: wgpu::Device,
    queue: wgpu::Queue,
    name: String,
    kernels: contacts::Kernels,
    drum: drum::DrumKernels,
}

impl std::fmt::Debug for GpuDevice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuDevice").field("adapter", &self.name).finish_non_exhaustive()
    }
}

impl GpuDevice {
    /// The first Vulkan adapter (a discrete GPU before an integrated one, before a CPU
    /// driver such as lavapipe), with the kernels compiled for it.
    ///
    /// # Errors
    /// [`Error::Gpu`] when no Vulkan adapter is found (no loader, no driver), when the adapter
    /// lacks `SHADER_F64`, or when the device or a kernel cannot be created; the message
    /// names the adapter.
    pub fn new() -> Result<Self> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        };
        let adapter = pollster::block_on(instance.request_adapter(&options)).map_err(|e| Error::Gpu {
            adapter: "none".into(),
            reason: format!(
                "no Vulkan adapter ({e}); install a Vulkan loader and driver (Debian: libvulkan1, and \
                 mesa-vulkan-drivers for the CPU driver lavapipe)"
            ),
        })?;
        let info = adapter.get_info();
        let name = format!("{} ({:?}, {})", info.name, info.device_type, info.driver);
        if !adapter.features().contains(wgpu::Features::SHADER_F64) {
            return Err(Error::Gpu {
                adapter: name,
                reason: "the adapter has no f64 in shaders (SHADER_F64); drumdem runs on the GPU only in f64".into(),
            });
        }
        let limits = adapter.limits();
        // The drum's step binds 14 storage buffers (WebGPU's default allows 8).
        if limits.max_storage_buffers_per_shader_stage < 14 {
            return Err(Error::Gpu {
                adapter: name,
                reason: format!(
                    "the adapter binds {} storage buffers per shader stage; the drum's step needs 14",
                    limits.max_storage_buffers_per_shader_stage
                ),
            });
        }
        let descriptor = wgpu::DeviceDescriptor {
            label: Some("drumdem"),
            required_features: wgpu::Features::SHADER_F64,
            required_limits: wgpu::Limits {
                max_storage_buffer_binding_size: limits.max_storage_buffer_binding_size,
                max_buffer_size: limits.max_buffer_size,
                max_storage_buffers_per_shader_stage: limits.max_storage_buffers_per_shader_stage,
                ..wgpu::Limits::default()
            },
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&descriptor))
            .map_err(|e| Error::Gpu { adapter: name.clone(), reason: format!("cannot open the device: {e}") })?;
        let compiled = |reason| Error::Gpu { adapter: name.clone(), reason };
        let kernels = contacts::Kernels::new(&device).map_err(compiled)?;
        let drum = drum::DrumKernels::new(&device).map_err(compiled)?;
        Ok(GpuDevice { device, queue, name, kernels, drum })
    }

    /// The adapter's name, device type and driver, as the errors name it.
    pub fn adapter(&self) -> &str {
        &self.name
    }

    /// The error of a failed device operation, naming the adapter.
    fn error(&self, reason: impl Into<String>) -> Error {
        Error::Gpu { adapter: self.name.clone(), reason: reason.into() }
    }
}
