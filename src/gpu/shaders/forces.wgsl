// The force pass of a drum on the device (appended to law.wgsl): every listed pair's contact,
// then per particle the gather of its pairs in ascending pair order, the shell and the end
// plates in the geometry's order, and gravity: the CPU engine's order of every particle's sum
// (`src/engine/pass.rs`), so its bits. No float atomics: each sum has one writer.

struct Drum {
    radius: f64,
    length: f64,
    omega: f64,
    gravity_x: f64,
    gravity_y: f64,
    gravity_z: f64,
    // 1 for periodic ends, 0 for end plates.
    periodic: u32,
    particles: u32,
    pairs: u32,
}

@group(0) @binding(0) var<uniform> pair_law: Law;
@group(0) @binding(1) var<uniform> wall_law: Law;
@group(0) @binding(2) var<uniform> drum: Drum;
// Per particle, 11 f64: x (3), v (3), w (3), r, m.
@group(0) @binding(3) var<storage, read> particles: array<f64>;
// Per listed pair, its first and second particle.
@group(0) @binding(4) var<storage, read> pairs: array<u32>;
// The particles' pairs: particles + 1 starts, then per particle its pairs in ascending
// order, each as (pair << 1) | 1 where the particle is the pair's second.
@group(0) @binding(5) var<storage, read> incidence: array<u32>;
// Per pair, its spring (3 f64), advanced in place.
@group(0) @binding(6) var<storage, read_write> pair_springs: array<f64>;
// Per pair, 10 f64: the force on the first, the torques on the first and the second, 1 if
// the spheres touch (else 0).
@group(0) @binding(7) var<storage, read_write> pair_results: array<f64>;
// Per particle, its spring against the shell (3 f64), advanced in place.
@group(0) @binding(8) var<storage, read_write> wall_springs: array<f64>;
// Per particle, 6 f64: its force and torque.
@group(0) @binding(9) var<storage, read_write> totals: array<f64>;

fn particle3(i: u32, at: u32) -> vec3<f64> {
    let b = i * 11u + at;
    return vec3<f64>(particles[b], particles[b + 1u], particles[b + 2u]);
}

fn spring_at(buffer: u32, k: u32) -> vec3<f64> {
    if buffer == 0u {
        return vec3<f64>(pair_springs[3u * k], pair_springs[3u * k + 1u], pair_springs[3u * k + 2u]);
    }
    return vec3<f64>(wall_springs[3u * k], wall_springs[3u * k + 1u], wall_springs[3u * k + 2u]);
}

fn result3(q: u32, at: u32) -> vec3<f64> {
    let b = q * 10u + at;
    return vec3<f64>(pair_results[b], pair_results[b + 1u], pair_results[b + 2u]);
}

// The invocation's index over a grid of workgroups of 64 that may be two-dimensional.
fn index_of(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * 64u;
}

// One listed pair per invocation: its contact at the minimum image, the result for the
// gather, the spring advanced (reset when apart).
@compute @workgroup_size(64)
fn pair_forces(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let q = index_of(gid, groups);
    if q >= drum.pairs {
        return;
    }
    let i = pairs[2u * q];
    let j = pairs[2u * q + 1u];
    var d = particle3(i, 0u) - particle3(j, 0u);
    if drum.periodic != 0u {
        let l = drum.length;
        if d.z > f64(0.5) * l {
            d.z -= l;
        } else if d.z < f64(-0.5) * l {
            d.z += l;
        }
    }
    let r = pair_contact(pair_law, d, particles[i * 11u + 9u], particles[j * 11u + 9u], particles[i * 11u + 10u],
                         particles[j * 11u + 10u], particle3(i, 3u), particle3(j, 3u), particle3(i, 6u),
                         particle3(j, 6u), spring_at(0u, q));
    let b = q * 10u;
    pair_results[b] = r.force.x;
    pair_results[b + 1u] = r.force.y;
    pair_results[b + 2u] = r.force.z;
    pair_results[b + 3u] = r.torque_i.x;
    pair_results[b + 4u] = r.torque_i.y;
    pair_results[b + 5u] = r.torque_i.z;
    pair_results[b + 6u] = r.torque_j.x;
    pair_results[b + 7u] = r.torque_j.y;
    pair_results[b + 8u] = r.torque_j.z;
    pair_results[b + 9u] = select(f64(0.0), f64(1.0), r.touching);
    pair_springs[3u * q] = r.spring.x;
    pair_springs[3u * q + 1u] = r.spring.y;
    pair_springs[3u * q + 2u] = r.spring.z;
}

