// A drum's step on the device (appended to law.wgsl). `pair_forces`: every listed pair's
// contact. `gather` / `gather_update`: per particle the gather of its pairs in ascending pair
// order, the shell and the end plates in the geometry's order, and gravity (the CPU engine's
// order of every particle's sum, `src/engine/pass.rs`, so its bits; no float atomics: each
// sum has one writer), then for `gather_update` the AB3 update, the periodic wrap and the
// displacement since the list was built. `finish_step`: the largest displacement, whether the
// next step needs a new list (then every later dispatch of the submission does nothing), the
// AB3 ring's slot. A contact deeper than the guard allows or a non-finite state raises
// `trouble` and stops the submission likewise; the host then replays it on the CPU, which
// names the culprit.

struct Drum {
    radius: f64,
    length: f64,
    omega: f64,
    gravity_x: f64,
    gravity_y: f64,
    gravity_z: f64,
    dt: f64,
    // A new list is due above this squared displacement (0.25 skin^2), m^2.
    rebuild_above: f64,
    // The overlap guard's fraction of a radius.
    max_overlap: f64,
    // 1/12, AB3's divisor, from the host.
    twelfth: f64,
    // 1 for periodic ends, 0 for end plates.
    periodic: u32,
    particles: u32,
    pairs: u32,
    // The side of the law tables (species + 1; 1 for one law).
    law_side: u32,
}

// The laws by species pair, row-major, the walls' row and column last (`PairTable`).
@group(0) @binding(0) var<storage, read> pair_laws: array<Law>;
@group(0) @binding(1) var<storage, read> wall_laws: array<Law>;
@group(0) @binding(2) var<uniform> drum: Drum;
// Per particle, 11 f64: x (3), v (3), w (3), r, m.
@group(0) @binding(3) var<storage, read_write> particles: array<f64>;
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
// Per particle, 6 f64: its position when the list was built (unwrapped), 1/m, 1/I, species.
@group(0) @binding(10) var<storage, read> fixed: array<f64>;
// Per particle, AB3's ring (18 f64): a, a, v, v, alpha, alpha; slot `newer` of each pair holds
// step n-1.
@group(0) @binding(11) var<storage, read_write> history: array<f64>;
// Per particle, its periodic image count.
@group(0) @binding(12) var<storage, read_write> images: array<i32>;
// Per workgroup of `gather_update`, its particles' largest squared displacement since the
// list was built, m^2 (the first level of the reduction `finish_step` ends).
@group(0) @binding(13) var<storage, read_write> partial: array<f64>;
// 0: a new list is due (stop); 1: trouble (stop); 2: steps done; 3: AB3's newer slot.
@group(0) @binding(14) var<storage, read_write> control: array<atomic<u32>, 4>;

fn stopped() -> bool {
    return atomicLoad(&control[0]) != 0u || atomicLoad(&control[1]) != 0u;
}

fn trouble() {
    atomicOr(&control[1], 1u);
}

// `contact::table::entry_index`: species beyond the table (the walls) read its last row.
fn law_index(a: u32, b: u32) -> u32 {
    let n = drum.law_side - 1u;
    return min(a, n) * drum.law_side + min(b, n);
}

fn species_of(i: u32) -> u32 {
    return u32(fixed[i * 6u + 5u]);
}

