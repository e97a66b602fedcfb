#!/usr/bin/env python3
"""The strong-scaling model of docs/scaling.md for the TL-SPH solid on MPI (issue 14 item 5).

Measured inputs (docs/scaling.md): t_c = 300 ns of CPU per particle-step (one core, neo-Hookean),
128 B per halo particle per step (y and Q padded), support radius w = 2.6 spacings. Assumed: 64 ranks
per node, 5 GB/s shared-memory copies per rank, 12 GB/s per node off-node (InfiniBand HDR), MPI
latency 1.5 us, 14 peers per rank. Prints the table of docs/scaling.md.
"""
import math

TC, ALPHA, PEERS, W, BYTES = 300e-9, 1.5e-6, 14, 2.6, 128
BW_SHM, BW_NODE, RANKS_PER_NODE = 5e9, 12e9, 64


def halo(n):
    """Particles in the shell of width W around a cube of n particles."""
    m = n ** (1.0 / 3.0)
    return (m + 2 * W) ** 3 - n


def efficiency(p, n):
    h = halo(n)
    t_shm = h * BYTES / BW_SHM
    t_net = halo(n * RANKS_PER_NODE) * BYTES / BW_NODE if p > RANKS_PER_NODE else 0.0
    lat = 4 * PEERS * ALPHA
    red = 2 * ALPHA * math.log2(p)
    t = TC * n + max(0.0, t_shm + t_net - TC * max(0.0, n - h)) + lat + red
    return h, t_shm, t_net, lat, red, TC * n / t


if __name__ == "__main__":
    print("| ranks P | N per rank | H / N | compute [us] | halo: shm + network [us] | latency + reduction [us] | E |")
    for p, n in [(8, 10000), (8, 1000), (64, 10000), (64, 3000), (1024, 100000), (1024, 30000), (1024, 10000),
                 (1024, 3000), (1024, 1000)]:
        h, shm, net, lat, red, e = efficiency(p, n)
        print(f"| {p} | {n:,} | {h / n:.2g} | {TC * n * 1e6:,.0f} | {shm * 1e6:,.0f} + {net * 1e6:,.0f} | "
              f"{lat * 1e6:.0f} + {red * 1e6:.0f} | {e:.2f} |")
