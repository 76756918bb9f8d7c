// The batched kernels and their vector copies give the single-contact kernels' results
// bit for bit (`contact_batch` against `evaluate_pair`, `wall_batch` against
// `evaluate_wall`), for full and partial batches.

use super::{BatchForces, ContactBatch, LANES, WallBatch, contact_batch, wall_batch};
use crate::contact::adhesion::{BridgeState, LiquidBridge, Sjkr};
use crate::contact::{
    Body, Cdt, ContactLaw, ElasticPlasticRolling, Epsd, FrictionLimit, HertzMindlin, LinearSpringDashpot, Material,
    PairTable, TangentialUpdate, evaluate_pair, evaluate_wall,
};
use crate::geometry::{WallContact, WallId};
use crate::math::{Vec3, vec3};
use proptest::prelude::*;

fn v3(r: f64) -> impl Strategy<Value = Vec3> {
    (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| vec3(x, y, z))
}

/// Two touching (or nearly touching) spheres with random kinematics and history.
fn pair_state() -> impl Strategy<Value = (Body, Body, Vec3)> {
    (
        1.4e-3..1.6e-3f64,
        1.4e-3..1.6e-3f64,
        v3(1.0).prop_filter("direction", |d| d.norm() > 1e-3),
        -0.2e-3..0.1e-3f64,
        v3(0.5),
        v3(0.5),
        v3(300.0),
        v3(300.0),
        v3(2e-4),
        1.0e-5..6.0e-5f64,
        1.0e-5..6.0e-5f64,
    )
        .prop_map(|(ri, rj, dir, gap, vi, vj, wi, wj, hist, mi, mj)| {
            let n = dir.normalize();
            let xj = vec3(0.01, -0.02, 0.03);
            let xi = xj + n * (ri + rj + gap);
            (
                Body { position: xi, velocity: vi, angular_velocity: wi, radius: ri, mass: mi, species: 0 },
                Body { position: xj, velocity: vj, angular_velocity: wj, radius: rj, mass: mj, species: 0 },
                hist,
            )
        })
}

fn law() -> LinearSpringDashpot {
    LinearSpringDashpot::table1()
}

/// The batched kernels repeat the scalar kernels' arithmetic lane by lane (sharing the code
/// cost the native build 0.7–2.5 %, commit 8945408); this pins the twins together: a full batch of eight
/// contacts, and a partial one, give bit for bit what `evaluate_pair` and `evaluate_wall`
/// give for each contact, springs included.
#[test]
fn batched_kernels_match_the_scalar_kernels_bit_for_bit() {
    check_batches(law(), |h| h);
}

/// The soft glass of `peers/liggghts/props_hertz.in`, explicit tangential update.
fn glass(limit: FrictionLimit) -> HertzMindlin {
    let m = Material::new("soft glass", 5e6, 0.3, 0.6, 0.7);
    HertzMindlin::mixed(&m, &m).unwrap().with_tangential(TangentialUpdate::Explicit).with_friction_limit(limit)
}

/// A full batch runs the law that `ContactLaw::visit_fixed` hands out (its run-time choices
/// as constants), the single-contact kernels the law itself: bit for bit the same for every
/// law with such choices, each choice, and the wrappers that pass the visit through.
#[test]
fn the_fixed_visit_gives_the_laws_own_bits() {
    for limit in [FrictionLimit::Total, FrictionLimit::SpringOnly] {
        check_batches(glass(limit), |h| h);
        check_batches(glass(limit).composed(), |h| (h, (), ()));
        check_batches(glass(limit).composed().with_rolling(Cdt::new(0.1)), |h| (h, (), ()));
        check_batches(glass(limit).composed().with_rolling(Epsd::epsd2(0.1)), |h| (h, h * 1e-6, ()));
        check_batches(ElasticPlasticRolling::epsd2(glass(limit), 0.1), |h| (h, h * 1e-6));
        let damped = ElasticPlasticRolling::new(glass(limit), 0.1).with_damping_ratio(0.3);
        check_batches(damped, |h| (h, h * -1e-6));
    }
    // Pair tables: fixed (entries sharing the choice, three species), and as they are (a
    // mixed table, one too large to copy).
    let glasses = |n: usize| -> Vec<Material> {
        (0..n).map(|k| Material::new("glass", 5e6 * (1.0 + k as f64), 0.3, 0.6 - 0.1 * k as f64, 0.7)).collect()
    };
    let wall = Material::new("steel", 2e8, 0.3, 0.8, 0.4);
    let explicit = TangentialUpdate::Explicit;
    for limit in [FrictionLimit::Total, FrictionLimit::SpringOnly] {
        let hm = |p: &Material, q: &Material| {
            Ok(HertzMindlin::mixed(p, q)?.with_tangential(explicit).with_friction_limit(limit))
        };
        check_batches(PairTable::from_species(&glasses(3), &wall, hm).unwrap(), |h| h);
        check_batches(PairTable::from_species(&glasses(5), &wall, hm).unwrap(), |h| h);
        let cdt = |p: &Material, q: &Material| Ok(hm(p, q)?.composed().with_rolling(Cdt::new(0.1)));
        check_batches(PairTable::from_species(&glasses(3), &wall, cdt).unwrap(), |h| (h, (), ()));
    }
    let mixed = PairTable::from_species(&glasses(3), &wall, HertzMindlin::mixed).unwrap().pair(
        0,
        2,
        glass(FrictionLimit::SpringOnly),
    );
    check_batches(mixed, |h| h);
    let on_cone = LinearSpringDashpot { cap: crate::contact::CoulombCap::TotalNormal, ..law() };
    check_batches(on_cone.composed(), |h| (h, (), ()));
    check_batches(law().composed(), |h| (h, (), ()));
}

