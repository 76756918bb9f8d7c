#!/usr/bin/env python3
"""The halo and latency model of docs/scaling.md: predicted strong and weak scaling of the
slab decomposition (drumdem::mpi) from the figures measured on this machine.

    python3 scripts/scaling_model.py --rate 2.7e6 --layer 251 --alpha 3e-6 --beta 2e9

--rate   particle-steps/s of one rank of one thread (measured: throughput, 1 rank)
--layer  particles in one cell layer of the reference drum's cross-section (measured: ghosts
         per interior slab / 2)
--alpha  latency of one exchange with a neighbour, s (measured: mpi_halo, 80 B)
--beta   bandwidth per rank, B/s (measured: mpi_halo, 40-80 kB)
--h      cell layer thickness, m (the grid of the reference drum: 3.4 mm)
--rebuild  seconds per owned particle per rebuild that a rank spends beyond one process's
         rebuild (migration, halo, assembly; measured: 0.75e-6)
--every  steps between rebuilds (measured: 41 to 53)
"""
import argparse
import math

ap = argparse.ArgumentParser()
ap.add_argument("--rate", type=float, required=True)
ap.add_argument("--layer", type=float, required=True)
ap.add_argument("--alpha", type=float, required=True)
ap.add_argument("--beta", type=float, required=True)
ap.add_argument("--h", type=float, default=3.4e-3)
ap.add_argument("--rebuild", type=float, default=0.0)
ap.add_argument("--every", type=float, default=50.0)
ap.add_argument("--alltoall", action="store_true", help="latency of MPI_Alltoallv over all P ranks (today's code) instead of two neighbours")
a = ap.parse_args()

c = 1.0 / a.rate  # s per particle-step on one core
REF_N, REF_L = 11_220, 0.152
lam_ref = REF_N / REF_L  # particles per metre of the reference cross-section


def step_time(n_owned, ghosts, p):
    """Seconds per step on one rank: compute over owned + ghost particles, the ghost refresh
    (80 B per ghost received from 2 neighbours), one allreduce (log2 P latencies)."""
    compute = c * (n_owned + ghosts)
    msgs = (p - 1) if a.alltoall else 2
    halo = msgs * a.alpha + 80.0 * ghosts / a.beta if p > 1 else 0.0
    reduce = a.alpha * math.ceil(math.log2(p)) if p > 1 else 0.0
    rebuild = a.rebuild * n_owned / a.every if p > 1 else 0.0
    return compute + halo + reduce + rebuild


def drums():
    """(name, N, length m, particles per cell layer): the reference cross-section lengthened
    (a kiln), and the reference drum scaled by (N/11 220)^(1/3) in R and L."""
    f6, f8 = (1e6 / REF_N) ** (1 / 3), (1e8 / REF_N) ** (1 / 3)
    return [
        ("reference cross-section, long", 1e6, 1e6 / lam_ref, a.layer),
        ("reference scaled x4.5", 1e6, REF_L * f6, a.layer * f6 * f6),
        ("reference scaled x20.7", 1e8, REF_L * f8, a.layer * f8 * f8),
        ("x4.5 cross-section, long (kiln)", 1e8, 1e8 / (lam_ref * f6 * f6), a.layer * f6 * f6),
    ]


print(f"c = {c:.3e} s per particle-step, layer h = {a.h * 1e3:.1f} mm, alpha = {a.alpha * 1e6:.1f} us, "
      f"beta = {a.beta / 1e9:.2f} GB/s, {'all-to-all' if a.alltoall else 'two neighbours'}, "
      f"rebuild {a.rebuild * 1e6:.2f} us per owned particle every {a.every:.0f} steps")
print(f"check: the measured long drum (112 200 particles) on 2 ranks: predicted efficiency "
      f"{step_time(112_200, 0, 1) / (2 * step_time(56_100, 2 * a.layer, 2)):.2f}")
print()
print("strong scaling (efficiency = T1 / (P T_P); '-' where a slab would be thinner than 2 layers)")
print("| drum | N | length (m) | particles per layer | P = 8 | P = 64 | P = 512 | P at 50 % |")
print("|---|---|---|---|---|---|---|---|")
for name, n, length, layer in drums():
    layers = length / a.h
    t1 = step_time(n, 0, 1)
    cells = []
    for p in (8, 64, 512):
        if layers / p < 2:
            cells.append("-")
            continue
        e = t1 / (p * step_time(n / p, 2 * layer, p))
        cells.append(f"{e:.2f}")
    # Ghosts equal owned particles (efficiency about 1/2) at N/P = 2 * layer.
    p50 = min(n / (2 * layer), layers / 2)
    print(f"| {name} | {n:.0e} | {length:.2f} | {layer:.0f} | {' | '.join(cells)} | {p50:.0f} |")
print()
print("weak scaling at 125 000 owned particles per rank, long drum (the drum grows with P)")
print("| P | efficiency |")
print("|---|---|")
n1 = 125_000
for p in (1, 8, 64, 512):
    e = step_time(n1, 0, 1) / step_time(n1, 2 * a.layer if p > 1 else 0, p)
    print(f"| {p} | {e:.3f} |")
