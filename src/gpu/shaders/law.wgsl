// The contact arithmetic of drumdem's GPU backend, in f64, shared by its kernels (the
// modules are this file followed by an entry file: contacts.wgsl, forces.wgsl). It repeats the arithmetic of `src/contact/kernel.rs`,
// `normal.rs` and `tangential.rs` operation by operation (the CPU's own order of every sum and
// product; no builtin `dot`, `cross` or `min`, whose order or NaN rule the driver chooses), so
// that a driver that does not fuse a multiply and an add gives the CPU's bits.
//
// Parameters that are constant for a law are formed on the host by the same expressions the
// CPU evaluates (see `LawParams` in `src/gpu/law.rs`); the shader only finishes them.

enable wgpu_f64;

struct Law {
    // Linear normal: k_n, (2 eta_n) sqrt(k_n), 2 eta_n.  Hertz normal: 4/3 E*, damping, 2 E*.
    n0: f64,
    n1: f64,
    n2: f64,
    // Constant spring: k_t, (2 eta_t) sqrt(k_t).  Mindlin spring: 8 G*, damping.
    t0: f64,
    t1: f64,
    mu: f64,
    dt: f64,
    // 1 / r of a wall: 1/inf = 0, from the host, so that the compiler cannot fold
    // 1 / (1/r + 0) into r (lavapipe does, which the CPU's R* is not always).
    wall_inverse_radius: f64,
    // 0 linear, 1 Hertz.
    normal: u32,
    // 0 constant, 1 Mindlin.
    stiffness: u32,
    // 0 truncate the spring, 1 on the cone, 2 the spring alone.
    form: u32,
    // bit 0: bound by the elastic normal force; bit 1: midpoint spring update.
    flags: u32,
    count: u32,
}

fn dot3(a: vec3<f64>, b: vec3<f64>) -> f64 {
    return (a.x * b.x + a.y * b.y) + a.z * b.z;
}

