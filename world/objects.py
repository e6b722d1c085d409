"""Catalog instances as MuJoCo bodies inside an `mujoco.MjSpec`.

Each instance becomes one free-jointed body with two geoms per part:

* a collision primitive (group 3, contype = conaffinity = 1, condim 4) that carries the part's
  share of the instance's mass (by volume), the instance's friction and `SOLREF`;
* a visual geom (group 2, no contacts, no mass): a plain primitive with the part's rgba, or,
  for a textured part, a mesh generated here with UV coordinates that match the texture's
  layout (`world.textures`): a label wraps around a cylinder, a print folds over a box's top
  and sides, a sphere is mapped equirectangularly.

Meshes, the texture and the material are named after the instance (``<instance>/mesh<i>``,
``<instance>/tex``, ``<instance>/mat``) and added once per spec, so one instance can be added
several times under different body names. Texture images come from the on-disk cache
(absolute paths), generated on first use.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from world.catalog import Instance, Part
from world.textures import TextureSpec, box_net, texture_path, wrap_label_fraction, wrap_pad_uv

COLLISION_GROUP = 3
VISUAL_GROUP = 2
CONDIM = 4  # sliding + torsional friction
ROUND_CONDIM = 6  # spheres also get rolling friction, so a ball nudged by the gripper stops
SOLREF = (0.01, 1.0)  # [s, -]: stiffer than MuJoCo's 0.02 (less sinking), >= 2 x 2 ms timestep
TORSIONAL_FRICTION = 0.005  # [m] MuJoCo's default
ROLLING_FRICTION = 0.002  # [m] for spheres: a rolling ball stops within a few centimetres
CYLINDER_SEGMENTS = 48
SPHERE_SEGMENTS = (48, 24)  # longitude, latitude
MATERIAL_SPECULAR = 0.25
MATERIAL_SHININESS = 0.3

_GEOM_TYPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
}


def add_object(
    spec: mujoco.MjSpec,
    parent: mujoco.MjsBody,
    inst: Instance,
    body_name: str,
    pos: Sequence[float] = (0.0, 0.0, 0.0),
    quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    cache_dir: Path | None = None,
) -> mujoco.MjsBody:
    """Add `inst` as a free body `body_name` under `parent` (normally `spec.worldbody`).

    `pos` is where the object's bottom centre goes (resting on a surface at that height),
    `quat` its orientation (w, x, y, z). The free joint is named ``<body_name>_free``, the
    geoms ``<body_name>/c<i>`` (collision) and ``<body_name>/v<i>`` (visual). `cache_dir`
    overrides the texture cache directory.
    """
    body = parent.add_body(name=body_name, pos=list(pos), quat=list(quat))
    body.add_freejoint(name=f"{body_name}_free")
    total = sum(p.volume for p in inst.parts)
    material = (
        _ensure_material(spec, inst, cache_dir) if any(p.textured for p in inst.parts) else None
    )
    for i, part in enumerate(inst.parts):
        round_part = part.shape == "sphere"
        body.add_geom(
            name=f"{body_name}/c{i}",
            type=_GEOM_TYPES[part.shape],
            size=_size3(part.size),
            pos=list(part.pos),
            quat=list(part.quat),
            rgba=list(part.rgba),
            mass=inst.mass * part.volume / total,
            friction=[
                inst.friction,
                TORSIONAL_FRICTION,
                ROLLING_FRICTION if round_part else 0.0001,
            ],
            condim=ROUND_CONDIM if round_part else CONDIM,
            solref=list(SOLREF),
            contype=1,
            conaffinity=1,
            group=COLLISION_GROUP,
        )
        visual = {
            "name": f"{body_name}/v{i}",
            "pos": list(part.pos),
            "quat": list(part.quat),
            "contype": 0,
            "conaffinity": 0,
            "group": VISUAL_GROUP,
            "mass": 0.0,
        }
        if part.textured and material is not None:
            mesh = _ensure_mesh(spec, inst, i, part)
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh, material=material, **visual
            )
        else:
            body.add_geom(
                type=_GEOM_TYPES[part.shape], size=_size3(part.size), rgba=list(part.rgba), **visual
            )
    return body


def _size3(size: tuple[float, ...]) -> list[float]:
    return [*size, *([0.0] * (3 - len(size)))]


def _ensure_material(spec: mujoco.MjSpec, inst: Instance, cache_dir: Path | None) -> str:
    name = f"{inst.name}/mat"
    if spec.material(name) is not None:
        return name
    tex_name = f"{inst.name}/tex"
    if spec.texture(tex_name) is None:
        spec.add_texture(
            name=tex_name,
            type=mujoco.mjtTexture.mjTEXTURE_2D,
            file=str(texture_path(inst.texture, cache_dir)),
        )
    mat = spec.add_material(
        name=name, rgba=[1, 1, 1, 1], specular=MATERIAL_SPECULAR, shininess=MATERIAL_SHININESS
    )
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex_name
    return name


def _ensure_mesh(spec: mujoco.MjSpec, inst: Instance, index: int, part: Part) -> str:
    name = f"{inst.name}/mesh{index}"
    if spec.mesh(name) is None:
        m = _part_mesh(part, inst.texture)
        mesh = spec.add_mesh(name=name)
        # Normals are left to MuJoCo (it does not average them across sharp edges): with
        # user normals *and* per-face texcoords, mujoco 4.0.1 renders the faces unlit.
        mesh.uservert = m.vert.ravel().tolist()
        mesh.usertexcoord = m.texcoord.ravel().tolist()
        mesh.userface = m.face.ravel().tolist()
        mesh.userfacetexcoord = m.face_texcoord.ravel().tolist()
    return name


@dataclass(frozen=True)
class MeshData:
    """A triangle mesh in the part frame with separate vertex, normal and texcoord indices."""

    vert: np.ndarray  # (n, 3) [m]
    normal: np.ndarray  # (k, 3) unit
    texcoord: np.ndarray  # (t, 2) (u right, v down)
    face: np.ndarray  # (f, 3) vertex indices, counter-clockwise seen from outside
    face_normal: np.ndarray  # (f, 3) normal indices
    face_texcoord: np.ndarray  # (f, 3) texcoord indices


def _part_mesh(part: Part, tex: TextureSpec) -> MeshData:
    if part.shape == "cylinder":
        return cylinder_mesh(part.size[0], part.size[1], tex)
    if part.shape == "box":
        return box_mesh(part.size, tex)
    if part.shape == "sphere":
        return sphere_mesh(part.size[0])
    raise ValueError(f"cannot texture a {part.shape}")  # Part validates this already


def cylinder_mesh(radius: float, half_height: float, tex: TextureSpec) -> MeshData:
    """Closed cylinder along z; the side carries the whole label (u around, v down from the
    top), the end caps sample the label's pad strip."""
    n = CYLINDER_SEGMENTS
    ang = 2 * math.pi * np.arange(n) / n
    ring = np.stack([radius * np.cos(ang), radius * np.sin(ang)], axis=1)
    top = np.hstack([ring, np.full((n, 1), half_height)])
    bottom = np.hstack([ring, np.full((n, 1), -half_height)])
    vert = np.vstack([top, bottom, [[0, 0, half_height], [0, 0, -half_height]]])
    ct, cb = 2 * n, 2 * n + 1
    radial = np.stack([np.cos(ang), np.sin(ang), np.zeros(n)], axis=1)
    normal = np.vstack([radial, [[0, 0, 1], [0, 0, -1]]])
    nu, nd = n, n + 1
    v_bottom = wrap_label_fraction(tex) if tex.layout == "wrap" else 1.0
    us = np.arange(n + 1) / n
    cap_uv = wrap_pad_uv(tex) if tex.layout == "wrap" else (0.5, 0.5)
    top_uv = np.stack([us, np.zeros(n + 1)], axis=1)
    bottom_uv = np.stack([us, np.full(n + 1, v_bottom)], axis=1)
    texcoord = np.vstack([top_uv, bottom_uv, [cap_uv]])
    pad = 2 * (n + 1)
    face, fn, ft = [], [], []
    for i in range(n):
        j = (i + 1) % n
        # side quad (top i, top j, bottom j, bottom i), outward normal: ccw seen from outside
        face += [(i, n + i, n + j), (i, n + j, j)]
        fn += [(i, i, j), (i, j, j)]
        ft += [(i, n + 1 + i, n + 2 + i), (i, n + 2 + i, i + 1)]
        face += [(ct, i, j), (cb, n + j, n + i)]
        fn += [(nu, nu, nu), (nd, nd, nd)]
        ft += [(pad, pad, pad), (pad, pad, pad)]
    return MeshData(vert, normal, texcoord, np.array(face), np.array(fn), np.array(ft))


