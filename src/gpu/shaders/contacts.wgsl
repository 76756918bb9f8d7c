// The single-contact kernels (appended to law.wgsl): one sphere pair or one sphere against a
// wall per invocation, the device twins of `contact::evaluate_pair` and `evaluate_wall`.

@group(0) @binding(0) var<uniform> params: Law;
@group(0) @binding(1) var<storage, read> inputs: array<f64>;
@group(0) @binding(2) var<storage, read_write> outputs: array<f64>;

fn load3(base: u32) -> vec3<f64> {
    return vec3<f64>(inputs[base], inputs[base + 1u], inputs[base + 2u]);
}

fn store3(base: u32, v: vec3<f64>) {
    outputs[base] = v.x;
    outputs[base + 1u] = v.y;
    outputs[base + 2u] = v.z;
}

// One pair per invocation. Input (22 f64): d = x_i - x_j (3), r_i, r_j, m_i, m_j, v_i, v_j,
// w_i, w_j (3 each), the spring (3). Output (13 f64): the force on i, the torques on i and j
// (3 each), the overlap, the spring after the step (3); the forces zero and the spring reset
// when the spheres do not touch.
@compute @workgroup_size(64)
fn pairs(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = gid.x;
    if c >= params.count {
        return;
    }
    let b = c * 22u;
    let o = c * 13u;
    let r = pair_contact(params, load3(b), inputs[b + 3u], inputs[b + 4u], inputs[b + 5u], inputs[b + 6u], load3(b + 7u),
                         load3(b + 10u), load3(b + 13u), load3(b + 16u), load3(b + 19u));
    store3(o, r.force);
    store3(o + 3u, r.torque_i);
    store3(o + 6u, r.torque_j);
    outputs[o + 9u] = r.overlap;
    store3(o + 10u, r.spring);
}

// One wall contact per invocation. Input (19 f64): the normal from the wall into the sphere
// (3), the overlap, the wall's velocity at the contact (3), r, m, v, w (3 each), the spring
// (3), 1 for a frictional wall (else 0). Output (9 f64): the force and torque on the sphere,
// the spring after the step (3 each).
@compute @workgroup_size(64)
fn walls(@builtin(global_invocation_id) gid: vec3<u32>) {
    let c = gid.x;
    if c >= params.count {
        return;
    }
    let b = c * 19u;
    let o = c * 9u;
    let r = wall_contact(params, load3(b), inputs[b + 3u], load3(b + 4u), inputs[b + 18u] != f64(0.0), inputs[b + 7u],
                         inputs[b + 8u], load3(b + 9u), load3(b + 12u), load3(b + 15u));
    store3(o, r.force);
    store3(o + 3u, r.torque);
    store3(o + 6u, r.spring);
}