// The walls' species (`Kinematics::WALL_SPECIES`).
const WALL_SPECIES: u32 = 65535u;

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
    if q >= drum.pairs || stopped() {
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
    let r = pair_contact(pair_laws[law_index(species_of(i), species_of(j))], d, particles[i * 11u + 9u], particles[j * 11u + 9u], particles[i * 11u + 10u],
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
    let ri = particles[i * 11u + 9u];
    let rj = particles[j * 11u + 9u];
    if r.touching && (r.overlap > drum.max_overlap * ri || r.overlap > drum.max_overlap * rj) {
        trouble();
    }
    pair_springs[3u * q] = r.spring.x;
    pair_springs[3u * q + 1u] = r.spring.y;
    pair_springs[3u * q + 2u] = r.spring.z;
}

// A frictionless end plate's force on the sphere (its torque is zero).
fn plate(law: Law, n: vec3<f64>, overlap: f64, r: f64, m: f64, v: vec3<f64>, w: vec3<f64>) -> WallResult {
    let zero = vec3<f64>(f64(0.0));
    return wall_contact(law, n, overlap, zero, false, r, m, v, w, zero);
}

struct Totals {
    force: vec3<f64>,
    torque: vec3<f64>,
}

// Particle i's pairs' results in ascending pair order, the shell (its spring advanced), the
// plates, gravity.
fn totals_of(i: u32) -> Totals {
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
    let wall_law = wall_laws[law_index(species_of(i), WALL_SPECIES)];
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
            if overlap > drum.max_overlap * r {
                trouble();
            }
        }
    }
    wall_springs[3u * i] = spring.x;
    wall_springs[3u * i + 1u] = spring.y;
    wall_springs[3u * i + 2u] = spring.z;
    // The end plates, low then high.
    if drum.periodic == 0u {
        let low = r - x.z;
        if low > f64(0.0) {
            if low > drum.max_overlap * r {
                trouble();
            }
            let c = plate(wall_law, vec3<f64>(f64(0.0), f64(0.0), f64(1.0)), low, r, m, v, w);
            f += c.force;
            t += c.torque;
        }
        let high = x.z + r - drum.length;
        if high > f64(0.0) {
            if high > drum.max_overlap * r {
                trouble();
            }
            let c = plate(wall_law, vec3<f64>(f64(0.0), f64(0.0), f64(-1.0)), high, r, m, v, w);
            f += c.force;
            t += c.torque;
        }
    }
    f += vec3<f64>(drum.gravity_x, drum.gravity_y, drum.gravity_z) * m;
    return Totals(f, t);
}

fn store_totals(i: u32, s: Totals) {
    let b = i * 6u;
    totals[b] = s.force.x;
    totals[b + 1u] = s.force.y;
    totals[b + 2u] = s.force.z;
    totals[b + 3u] = s.torque.x;
    totals[b + 4u] = s.torque.y;
    totals[b + 5u] = s.torque.z;
}

// One particle per invocation: its force and torque (the force pass alone).
@compute @workgroup_size(64)
fn gather(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = index_of(gid, groups);
    if i >= drum.particles || stopped() {
        return;
    }
    store_totals(i, totals_of(i));
}

fn hist(i: u32, k: u32) -> vec3<f64> {
    let b = i * 18u + 3u * k;
    return vec3<f64>(history[b], history[b + 1u], history[b + 2u]);
}

fn set_hist(i: u32, k: u32, v: vec3<f64>) {
    let b = i * 18u + 3u * k;
    history[b] = v.x;
    history[b + 1u] = v.y;
    history[b + 2u] = v.z;
}

// AB3 at full order (`integrator::ab`, level 2).
fn ab3(f0: vec3<f64>, f1: vec3<f64>, f2: vec3<f64>) -> vec3<f64> {
    return (f0 * f64(23.0) - f1 * f64(16.0) + f2 * f64(5.0)) * drum.twelfth;
}

struct Wrapped {
    z: f64,
    image: i32,
    ok: bool,
}

// `geometry::drum::wrap_checked`: z into [0, L), the image count advanced; not ok (z NaN)
// where the count would leave i32 or z is not finite.
fn wrap(z: f64, image: i32) -> Wrapped {
    let l = drum.length;
    if z >= f64(0.0) && z < l {
        return Wrapped(z, image, true);
    }
    let k = floor(z / l);
    if !(k >= f64(-2147483648.0) && k <= f64(2147483647.0)) {
        return Wrapped(z, image, false);
    }
    var w = z - k * l;
    var ki = i32(k);
    if w >= l {
        if ki == 2147483647 {
            return Wrapped(z, image, false);
        }
        w -= l;
        ki += 1;
    }
    if (ki > 0 && image > 2147483647 - ki) || (ki < 0 && image < -2147483647 - 1 - ki) {
        return Wrapped(z, image, false);
    }
    return Wrapped(w, image + ki, true);
}

var<workgroup> largest: array<f64, 64>;

