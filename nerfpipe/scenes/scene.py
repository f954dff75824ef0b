"""A small scene of exact primitives with textures, Lambert + Blinn-Phong shading and rigid motion.

``Scene.intersect`` finds the first hit of each ray at a given time (primitive id, t, world point,
world normal, uv); ``Scene.shade`` turns hits into colours; ``render_rgba`` supersamples a camera view
into straight-alpha RGBA (averaged in premultiplied alpha) and ``motion_mask`` marks pixel-centre rays
whose first hit belongs to a moving part.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nerfpipe.nerf.cameras import get_rays_np
from nerfpipe.scenes import primitives as P
from nerfpipe.scenes.textures import Checker, Noise, Solid, Stripes, Texture


def rotation_matrix(axis, angle: float) -> np.ndarray:
    """Rodrigues: right-handed rotation by ``angle`` radians about unit ``axis``."""
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K)


@dataclass(frozen=True)
class Material:
    texture: Texture
    ks: float = 0.0           # Blinn-Phong specular strength (0: matte)
    shininess: float = 32.0


@dataclass(frozen=True)
class Motion:
    """Rigid swing of a part about a hinge, radians: ``sine``: angle(t) = rest + amplitude * sin(2 pi cycles t)
    (back at the rest pose every half cycle); ``ramp``: angle(t) = rest + amplitude * t (away from the rest pose at
    every t > 0, as a part raised once over the sequence)."""
    hinge: tuple[float, float, float]
    axis: tuple[float, float, float]
    rest: float
    amplitude: float
    cycles: float = 1.0
    profile: str = "sine"

    def angle(self, t: float) -> float:
        if self.profile == "ramp":
            return self.rest + self.amplitude * float(t)
        return self.rest + self.amplitude * math.sin(2 * math.pi * self.cycles * float(t))

    def transform(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(R, c) with x_world = R x + c, the part's displacement from its modelled (angle 0) pose."""
        R = rotation_matrix(self.axis, self.angle(t))
        h = np.asarray(self.hinge, dtype=np.float64)
        return R, h - R @ h

    def record(self) -> dict:
        return {"hinge_point": list(self.hinge), "axis": list(self.axis),
                "angle_formula": ("angle(t) = rest + amplitude * t" if self.profile == "ramp" else
                                  "angle(t) = rest + amplitude * sin(2*pi*cycles*t)") + " [radians]; "
                                 "x(t) = R(axis, angle(t)) @ (x0 - hinge_point) + hinge_point, x0 = modelled pose",
                "profile": self.profile, "rest": self.rest, "amplitude": self.amplitude, "cycles": self.cycles}


@dataclass(frozen=True)
class Primitive:
    name: str
    kind: str                      # sphere | box | cylinder | disc
    size: tuple[float, ...]        # sphere (r,), box (hx, hy, hz), cylinder (r, h), disc (r,)
    rotation: np.ndarray           # local -> world (3, 3) in the modelled pose
    position: np.ndarray           # local origin in the world (3,)
    material: Material
    part: str | None = None        # name of the moving part, None for the static body

    def bound_radius(self) -> float:
        s = self.size
        if self.kind == "box":
            return float(np.linalg.norm(s))
        if self.kind == "cylinder":
            return math.hypot(s[0], s[1])
        return s[0]

    def local_hit(self, o: np.ndarray, d: np.ndarray):
        if self.kind == "sphere":
            return P.intersect_sphere(o, d, self.size[0])
        if self.kind == "box":
            return P.intersect_box(o, d, np.asarray(self.size))
        if self.kind == "cylinder":
            return P.intersect_cylinder(o, d, self.size[0], self.size[1])
        if self.kind == "disc":
            return P.intersect_disc(o, d, self.size[0])
        raise ValueError(f"unknown primitive kind {self.kind!r}")


@dataclass(frozen=True)
class Light:
    direction: tuple[float, float, float]   # unit vector towards the light
    intensity: float


@dataclass
class Hit:
    t: np.ndarray          # (N,) inf where missed
    prim: np.ndarray       # (N,) int, -1 where missed
    point: np.ndarray      # (N, 3) world
    normal: np.ndarray     # (N, 3) world, outward (not yet flipped towards the viewer)
    uv: np.ndarray         # (N, 2) local surface coordinates