def box_mesh(half: Sequence[float], tex: TextureSpec) -> MeshData:
    """Closed box; faces are mapped to the texture's box net (top in the middle)."""
    a, b, c = half
    net = box_net(tex.dims) if tex.layout == "box" else box_net((2 * a, 2 * b, 2 * c))
    verts: list[tuple[float, float, float]] = []
    uvs: list[tuple[float, float]] = []
    normals: list[tuple[float, float, float]] = []
    face, fn, ft = [], [], []

    def quad(
        corners: list[tuple[float, float, float]],
        uv: list[tuple[float, float]],
        n: tuple[float, float, float],
    ) -> None:
        """Corners counter-clockwise seen from outside."""
        k, t, m = len(verts), len(uvs), len(normals)
        verts.extend(corners)
        uvs.extend(uv)
        normals.append(n)
        face.extend([(k, k + 1, k + 2), (k, k + 2, k + 3)])
        ft.extend([(t, t + 1, t + 2), (t, t + 2, t + 3)])
        fn.extend([(m, m, m), (m, m, m)])

    u0, v0, u1, v1 = net.top  # +x right, +y up (v down)
    quad(
        [(-a, -b, c), (a, -b, c), (a, b, c), (-a, b, c)],
        [(u0, v1), (u1, v1), (u1, v0), (u0, v0)],
        (0, 0, 1),
    )
    u0, v0, u1, v1 = net.front  # -y face below the top: x right, z up (top edge at v0)
    quad(
        [(-a, -b, -c), (a, -b, -c), (a, -b, c), (-a, -b, c)],
        [(u0, v1), (u1, v1), (u1, v0), (u0, v0)],
        (0, -1, 0),
    )
    u0, v0, u1, v1 = net.back  # +y face above the top: its top edge (z = c) at v1
    quad(
        [(a, b, -c), (-a, b, -c), (-a, b, c), (a, b, c)],
        [(u1, v0), (u0, v0), (u0, v1), (u1, v1)],
        (0, 1, 0),
    )
    u0, v0, u1, v1 = net.right  # +x face right of the top: its top edge (z = c) at u0
    quad(
        [(a, -b, -c), (a, b, -c), (a, b, c), (a, -b, c)],
        [(u1, v1), (u1, v0), (u0, v0), (u0, v1)],
        (1, 0, 0),
    )
    u0, v0, u1, v1 = net.left  # -x face left of the top: its top edge (z = c) at u1
    quad(
        [(-a, b, -c), (-a, -b, -c), (-a, -b, c), (-a, b, c)],
        [(u0, v0), (u0, v1), (u1, v1), (u1, v0)],
        (-1, 0, 0),
    )
    uv = net.bottom_uv
    quad([(-a, b, -c), (a, b, -c), (a, -b, -c), (-a, -b, -c)], [uv] * 4, (0, 0, -1))
    return MeshData(
        np.array(verts),
        np.array(normals, float),
        np.array(uvs),
        np.array(face),
        np.array(fn),
        np.array(ft),
    )