// A frictionless end plate's force on the sphere (its torque is zero).
fn plate(n: vec3<f64>, overlap: f64, r: f64, m: f64, v: vec3<f64>, w: vec3<f64>) -> WallResult {
    let zero = vec3<f64>(f64(0.0));
    return wall_contact(wall_law, n, overlap, zero, false, r, m, v, w, zero);
}

// One particle per invocation: its pairs' results in ascending pair order, the shell, the
// plates, gravity.
@compute @workgroup_size(64)
fn gather(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = index_of(gid, groups);
    if i >= drum.particles {
        return;
    }
    var f = vec3<f64>(f64(0.0));
    var t = vec3<f64>(f64(0.0));
    let end = incidence[i + 1u];
    for (var e = incidence[i]; e < end; e++) {
        let entry = incidence[drum.particles + 1u + e];
        let q = entry >> 1u;
        if pair_results[q * 10u + 9u] == f64(0.0) {
            continue;
        }
        if (entry & 1u) == 0u {
            f += result3(q, 0u);
            t += result3(q, 3u);
        } else {
            f -= result3(q, 0u);
            t += result3(q, 6u);
        }
    }
    let x = particle3(i, 0u);
    let v = particle3(i, 3u);
    let w = particle3(i, 6u);
    let r = particles[i * 11u + 9u];
    let m = particles[i * 11u + 10u];
    // The shell (`Drum::wall_contacts`).
    let big_r = drum.radius;
    let rho2 = x.x * x.x + x.y * x.y;
    let reach = big_r - r;
    var spring = vec3<f64>(f64(0.0));
    if rho2 > reach * reach || reach <= f64(0.0) {
        let rho = sqrt(rho2);
        let overlap = rho + r - big_r;
        if overlap > f64(0.0) {
            var ex = f64(1.0);
            var ey = f64(0.0);
            if rho > f64(0.0) {
                ex = x.x / rho;
                ey = x.y / rho;
            }
            let px = big_r * ex;
            let py = big_r * ey;
            let normal = vec3<f64>(-ex, -ey, f64(0.0));
            let wall_velocity = vec3<f64>(-drum.omega * py, drum.omega * px, f64(0.0));
            let c = wall_contact(wall_law, normal, overlap, wall_velocity, true, r, m, v, w, spring_at(1u, i));
            f += c.force;
            t += c.torque;
            spring = c.spring;
        }
    }
    wall_springs[3u * i] = spring.x;
    wall_springs[3u * i + 1u] = spring.y;
    wall_springs[3u * i + 2u] = spring.z;
    // The end plates, low then high.
    if drum.periodic == 0u {
        let low = r - x.z;
        if low > f64(0.0) {
            let c = plate(vec3<f64>(f64(0.0), f64(0.0), f64(1.0)), low, r, m, v, w);
            f += c.force;
            t += c.torque;
        }
        let high = x.z + r - drum.length;
        if high > f64(0.0) {
            let c = plate(vec3<f64>(f64(0.0), f64(0.0), f64(-1.0)), high, r, m, v, w);
            f += c.force;
            t += c.torque;
        }
    }
    f += vec3<f64>(drum.gravity_x, drum.gravity_y, drum.gravity_z) * m;
    let b = i * 6u;
    totals[b] = f.x;
    totals[b + 1u] = f.y;
    totals[b + 2u] = f.z;
    totals[b + 3u] = t.x;
    totals[b + 4u] = t.y;
    totals[b + 5u] = t.z;
}