@dataclass
class Scene:
    primitives: list[Primitive]
    motions: dict[str, Motion] = field(default_factory=dict)
    lights: tuple[Light, ...] = ()
    ambient: float = 0.25

    @property
    def moving_ids(self) -> list[int]:
        return [k for k, p in enumerate(self.primitives) if p.part is not None]

    def pose(self, k: int, time: float) -> tuple[np.ndarray, np.ndarray]:
        """(R, p) local -> world of primitive ``k`` at ``time``."""
        prim = self.primitives[k]
        if prim.part is None:
            return prim.rotation, prim.position
        Rm, c = self.motions[prim.part].transform(time)
        return Rm @ prim.rotation, Rm @ prim.position + c

    def extent(self, time: float = 0.0) -> float:
        """Distance from the origin of the farthest surface point (box corners, rims sampled finely)."""
        ang = np.linspace(0, 2 * math.pi, 256, endpoint=False)
        rim = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], axis=1)
        best = 0.0
        for k, pr in enumerate(self.primitives):
            R, pos = self.pose(k, time)
            s = pr.size
            if pr.kind == "sphere":
                best = max(best, float(np.linalg.norm(pos)) + s[0])
                continue
            if pr.kind == "box":
                local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * s
            elif pr.kind == "cylinder":
                local = np.concatenate([rim * s[0] + (0, 0, s[1]), rim * s[0] - (0, 0, s[1])])
            else:
                local = rim * s[0]
            best = max(best, float(np.linalg.norm(local @ R.T + pos, axis=1).max()))
        return best

    def intersect(self, rays_o: np.ndarray, rays_d: np.ndarray, time: float = 0.0) -> Hit:
        o = np.asarray(rays_o, dtype=np.float64).reshape(-1, 3)
        d = np.asarray(rays_d, dtype=np.float64).reshape(-1, 3)
        n_rays = o.shape[0]
        best_t = np.full(n_rays, np.inf)
        prim = np.full(n_rays, -1, dtype=np.int64)
        normal = np.zeros((n_rays, 3))
        uv = np.zeros((n_rays, 2))
        dd = np.einsum("ij,ij->i", d, d)
        for k, pr in enumerate(self.primitives):
            R, pos = self.pose(k, time)
            # cheap bounding-sphere cull: only rays passing within the bound radius are traced exactly
            oc = o - pos
            tc = np.einsum("ij,ij->i", oc, d) / dd
            dist2 = np.einsum("ij,ij->i", oc, oc) - tc * tc * dd
            rb = pr.bound_radius()
            sel = np.nonzero(dist2 <= rb * rb * 1.0001)[0]
            if sel.size == 0:
                continue
            t, n_l, uv_l = pr.local_hit(oc[sel] @ R, d[sel] @ R)
            better = t < best_t[sel]
            idx = sel[better]
            best_t[idx] = t[better]
            prim[idx] = k
            normal[idx] = n_l[better] @ R.T
            uv[idx] = uv_l[better]
        point = o + np.where(np.isfinite(best_t), best_t, 0.0)[:, None] * d
        return Hit(best_t, prim, point, normal, uv)

    def albedo(self, hit: Hit) -> np.ndarray:
        out = np.zeros((hit.t.shape[0], 3))
        for k in np.unique(hit.prim[hit.prim >= 0]):
            m = hit.prim == k
            out[m] = self.primitives[k].material.texture(hit.uv[m])
        return out

    def shade(self, hit: Hit, rays_d: np.ndarray) -> np.ndarray:
        """Colour in [0, 1] of each hit: albedo * (ambient + sum_l I_l max(0, n.l)) + ks sum_l I_l (n.h)^s."""
        d = np.asarray(rays_d, dtype=np.float64).reshape(-1, 3)
        v = -d / np.linalg.norm(d, axis=1, keepdims=True)
        n = hit.normal * np.where(np.einsum("ij,ij->i", hit.normal, v) < 0, -1.0, 1.0)[:, None]  # two-sided
        alb = self.albedo(hit)
        ks = np.zeros(len(hit.t))
        shin = np.ones(len(hit.t))
        for k in np.unique(hit.prim[hit.prim >= 0]):
            m = hit.prim == k
            ks[m] = self.primitives[k].material.ks
            shin[m] = self.primitives[k].material.shininess
        diffuse = np.full(len(hit.t), self.ambient)
        spec = np.zeros(len(hit.t))
        for light in self.lights:
            l_dir = np.asarray(light.direction, dtype=np.float64)
            ndl = n @ l_dir
            diffuse += light.intensity * np.maximum(ndl, 0.0)
            h = v + l_dir
            h /= np.maximum(np.linalg.norm(h, axis=1, keepdims=True), 1e-12)
            ndh = np.maximum(np.einsum("ij,ij->i", n, h), 0.0)
            spec += np.where(ndl > 0, light.intensity * ndh ** shin, 0.0)
        rgb = alb * diffuse[:, None] + (ks * spec)[:, None]
        rgb = np.clip(rgb, 0.0, 1.0)
        rgb[hit.prim < 0] = 0.0
        return rgb