fn cross3(a: vec3<f64>, b: vec3<f64>) -> vec3<f64> {
    return vec3<f64>(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

// min(q, 1) as Rust's f64::min: 1 when q is NaN.
fn at_most_one(q: f64) -> f64 {
    return select(f64(1.0), q, q < f64(1.0));
}

// max(x, 0) as Rust's f64::max for a non-zero or NaN x: 0 when x is NaN.
fn at_least_zero(x: f64) -> f64 {
    return select(f64(0.0), x, x > f64(0.0));
}

// `project_spring`: the spring rotated into the plane normal to n, its length kept.
fn project_spring(spring: vec3<f64>, n: vec3<f64>) -> vec3<f64> {
    let p = spring - n * dot3(spring, n);
    let p2 = dot3(p, p);
    if p2 > f64(0.0) {
        return p * sqrt(dot3(spring, spring) / p2);
    }
    return vec3<f64>(f64(0.0));
}

struct Normal {
    total: f64,
    elastic: f64,
}

// The normal part's force of a touching contact: overlap `delta`, normal velocity `vn`,
// effective mass `m`, effective radius `rs`.
fn normal_force(law: Law, delta: f64, vn: f64, m: f64, rs: f64) -> Normal {
    if law.normal == 0u {
        let elastic = law.n0 * delta;
        let cn = law.n1 * sqrt(m);
        return Normal(at_least_zero(elastic - cn * vn), elastic);
    }
    let root = sqrt(rs * delta);
    let kn = law.n0 * root;
    let gamma_n = law.n1 * sqrt(law.n2 * root * m);
    let elastic = kn * delta;
    return Normal(at_least_zero(elastic - gamma_n * vn), elastic);
}

// The force of a frictionless contact (an end plate).
fn frictionless_force(law: Law, delta: f64, vn: f64, m: f64, rs: f64) -> f64 {
    if law.normal == 0u {
        let cn = law.n2 * sqrt(law.n0 * m);
        return at_least_zero(law.n0 * delta - cn * vn);
    }
    return normal_force(law, delta, vn, m, rs).total;
}

struct Tangential {
    force: vec3<f64>,
    spring: vec3<f64>,
}

// `HistorySpring::force`: the tangential force on body i and the advanced spring.
fn tangential_force(law: Law, n: vec3<f64>, v: vec3<f64>, delta: f64, m: f64, rs: f64, normal: Normal, spring0: vec3<f64>) -> Tangential {
    let vt = v - n * dot3(v, n);
    var kt: f64;
    var ct: f64;
    if law.stiffness == 0u {
        kt = law.t0;
        ct = law.t1 * sqrt(m);
    } else {
        kt = law.t0 * sqrt(rs * delta);
        ct = law.t1 * sqrt(kt * m);
    }
    let dt = law.dt;
    let midpoint = (law.flags & 2u) != 0u;
    var seen = dt;
    if midpoint {
        seen = f64(0.5) * dt;
    }
    let s = project_spring(spring0, n) + vt * seen;
    let ahead = s + vt * (dt - seen);
    var stuck = s;
    if midpoint {
        stuck = ahead;
    }
    var bound = normal.total;
    if (law.flags & 1u) != 0u {
        bound = normal.elastic;
    }
    let limit = law.mu * bound;
    if law.form == 2u {
        let spring_force = s * -kt;
        let f2 = dot3(spring_force, spring_force);
        let sliding = f2 > limit * limit;
        let capped = spring_force * at_most_one(limit / sqrt(f2));
        if sliding {
            return Tangential(capped, capped * (f64(-1.0) / kt));
        }
        return Tangential(spring_force - vt * ct, stuck);
    }
    let trial = -(s * kt + vt * ct);
    let t2 = dot3(trial, trial);
    let sliding = t2 > limit * limit;
    let ft = trial * at_most_one(limit / sqrt(t2));
    var on_cone = ft;
    if law.form == 1u {
        on_cone = ft + vt * ct;
    }
    if sliding {
        return Tangential(ft, on_cone * (f64(-1.0) / kt));
    }
    return Tangential(ft, stuck);
}

// A pair's contact: the force on i, the torques on i and j, the overlap, the advanced spring
// (reset when apart), whether the spheres touch.
struct PairResult {
    force: vec3<f64>,
    torque_i: vec3<f64>,
    torque_j: vec3<f64>,
    overlap: f64,
    spring: vec3<f64>,
    touching: bool,
}

// `contact::kernel::pair_kernel`: d = x_i - x_j (the minimum image), radii, masses,
// velocities, spins, the spring.
fn pair_contact(law: Law, d: vec3<f64>, ri: f64, rj: f64, mi: f64, mj: f64, vi: vec3<f64>, vj: vec3<f64>,
                wi: vec3<f64>, wj: vec3<f64>, spring0: vec3<f64>) -> PairResult {
    let sum = ri + rj;
    let d2 = dot3(d, d);
    let dist = sqrt(d2);
    let overlap = sum - dist;
    let zero = vec3<f64>(f64(0.0));
    if !(d2 < sum * sum) {
        return PairResult(zero, zero, zero, overlap, zero, false);
    }
    var n = vec3<f64>(f64(1.0), f64(0.0), f64(0.0));
    if dist > f64(0.0) {
        n = d * (f64(1.0) / dist);
    }
    let ai = ri - f64(0.5) * overlap;
    let aj = rj - f64(0.5) * overlap;
    let v = (vi - vj) - cross3(wi * ai + wj * aj, n);
    let m = mi * mj / (mi + mj);
    let rs = f64(1.0) / (f64(1.0) / ri + f64(1.0) / rj);
    let normal = normal_force(law, overlap, dot3(v, n), m, rs);
    let t = tangential_force(law, n, v, overlap, m, rs, normal, spring0);
    let f = n * normal.total + t.force;
    let nxf = cross3(n, f);
    return PairResult(f, nxf * -ai, nxf * -aj, overlap, t.spring, true);
}

// A wall contact's force and torque on the sphere and its advanced spring.
struct WallResult {
    force: vec3<f64>,
    torque: vec3<f64>,
    spring: vec3<f64>,
}

// `contact::kernel::wall_kernel`: the wall's normal into the sphere, the overlap, the wall's
// velocity at the contact, whether it is frictional; the sphere's radius, mass, velocity,
// spin and spring.
fn wall_contact(law: Law, n: vec3<f64>, overlap: f64, wall_velocity: vec3<f64>, frictional: bool, r: f64,
                mass: f64, v: vec3<f64>, w: vec3<f64>, spring0: vec3<f64>) -> WallResult {
    let a = r - f64(0.5) * overlap;
    let vrel = (v - wall_velocity) - cross3(w * a, n);
    // The wall's radius is infinite: R* = 1 / (1/r + 1/inf), as the CPU forms it.
    let rs = f64(1.0) / (f64(1.0) / r + law.wall_inverse_radius);
    let vn = dot3(vrel, n);
    if !frictional {
        return WallResult(n * frictionless_force(law, overlap, vn, mass, rs), vec3<f64>(f64(0.0)), spring0);
    }
    let normal = normal_force(law, overlap, vn, mass, rs);
    let t = tangential_force(law, n, vrel, overlap, mass, rs, normal, spring0);
    let f = n * normal.total + t.force;
    return WallResult(f, cross3(n, f) * -a, t.spring);
}