/// The adhesion parts through the batches: the simplified JKR, and a liquid bridge with pairs
/// across a gap (formed or not, as the history says), under a rolling spring too.
#[test]
fn cohesive_laws_batch_bit_for_bit() {
    check_batches(law().composed().with_adhesion(Sjkr::new(2e5)), |h| (h, (), ()));
    let bridge = LiquidBridge::willet().liquid_bridge_volume(1e-12).surface_tension(0.072).contact_angle(0.3);
    check_batches(law().composed().with_adhesion(bridge), |h| (h, (), BridgeState::new(h.x > 0.0)));
    let rolling = glass(FrictionLimit::Total).composed().with_rolling(Epsd::epsd2(0.1)).with_adhesion(bridge);
    check_batches(rolling, |h| (h, h * 1e-6, BridgeState::new(h.y > 0.0)));
}

/// [`batched_kernels_match_the_scalar_kernels_bit_for_bit`] for `law`, whose history is made
/// from a random spring by `history`.
fn check_batches<L: ContactLaw>(law: L, history: impl Fn(Vec3) -> L::History)
where
    L::History: PartialEq + std::fmt::Debug,
{
    let law = || law.clone();
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let set = |a: &mut [[f64; LANES]; 3], l: usize, v: &Vec3| {
        for c in 0..3 {
            a[c][l] = v[c];
        }
    };
    let get = |a: &[[f64; LANES]; 3], l: usize| vec3(a[0][l], a[1][l], a[2][l]);
    let mut checked = 0;
    while checked < 64 {
        // Eight overlapping pairs (a batch holds only real contacts).
        let mut states = Vec::new();
        while states.len() < LANES {
            let (mut a, mut b, h) = pair_state().new_tree(&mut runner).unwrap().current();
            // Species 0..3 in every combination over the lanes (a pair table's entries).
            (a.species, b.species) = ((states.len() % 3) as u16, ((states.len() / 3 + checked) % 3) as u16);
            // A law with a reach also gets pairs across a gap within it.
            let d = a.position - b.position;
            let near = if L::HAS_REACH {
                crate::contact::kernel::within_reach(&d, a.radius, b.radius, law().reach())
            } else {
                d.norm() < a.radius + b.radius
            };
            if near {
                states.push((a, b, h));
            }
        }
        for used in [LANES, 5] {
            let mut batch = ContactBatch::default();
            let mut hl = [L::History::default(); LANES];
            for (l, (a, b, h)) in states.iter().enumerate() {
                set(&mut batch.d, l, &(a.position - b.position));
                set(&mut batch.dv, l, &(a.velocity - b.velocity));
                set(&mut batch.wi, l, &a.angular_velocity);
                set(&mut batch.wj, l, &b.angular_velocity);
                (batch.r[0][l], batch.r[1][l]) = (a.radius, b.radius);
                (batch.m[0][l], batch.m[1][l]) = (a.mass, b.mass);
                (batch.species[0][l], batch.species[1][l]) = (a.species, b.species);
                hl[l] = history(*h);
            }
            let mut out = BatchForces::default();
            contact_batch(&law(), &batch, &mut hl, 1e-5, &mut out, used);
            let mut wb = WallBatch::default();
            let mut whl = [L::History::default(); LANES];
            let walls: Vec<WallContact> = states
                .iter()
                .map(|(a, b, _)| {
                    let n = (a.position - b.position).normalize();
                    let overlap = a.radius + b.radius - (a.position - b.position).norm();
                    WallContact::new(WallId(0), n, overlap, b.velocity, true)
                })
                .collect();
            for (l, ((a, _, h), c)) in states.iter().zip(&walls).enumerate() {
                set(&mut wb.normal, l, &c.normal);
                set(&mut wb.wall_velocity, l, &c.wall_velocity);
                set(&mut wb.v, l, &a.velocity);
                set(&mut wb.w, l, &a.angular_velocity);
                (wb.overlap[l], wb.r[l], wb.m[l]) = (c.overlap, a.radius, a.mass);
                wb.species[l] = a.species;
                whl[l] = history(*h);
            }
            let (mut wf, mut wt) = ([[0.0; LANES]; 3], [[0.0; LANES]; 3]);
            wall_batch(&law(), &wb, &mut whl, 1e-5, &mut wf, &mut wt, used);
            for (l, ((a, b, h), c)) in states.iter().zip(&walls).enumerate().take(used) {
                let mut spring = history(*h);
                let f = evaluate_pair(&law(), a, b, &mut spring, 1e-5);
                assert_eq!(get(&out.force, l), f.force_i, "pair force, lane {l} of {used}");
                assert_eq!(get(&out.torque_i, l), f.torque_i, "torque on i, lane {l} of {used}");
                assert_eq!(get(&out.torque_j, l), f.torque_j, "torque on j, lane {l} of {used}");
                assert_eq!(out.overlap[l], f.overlap, "overlap, lane {l} of {used}");
                assert_eq!(hl[l], spring, "pair spring, lane {l} of {used}");
                let mut wspring = history(*h);
                let (ff, tt) = evaluate_wall(&law(), a, c, &mut wspring, 1e-5);
                assert_eq!((get(&wf, l), get(&wt, l)), (ff, tt), "wall force and torque, lane {l} of {used}");
                assert_eq!(whl[l], wspring, "wall spring, lane {l} of {used}");
            }
            // The kernels see only the used lanes: the springs of the others are untouched.
            for (l, (_, _, h)) in states.iter().enumerate().skip(used) {
                assert_eq!((hl[l], whl[l]), (history(*h), history(*h)), "unused lane {l} of {used} changed");
            }
        }
        checked += 1;
    }
}