def subpixel_offsets(supersample: int) -> list[tuple[float, float]]:
    """Stratified sample offsets inside a pixel (centre at offset 0, as in nerf-pytorch's rays)."""
    s = int(supersample)
    if s < 1:
        raise ValueError(f"supersample must be >= 1, got {supersample!r}")
    grid = [(k + 0.5) / s - 0.5 for k in range(s)]
    return [(dx, dy) for dy in grid for dx in grid]


def render_rgba(scene: Scene, H: int, W: int, focal: float, c2w: np.ndarray, time: float = 0.0,
                supersample: int = 1) -> np.ndarray:
    """(H, W, 4) float RGBA, straight (non-premultiplied) colour; supersamples averaged premultiplied."""
    premult = np.zeros((H * W, 3))
    alpha = np.zeros(H * W)
    offsets = subpixel_offsets(supersample)
    for dx, dy in offsets:
        o, d = get_rays_np(H, W, focal, c2w, dx, dy)
        hit = scene.intersect(o, d, time)
        a = (hit.prim >= 0).astype(np.float64)
        premult += scene.shade(hit, d) * a[:, None]
        alpha += a
    premult /= len(offsets)
    alpha /= len(offsets)
    rgb = np.where(alpha[:, None] > 0, premult / np.maximum(alpha, 1e-12)[:, None], 0.0)
    return np.concatenate([rgb, alpha[:, None]], axis=1).reshape(H, W, 4)


def primitive_ids(scene: Scene, H: int, W: int, focal: float, c2w: np.ndarray, time: float = 0.0) -> np.ndarray:
    """(H, W) id of the first primitive hit by each pixel-centre ray, -1 for background."""
    o, d = get_rays_np(H, W, focal, c2w)
    return scene.intersect(o, d, time).prim.reshape(H, W)


def motion_mask(scene: Scene, H: int, W: int, focal: float, c2w: np.ndarray, time: float = 0.0,
                ids: np.ndarray | None = None) -> np.ndarray:
    """(H, W) bool: the pixel-centre ray's first hit belongs to a moving part."""
    if ids is None:
        ids = primitive_ids(scene, H, W, focal, c2w, time)
    return np.isin(ids, scene.moving_ids)


# --------------------------------------------------------------------------------------------------
# The default "toy excavator": fine textures, thin rods and a lattice, a glossy dome, a swinging arm
# --------------------------------------------------------------------------------------------------

ARM = "arm"
YAW = math.radians(25.0)   # the whole vehicle is yawed so its boxes are not axis-aligned


def default_lights() -> tuple[Light, ...]:
    key = np.array([0.45, 0.3, 0.84])
    fill = np.array([-0.6, -0.5, 0.35])
    return (Light(tuple(key / np.linalg.norm(key)), 0.75), Light(tuple(fill / np.linalg.norm(fill)), 0.3))


ARM_SIZES = ("thin", "bucket")