// The largest of the workgroup's 64 values `d` (invocation `t` gives its own), the same for
// every invocation; called by every invocation of the workgroup (it holds barriers).
fn workgroup_largest(t: u32, d: f64) -> f64 {
    largest[t] = d;
    workgroupBarrier();
    for (var half = 32u; half > 0u; half >>= 1u) {
        if t < half {
            let other = largest[t + half];
            largest[t] = select(largest[t], other, other > largest[t]);
        }
        workgroupBarrier();
    }
    return largest[0];
}

// One particle per invocation: its force and torque, then AB3's update (the CPU's
// `ab3_update` at full order), the wrap, the displacement since the build; the workgroup's
// largest displacement into `partial`.
@compute @workgroup_size(64)
fn gather_update(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
                 @builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) t: u32) {
    let i = index_of(gid, groups);
    var d = f64(0.0);
    if i < drum.particles && !stopped() {
        d = update_particle(i);
    }
    let m = workgroup_largest(t, d);
    let block = wid.x + wid.y * groups.x;
    if t == 0u && block < (drum.particles + 63u) / 64u {
        partial[block] = m;
    }
}

// Particle i's step: its totals, AB3, the wrap; returns its squared displacement since the
// build.
fn update_particle(i: u32) -> f64 {
    let s = totals_of(i);
    store_totals(i, s);
    let p1 = atomicLoad(&control[3]);
    let p2 = 1u - p1;
    let fb = i * 6u;
    let a = s.force * fixed[fb + 3u];
    let alpha = s.torque * fixed[fb + 4u];
    var x = particle3(i, 0u);
    var v = particle3(i, 3u);
    var w = particle3(i, 6u);
    let dx = ab3(v, hist(i, 2u + p1), hist(i, 2u + p2));
    let dv = ab3(a, hist(i, p1), hist(i, p2));
    let dw = ab3(alpha, hist(i, 4u + p1), hist(i, 4u + p2));
    set_hist(i, p2, a);
    set_hist(i, 2u + p2, v);
    set_hist(i, 4u + p2, alpha);
    let dt = drum.dt;
    x += dx * dt;
    v += dv * dt;
    w += dw * dt;
    // `integrator::finite_sum`: 0 for a finite state, NaN otherwise.
    let finite = ((x.x + x.y + x.z) + (v.x + v.y + v.z) + (w.x + w.y + w.z)) * f64(0.0);
    var image = images[i];
    if drum.periodic != 0u {
        let wrapped = wrap(x.z, image);
        if !wrapped.ok {
            trouble();
        }
        x.z = wrapped.z;
        image = wrapped.image;
    }
    if !(finite == f64(0.0)) || !(abs(x.z) <= f64(1.7976931348623157e308)) {
        trouble();
    }
    let b = i * 11u;
    particles[b] = x.x;
    particles[b + 1u] = x.y;
    particles[b + 2u] = x.z;
    particles[b + 3u] = v.x;
    particles[b + 4u] = v.y;
    particles[b + 5u] = v.z;
    particles[b + 6u] = w.x;
    particles[b + 7u] = w.y;
    particles[b + 8u] = w.z;
    images[i] = image;
    var period = f64(0.0);
    if drum.periodic != 0u {
        period = drum.length;
    }
    let u = vec3<f64>(x.x, x.y, x.z + f64(image) * period);
    let reference = vec3<f64>(fixed[fb], fixed[fb + 1u], fixed[fb + 2u]);
    let e = u - reference;
    return dot3(e, e);
}

// One workgroup: the largest displacement over the workgroups' maxima (a maximum, so in any
// order the same), whether the next step needs a new list, the step count and AB3's slot.
@compute @workgroup_size(64)
fn finish_step(@builtin(local_invocation_index) t: u32) {
    let stop = stopped();
    var m = f64(0.0);
    if !stop {
        for (var k = t; k < (drum.particles + 63u) / 64u; k += 64u) {
            let d = partial[k];
            m = select(m, d, d > m);
        }
    }
    let most = workgroup_largest(t, m);
    if t == 0u && !stop {
        atomicAdd(&control[2], 1u);
        let newer = atomicLoad(&control[3]);
        atomicStore(&control[3], 1u - newer);
        if most > drum.rebuild_above {
            atomicStore(&control[0], 1u);
        }
    }
}
