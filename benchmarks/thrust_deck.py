"""A beam/shell core-stage thrust structure written as a Nastran deck (MYSTRAN-compatible).

The structure (SI: m, kg, s, N): a cylindrical skirt of ``CQUAD4`` shells (grids located and
displaced in the cylindrical system ``CORD2C 1``: components r, theta, z), clamped on its top ring
(``SPC1 123456``), a ``CBAR`` ring frame round its bottom edge, and per engine a thrust cone of
``CBAR`` members from the bottom ring down to a gimbal block: each member's end grid is tied by a
bushing of six ``CELAS2`` springs to a coincident grid, and those grids are the dependent grids
of an ``RBE2`` whose independent grid is the engine's gimbal point (displacements in a rotated
``CORD2R``, with a ``CONM2`` block mass whose inertia is given in that same system).  Each actuator
attaches to the skirt at one grid, the independent grid of an ``RBE2`` spider on three skirt grids.

:func:`thrust_deck` returns the bulk data and the grid ids of the interface; :func:`write_deck`
writes a complete SOL 103 (``OUTPUT4 KGG, MGG`` and ``LAMA``) or SOL 101 deck.  The size grows
with ``n_theta`` x ``n_z`` (skirt grids) and ``n_cone`` (elements per cone member): the test deck
is the default size; :mod:`benchmarks.nastran_import` writes a large one.

Run as a script: ``python benchmarks/thrust_deck.py OUT.dat [--n-theta N --n-z N --sol 103|101]``.
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from pathlib import Path

SKIRT_R = 1.2            # m
SKIRT_H = 1.0
CONE_DROP = 0.6          # gimbal plane below the skirt's bottom edge
BLOCK_R = 0.12           # radius of the gimbal block's bushing grids
E_AL, NU_AL, RHO_AL = 7.0e10, 0.33, 2700.0
T_SKIN = 4.0e-3
BAR = (2.0e-3, 4.0e-7, 6.0e-7, 8.0e-7)        # ring frame: A, I1, I2, J
STRUT = (3.0e-3, 9.0e-7, 9.0e-7, 1.6e-6)      # cone members
BUSH_K = (5.0e8, 5.0e8, 5.0e8, 2.0e6, 2.0e6, 2.0e6)   # N/m, N m/rad
BLOCK_MASS = 35.0                             # kg (structure-side gimbal block)
BLOCK_I = (1.2, 0.1, 0.9, 0.05, 0.02, 0.7)    # I11 I21 I22 I31 I32 I33 in CORD2R 3


@dataclass
class Deck:
    """Bulk-data lines and the ids the interface description names."""

    lines: list = field(default_factory=list)
    clamp: list = field(default_factory=list)
    gimbals: dict = field(default_factory=dict)      # engine -> gimbal grid id
    attach: dict = field(default_factory=dict)       # actuator -> attach grid id
    points: dict = field(default_factory=dict)       # grid id -> basic xyz

    def card(self, *fields) -> None:
        """One free-field card (continuations every 8 data fields)."""
        vals = ["" if f is None else (_real(f) if isinstance(f, float) else str(f)) for f in fields]
        head, rest = vals[:9], vals[9:]
        self.lines.append(",".join(head))
        while rest:
            self.lines.append("," + ",".join(rest[:8]))
            rest = rest[8:]


def _real(x: float) -> str:
    """A real field with its decimal point (Nastran readers require one)."""
    s = f"{x:.10g}"
    if "." in s:
        return s
    return s.replace("e", ".e") if "e" in s else s + "."


def _skirt_id(i: int, k: int, n_theta: int) -> int:
    return 1000 + 100 * k + i if n_theta < 100 else 100000 + 1000 * k + i


def thrust_deck(n_theta: int = 12, n_z: int = 3, n_cone: int = 2, engines: int = 1) -> Deck:
    """The bulk data of the thrust structure (module docstring)."""
    if n_theta % 4 or n_theta < 8:
        raise ValueError(f"n_theta must be a multiple of 4 and >= 8, got {n_theta}")
    d = Deck()
    d.card("CORD2C", 1, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0)
    d.card("CORD2R", 2, 1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 30.0, 0.0)    # in CORD2C 1: x at 30 deg
    d.card("CORD2R", 3, 2, 0.0, 0.0, 0.0, 0.0, 0.3, 1.0, 1.0, 0.0, 0.0)     # nested: tilted about x of 2
    d.card("MAT1", 1, E_AL, None, NU_AL, RHO_AL)
    d.card("PSHELL", 1, 1, T_SKIN, 1, None, 1)
    d.card("PBAR", 2, 1, *BAR)
    d.card("PBAR", 3, 1, *STRUT)
    dz = SKIRT_H / n_z
    dth = 360.0 / n_theta
    for k in range(n_z + 1):
        for i in range(n_theta):
            gid = _skirt_id(i, k, n_theta)
            d.card("GRID", gid, 1, SKIRT_R, i * dth, k * dz, 1)
            th = math.radians(i * dth)
            d.points[gid] = (SKIRT_R * math.cos(th), SKIRT_R * math.sin(th), k * dz)
    eid = 1
    for k in range(n_z):
        for i in range(n_theta):
            j = (i + 1) % n_theta
            d.card("CQUAD4", eid, 1, _skirt_id(i, k, n_theta), _skirt_id(j, k, n_theta),
                   _skirt_id(j, k + 1, n_theta), _skirt_id(i, k + 1, n_theta))
            eid += 1
    center = 9
    d.card("GRID", center, 0, 0.0, 0.0, -CONE_DROP)                       # orientation point (no element)
    d.points[center] = (0.0, 0.0, -CONE_DROP)
    for i in range(n_theta):                                              # bottom ring frame
        d.card("CBAR", eid, 2, _skirt_id(i, 0, n_theta), _skirt_id((i + 1) % n_theta, 0, n_theta), 0.0, 0.0, 1.0)
        eid += 1
    d.clamp = [_skirt_id(i, n_z, n_theta) for i in range(n_theta)]
    d.card("SPC1", 1, 123456, *d.clamp)
    eid = _cones(d, eid, n_theta, n_cone, engines)
    _attachments(d, n_theta, engines)
    return d


def _cones(d: Deck, eid: int, n_theta: int, n_cone: int, engines: int) -> int:
    """Per engine: four CBAR members from the bottom ring to the bushing grids, six CELAS2 each,
    the RBE2 of the block on its gimbal grid and the block's CONM2."""
    offsets = [(0.0, 0.0)] if engines == 1 else [(0.5 * SKIRT_R * math.cos(2 * math.pi * e / engines),
                                                   0.5 * SKIRT_R * math.sin(2 * math.pi * e / engines))
                                                  for e in range(engines)]
    next_id = 20000
    for e, (ox, oy) in enumerate(offsets):
        g = 900 + e
        gz = -CONE_DROP
        d.card("GRID", g, 0, ox, oy, gz, 3)
        d.points[g] = (ox, oy, gz)
        d.gimbals[f"E{e + 1}"] = g
        deps = []
        for q in range(4):
            i = (q * n_theta // 4 + e) % n_theta
            ring = _skirt_id(i, 0, n_theta)
            th = 2 * math.pi * q / 4
            end = (ox + BLOCK_R * math.cos(th), oy + BLOCK_R * math.sin(th), gz)
            a = d.points[ring]
            chain = [ring]
            for s in range(1, n_cone + 1):
                t = s / n_cone
                gid = next_id
                next_id += 1
                x = tuple(a[c] + t * (end[c] - a[c]) for c in range(3))
                d.card("GRID", gid, 0, *x)
                d.points[gid] = x
                chain.append(gid)
            for ga, gb in zip(chain[:-1], chain[1:]):
                d.card("CBAR", eid, 3, ga, gb, 0.0, 0.0, 1.0)
                eid += 1
            bush = next_id
            next_id += 1
            d.card("GRID", bush, 0, *end)
            d.points[bush] = end
            for c, k in enumerate(BUSH_K, start=1):
                d.card("CELAS2", eid, k, chain[-1], c, bush, c)
                eid += 1
            deps.append(bush)
        d.card("RBE2", eid, g, 123456, *deps)
        eid += 1
        d.card("CONM2", eid, g, 3, BLOCK_MASS, 0.0, 0.0, 0.0, None, *BLOCK_I)
        eid += 1
    return eid


def _attachments(d: Deck, n_theta: int, engines: int) -> None:
    """Per engine two actuator attach grids (pitch at theta = 0 + e, yaw at 90 deg + e), each the
    independent grid of an RBE2 on three neighbouring grids of the skirt's first ring above the
    bottom, located at their centroid (in CORD2R 2 with CD 2)."""
    eid = 90000
    for e in range(engines):
        for name, q in (("pitch", 0), ("yaw", 1)):
            i0 = q * n_theta // 4 + e
            deps = [_skirt_id((i0 + s) % n_theta, 1, n_theta) for s in (-1, 0, 1)]
            c = [sum(d.points[g][k] for g in deps) / 3.0 for k in range(3)]
            gid = 800 + 10 * e + q
            local = _in_cord2r_2(c)
            d.card("GRID", gid, 2, *local, 2)
            d.points[gid] = tuple(c)
            d.attach[f"E{e + 1}-{name}"] = gid
            d.card("RBE2", eid, gid, 123456, *deps)
            eid += 1


def _in_cord2r_2(x):
    """Coordinates in CORD2R 2 (origin 0, x axis at 30 deg about basic z) of basic point x."""
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    return (c * x[0] + s * x[1], -s * x[0] + c * x[1], x[2])


def write_deck(path, deck: Deck, sol: int = 103, modes: int = 12, loads: dict | None = None) -> Path:
    """A complete deck: SOL 103 writes KGG/MGG (OUTPUT4 unit 21) and LAMA (unit 22); SOL 101 needs
    ``loads`` {grid: (Fx, Fy, Fz, Mx, My, Mz) in the grid's CD frame}."""
    path = Path(path)
    exe = ["SOL 103" if sol == 103 else "SOL 101"]
    if sol == 103:
        exe += ["OUTPUT4 KGG,MGG,,,//-1/21", "OUTPUT4 LAMA,,,,//-1/22"]
    case = ["CEND", "TITLE = beam/shell thrust structure", "ECHO = NONE", "SPC = 1", "DISP = ALL"]
    if sol == 103:
        case.insert(3, "METHOD = 1")
    else:
        case.insert(3, "LOAD = 5")
    bulk = ["BEGIN BULK"]
    if sol == 103:
        bulk.append(f"EIGRL,1,,,{modes}")
    for g, f in (loads or {}).items():
        if any(f[:3]):
            bulk.append(f"FORCE,5,{g},,1.0,{_real(f[0])},{_real(f[1])},{_real(f[2])}")
        if any(f[3:]):
            bulk.append(f"MOMENT,5,{g},,1.0,{_real(f[3])},{_real(f[4])},{_real(f[5])}")
    text = "\n".join(exe + case + bulk + deck.lines + ["ENDDATA", ""])
    path.write_text(text, encoding="utf-8")
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out")
    p.add_argument("--n-theta", type=int, default=12)
    p.add_argument("--n-z", type=int, default=3)
    p.add_argument("--n-cone", type=int, default=2)
    p.add_argument("--engines", type=int, default=1)
    p.add_argument("--sol", type=int, default=103, choices=(101, 103))
    a = p.parse_args(argv)
    deck = thrust_deck(a.n_theta, a.n_z, a.n_cone, a.engines)
    write_deck(a.out, deck, a.sol)
    print(f"{a.out}: {len(deck.points)} grids")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