def build_scene(dynamic: bool = False, *, profile: str = "sine", amplitude_deg: float = 30.0, cycles: float = 1.0,
                arm: str = "thin") -> Scene:
    """The procedural body; ``dynamic`` makes the arm swing (the static scene holds it at angle(0)): the motion's
    ``profile`` (``sine`` or ``ramp``, :class:`Motion`), ``amplitude_deg`` and ``cycles``. ``arm``: ``thin`` (a
    boom of 9 cm and a small shovel) or ``bucket`` (a boom of 14 cm and a bucket about a fifth of the vehicle's
    length, as lego's shovel)."""
    if arm not in ARM_SIZES:
        raise ValueError(f"arm: {arm!r}; allowed: {', '.join(ARM_SIZES)}")
    Ryaw = rotation_matrix((0, 0, 1), YAW)
    prims: list[Primitive] = []

    def add(name, kind, size, pos_v, material, rot_v=np.eye(3), part=None, world=False):
        """pos_v / rot_v in the vehicle frame (yawed), or the world frame if ``world``."""
        R = np.asarray(rot_v, dtype=np.float64) if world else Ryaw @ rot_v
        p = np.asarray(pos_v, dtype=np.float64) if world else Ryaw @ np.asarray(pos_v, dtype=np.float64)
        prims.append(Primitive(name, kind, tuple(float(s) for s in size), R, p, material, part))

    along_x = rotation_matrix((0, 1, 0), math.pi / 2)   # local z -> vehicle x
    along_y = rotation_matrix((1, 0, 0), -math.pi / 2)  # local z -> vehicle y

    ground = Material(Checker((0.82, 0.82, 0.78), (0.25, 0.3, 0.38), 0.1))
    track = Material(Stripes((0.12, 0.12, 0.12), (0.45, 0.42, 0.4), 0.06, axis=0), ks=0.1, shininess=16)
    wheel = Material(Stripes((0.7, 0.7, 0.72), (0.2, 0.2, 0.22), 0.05, axis=0), ks=0.2, shininess=24)
    body = Material(Noise((0.95, 0.72, 0.1), (0.55, 0.3, 0.05), seed=3))
    cab = Material(Checker((0.9, 0.9, 0.92), (0.15, 0.35, 0.6), 0.04))
    dome = Material(Solid((0.8, 0.08, 0.06)), ks=0.9, shininess=80)
    rod = Material(Solid((0.15, 0.15, 0.18)), ks=0.4, shininess=40)
    arm_material = Material(Noise((0.95, 0.65, 0.1), (0.6, 0.2, 0.05), scales=(0.1, 0.03), weights=(0.6, 0.4),
                                  seed=7), ks=0.35, shininess=30)
    shovel = Material(Stripes((0.75, 0.75, 0.8), (0.3, 0.3, 0.35), 0.04, axis=1), ks=0.6, shininess=60)

    add("ground", "disc", (1.3,), (0, 0, -0.5), ground, world=True)
    for side, y in (("left", 0.36), ("right", -0.36)):
        add(f"track_{side}", "box", (0.6, 0.12, 0.1), (0, y, -0.4), track)
        for end, x in (("front", 0.52), ("rear", -0.52)):
            add(f"wheel_{side}_{end}", "cylinder", (0.11, 0.13), (x, y, -0.39), wheel, along_y)
    add("body", "box", (0.42, 0.3, 0.16), (0, 0, -0.14), body)
    add("cab", "box", (0.18, 0.24, 0.16), (-0.16, 0.0, 0.18), cab)
    add("dome", "sphere", (0.17,), (-0.16, 0.0, 0.34), dome)
    add("antenna", "cylinder", (0.012, 0.3), (-0.36, 0.2, 0.32), rod)
    # lattice railing on the right side of the body: thin posts and rails
    for k, x in enumerate(np.linspace(-0.36, 0.36, 6)):
        add(f"rail_post_{k}", "cylinder", (0.011, 0.1), (x, -0.28, 0.12), rod)
    for k, z in enumerate((0.12, 0.21)):
        add(f"rail_bar_{k}", "cylinder", (0.011, 0.37), (0.0, -0.28, z), rod, along_x)
    # the arm, modelled pointing along +x from the hinge; motion raises it about -y (vehicle)
    hinge_v = np.array([0.3, 0.0, 0.05])
    part = ARM if dynamic else None
    if arm == "thin":
        add("arm_boom", "box", (0.3, 0.045, 0.045), hinge_v + (0.3, 0, 0), arm_material, part=part)
        add("arm_rod", "cylinder", (0.014, 0.26), hinge_v + (0.3, 0.0, 0.075), rod, along_x, part=part)
        add("arm_pivot", "cylinder", (0.06, 0.08), hinge_v, rod, along_y, part=part)
        add("shovel", "box", (0.08, 0.15, 0.07), hinge_v + (0.66, 0, -0.05), shovel, part=part)
    else:   # a part as large as lego's shovel, nearly matte, with textures coarse enough to be seen at 100 px
        boom = Material(Noise((0.95, 0.65, 0.1), (0.6, 0.2, 0.05), scales=(0.2,), weights=(1.0,), seed=7),
                        ks=0.1, shininess=16)
        bucket = Material(Noise((0.78, 0.78, 0.82), (0.35, 0.35, 0.42), scales=(0.12,), weights=(1.0,), seed=11),
                          ks=0.1, shininess=16)
        add("arm_boom", "box", (0.28, 0.07, 0.07), hinge_v + (0.28, 0, 0), boom, part=part)
        add("arm_rod", "cylinder", (0.02, 0.24), hinge_v + (0.28, 0.0, 0.1), rod, along_x, part=part)
        add("arm_pivot", "cylinder", (0.08, 0.11), hinge_v, rod, along_y, part=part)
        add("shovel", "box", (0.13, 0.2, 0.12), hinge_v + (0.66, 0, -0.06), bucket, part=part)
    motion = Motion(hinge=tuple(Ryaw @ hinge_v), axis=tuple(Ryaw @ np.array([0.0, -1.0, 0.0])),
                    rest=math.radians(25.0), amplitude=math.radians(amplitude_deg), cycles=cycles, profile=profile)
    scene = Scene(prims, {ARM: motion}, default_lights(), ambient=0.25)
    if not dynamic:
        # bake the rest pose (angle(0)) into the arm so the static body equals the dynamic one at t = 0
        baked = []
        for k, pr in enumerate(prims):
            if pr.name.startswith(("arm_", "shovel")):
                Rm, c = motion.transform(0.0)
                pr = Primitive(pr.name, pr.kind, pr.size, Rm @ pr.rotation, Rm @ pr.position + c, pr.material)
            baked.append(pr)
        scene = Scene(baked, {}, default_lights(), ambient=0.25)
    return scene
