"""The rotor drawn to scale: plain shapes (mm) from a design, no plotting library.

z along the shaft from the compressor nose (mm), r radial (mm, + up). `rotor_shapes` gives
shaft sections (rectangles of the outer and inner diameters), disks at their nodes (an equivalent
solid disk of steel density: its radius from the polar inertia, r = sqrt(2 Ip / m), and its
thickness from the mass), the floating ring bearings (ring between journal + inner clearance and
the ring outer radius, over the outer film length) and the named stations.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from frbenv.model.design import Design

__all__ = ["Rect", "Marker", "RotorShapes", "node_positions_mm", "rotor_shapes"]

M_TO_MM = 1e3
#: Density taken for the equivalent solid disks of the drawing, kg/m³ (steel).
DISK_DENSITY_KG_M3 = 7800.0


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle, mm: z0..z1 along the shaft, r0..r1 radial; ``kind`` and ``label``."""

    kind: str           # "shaft" | "bore" | "disk" | "ring"
    z0: float
    z1: float
    r0: float
    r1: float
    label: str = ""


@dataclass(frozen=True)
class Marker:
    """A point feature at ``z_mm`` (a station or a bearing's node)."""

    kind: str           # "station" | "bearing"
    z_mm: float
    label: str


@dataclass(frozen=True)
class RotorShapes:
    """Everything to draw, mm; ``length_mm`` the shaft length, ``max_radius_mm`` the largest radius."""

    rects: tuple
    markers: tuple
    length_mm: float
    max_radius_mm: float


def node_positions_mm(design: Design) -> list[float]:
    """z of every shaft node, mm (node 0 at the compressor nose)."""
    z = [0.0]
    for element in design.shaft:
        z.append(z[-1] + element.length_m * M_TO_MM)
    return z


def _shaft_radius_mm(design: Design, node: int) -> float:
    """Outer radius of the shaft at ``node`` (the larger of the two elements meeting there), mm."""
    around = [design.shaft[k] for k in (node - 1, node) if 0 <= k < len(design.shaft)]
    return max(e.outer_diameter_m for e in around) * 0.5 * M_TO_MM


def _disk_rect(design: Design, disk, z_mm: float) -> Rect:
    """The equivalent solid disk: r from Ip = m r²/2, thickness from m = ρ π r² t (at least 0.5 mm)."""
    shaft_r = _shaft_radius_mm(design, disk.node)
    if disk.mass_kg > 0 and disk.polar_inertia_kgm2 > 0:
        r_m = math.sqrt(2.0 * disk.polar_inertia_kgm2 / disk.mass_kg)
        t_m = disk.mass_kg / (DISK_DENSITY_KG_M3 * math.pi * r_m * r_m)
    else:
        r_m, t_m = shaft_r / M_TO_MM * 1.5, 0.5e-3
    r_mm = max(r_m * M_TO_MM, shaft_r * 1.1)
    half = max(t_m * M_TO_MM, 0.5) / 2.0
    return Rect("disk", z_mm - half, z_mm + half, -r_mm, r_mm, disk.name or f"disk @ node {disk.node}")


def rotor_shapes(design: Design) -> RotorShapes:
    """Shaft sections, bores, disks, ring bearings and stations of ``design`` to scale, mm."""
    z = node_positions_mm(design)
    rects: list[Rect] = []
    for k, e in enumerate(design.shaft):
        ro = e.outer_diameter_m * 0.5 * M_TO_MM
        rects.append(Rect("shaft", z[k], z[k + 1], -ro, ro, f"element {k}: L {e.length_m * M_TO_MM:g} mm, "
                                                              f"D {e.outer_diameter_m * M_TO_MM:g} mm"))
        if e.inner_diameter_m > 0:
            ri = e.inner_diameter_m * 0.5 * M_TO_MM
            rects.append(Rect("bore", z[k], z[k + 1], -ri, ri, f"element {k} bore d {e.inner_diameter_m * M_TO_MM:g} mm"))
    for d in design.disks:
        rects.append(_disk_rect(design, d, z[d.node]))
    markers: list[Marker] = []
    for b in design.bearings:
        zb = z[b.node]
        markers.append(Marker("bearing", zb, f"{b.name} ({b.type}) @ node {b.node}"))
        if b.type == "floating_ring":
            half = b.outer_length_m * 0.5 * M_TO_MM
            r_in = (b.journal_radius_m + b.inner_clearance_m) * M_TO_MM
            r_out = b.ring_outer_radius_m * M_TO_MM
            for sign in (1.0, -1.0):
                lo, hi = sorted((sign * r_in, sign * r_out))
                rects.append(Rect("ring", zb - half, zb + half, lo, hi, f"{b.name}: ring {r_in:.3f}-{r_out:.3f} mm"))
    for name, node in design.stations.items():
        markers.append(Marker("station", z[node], f"{name} @ node {node}"))
    top = max([abs(r.r1) for r in rects] + [abs(r.r0) for r in rects] + [1.0])
    return RotorShapes(rects=tuple(rects), markers=tuple(markers), length_mm=z[-1], max_radius_mm=top)
