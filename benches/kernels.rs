//! Criterion benches of the step's kernels: one contact evaluation, a batch of eight (the
//! form the force loop uses), a neighbour rebuild of the reference scene, and one integrator
//! update of 11 220 particles.

use criterion::{Criterion, criterion_group, criterion_main};
use drumdem::contact::evaluate_pair;
use drumdem::integrator::ForceField;
use drumdem::internals::{BatchForces, ContactBatch, LANES, contact_batch};
use drumdem::neighbour::NeighbourList;
use drumdem::prelude::*;
use std::hint::black_box;

fn contact(c: &mut Criterion) {
    let law = LinearSpringDashpot::table1();
    let a = Body::new(vec3(0.0, 0.0, 2.99e-3), vec3(0.01, 0.02, -0.1), vec3(3.0, -2.0, 1.0), 1.5e-3, 3.5e-5);
    let b = Body::new(Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), a.radius, a.mass);
    let mut h = vec3(1e-6, 0.0, 0.0);
    c.bench_function("contact/evaluate_pair", |bch| {
        bch.iter(|| evaluate_pair(black_box(&law), black_box(&a), black_box(&b), &mut h, 1e-5))
    });
    // Eight sliding contacts of slightly different overlap, as the force loop batches them.
    // Separation (0, 0, 2.99 mm − l µm): every lane overlaps.
    let batch = ContactBatch {
        d: [[0.0; LANES], [0.0; LANES], std::array::from_fn(|l| 2.99e-3 - 1e-6 * l as f64)],
        dv: [[0.01; LANES], [0.02; LANES], [-0.1; LANES]],
        wi: [[3.0; LANES], [-2.0; LANES], [1.0; LANES]],
        r: [[1.5e-3; LANES]; 2],
        m: [[3.5e-5; LANES]; 2],
        ..Default::default()
    };
    let mut hl = [vec3(1e-6, 0.0, 0.0); LANES];
    let mut out = BatchForces::default();
    // Every lane is a real contact (overlap > 0), as the force loop guarantees.
    contact_batch(&law, &batch, &mut hl.clone(), 1e-5, &mut out, LANES);
    assert!(out.overlap.iter().all(|&o| o > 0.0), "the bench's lanes overlap");
    c.bench_function("contact/contact_batch_8", |bch| {
        bch.iter(|| contact_batch(black_box(&law), black_box(&batch), &mut hl, 1e-5, &mut out, LANES))
    });
}

fn rebuild(c: &mut Criterion) {
    let sim = SimulationBuilder::table1(Drum::<Periodic>::table1()).threads(1).build().unwrap();
    let p = sim.particles();
    let x = p.positions().to_vec();
    let r = p.radii().to_vec();
    let g = *sim.geometry();
    let mut nl = NeighbourList::new(3e-4);
    let mut hist: Vec<Vec3> = Vec::new();
    c.bench_function("neighbour/rebuild_11220", |bch| bch.iter(|| nl.rebuild(&g, &x, &x, &r, &mut hist)));
}

struct NoForces;
impl ForceField for NoForces {
    fn compute(&mut self, _: &mut Particles, _: f64) -> drumdem::Result<()> {
        Ok(())
    }
}

fn integrate(c: &mut Criterion) {
    let sim = SimulationBuilder::table1(Drum::<Periodic>::table1()).threads(1).build().unwrap();
    let mut p = sim.particles().clone();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut ab3 = AdamsBashforth3::new();
    c.bench_function("integrator/ab3_11220", |bch| {
        bch.iter(|| pool.install(|| ab3.step(&mut p, &mut NoForces, 1e-9).unwrap()))
    });
}

criterion_group!(benches, contact, rebuild, integrate);
criterion_main!(benches);