def sphere_mesh(radius: float) -> MeshData:
    """UV sphere, equirectangular texture (u = longitude / 2π, v = 0 at the north pole)."""
    n_lon, n_lat = SPHERE_SEGMENTS
    verts, normals, uvs = [], [], []
    for i in range(n_lat + 1):
        lat = math.pi / 2 - math.pi * i / n_lat
        for j in range(n_lon + 1):  # duplicate the seam column for its u = 1 texcoords
            lon = 2 * math.pi * j / n_lon
            d = (math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat))
            verts.append(tuple(radius * x for x in d))
            normals.append(d)
            uvs.append((j / n_lon, i / n_lat))
    face = []
    w = n_lon + 1
    for i in range(n_lat):
        for j in range(n_lon):
            p, q, r, s = i * w + j, i * w + j + 1, (i + 1) * w + j + 1, (i + 1) * w + j
            if i < n_lat - 1:  # the last row's lower edge is the south pole
                face.append((p, s, r))
            if i > 0:  # the first row's upper edge is the north pole
                face.append((p, r, q))
    f = np.array(face)
    # The seam and pole copies sit on the same points; MuJoCo only needs a closed surface, but
    # its volume computation treats them as separate vertices, which is fine (zero-area gaps).
    return MeshData(np.array(verts), np.array(normals), np.array(uvs), f, f, f)
