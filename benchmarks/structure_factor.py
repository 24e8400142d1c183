"""Structure factor of a packing file at the wavevectors of a tile lattice.

S(k) = |sum_j exp(i k.x_j)|^2 / N at k = 2 pi (m_x/Lx, m_y/Ly, m_z/Lz), with (Lx, Ly, Lz) the
tile's box and the integers m in [-M, M]^3 (M = 2), m != 0, one of each pair +-m. For a packing
made of exact copies of the tile these k are where the copies add up in phase: S is the tile's
own S(k) times the number of copies. For an untiled packing of box L_tile they are its own
lowest wavevectors. Usage:
    structure_factor.py PACKING.csv LX_TILE LY_TILE LZ_TILE   -> prints "mean_S n_k"
Reads wetpack's CSV export ('# box LX LY LZ ...' then x,y,z,radius).
"""
import sys

import numpy as np


def read_packing(path):
    with open(path) as f:
        first = f.readline().split()
        box = np.array([float(v) for v in first[2:5]])
    xyz = np.loadtxt(path, delimiter=",", skiprows=2, usecols=(0, 1, 2), ndmin=2)
    return box, xyz


def tile_wavevectors(tile, m_max=2):
    ks = []
    for mx in range(-m_max, m_max + 1):
        for my in range(-m_max, m_max + 1):
            for mz in range(-m_max, m_max + 1):
                m = (mx, my, mz)
                if m == (0, 0, 0) or tuple(-c for c in m) in [tuple(q) for q in ks]:
                    continue
                ks.append(m)
    return 2 * np.pi * np.array(ks, dtype=float) / np.asarray(tile)


def structure_factor(xyz, ks):
    phase = xyz @ ks.T  # N x K
    s = np.abs(np.exp(1j * phase).sum(axis=0)) ** 2 / len(xyz)
    return s


def main():
    box, xyz = read_packing(sys.argv[1])
    tile = [float(v) for v in sys.argv[2:5]]
    ks = tile_wavevectors(tile)
    s = structure_factor(xyz, ks)
    print(f"{s.mean():.6g} {len(ks)}")


if __name__ == "__main__":
    main()
