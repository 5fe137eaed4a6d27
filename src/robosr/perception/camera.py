"""Pinhole camera and ``camera.json``.

Conventions (stated once, used everywhere):

* OpenCV camera axes: +x right, +y down, +z forward (the viewing direction).
* Pixel ``(u, v)`` (column, row; integer indices) has its centre at ``(u + 0.5, v + 0.5)``: the ray of
  pixel ``(u, v)`` passes through ``((u + 0.5 - cx) / fx, (v + 0.5 - cy) / fy, 1)``.
* Depth is the camera-frame ``z`` (not the ray length) in scene units; 0 means "no measurement".
  16-bit PNG depth stores ``round(z / depth_png_scale)`` (default 0.01 scene units per count).
* ``T_world_camera`` (4 x 4, row-major) maps camera-frame points to the world: ``p_w = R p_c + t``.

``camera.json``: ``{"format": "robosr.camera", "version": 1, "width", "height", "K": [[fx,0,cx],
[0,fy,cy],[0,0,1]], "T_world_camera": [[...4], ...4], "depth_png_scale"}``; unknown keys are rejected.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.errors import CameraError

if TYPE_CHECKING:
    import numpy as np

CAMERA_FORMAT = "robosr.camera"
CAMERA_VERSION = 1
DEFAULT_DEPTH_PNG_SCALE = 0.01
_KEYS = {"format", "version", "width", "height", "K", "T_world_camera", "depth_png_scale"}

Matrix = tuple[tuple[float, ...], ...]


@dataclass(frozen=True, slots=True)
class Camera:
    width: int
    height: int
    K: Matrix
    T_world_camera: Matrix
    depth_png_scale: float = DEFAULT_DEPTH_PNG_SCALE

    def __post_init__(self) -> None:
        if not (isinstance(self.width, int) and isinstance(self.height, int) and self.width > 0 and self.height > 0):
            raise CameraError(f"camera width/height must be positive integers, got {self.width}x{self.height}")
        _check_matrix(self.K, 3, "K")
        _check_matrix(self.T_world_camera, 4, "T_world_camera")
        if self.K[0][0] <= 0 or self.K[1][1] <= 0:
            raise CameraError(f"K: focal lengths fx, fy must be positive, got {self.K[0][0]}, {self.K[1][1]}")
        if self.K[2] != (0.0, 0.0, 1.0) or self.K[0][1] != 0 or self.K[1][0] != 0:
            raise CameraError("K must be [[fx,0,cx],[0,fy,cy],[0,0,1]] (no skew)")
        if tuple(self.T_world_camera[3]) != (0.0, 0.0, 0.0, 1.0):
            raise CameraError("T_world_camera: last row must be [0, 0, 0, 1]")
        r = [row[:3] for row in self.T_world_camera[:3]]
        for i in range(3):
            for j in range(3):
                dot = sum(r[k][i] * r[k][j] for k in range(3))
                if abs(dot - (1.0 if i == j else 0.0)) > 1e-4:
                    raise CameraError("T_world_camera: the rotation part is not orthonormal")
        if not (self.depth_png_scale > 0 and math.isfinite(self.depth_png_scale)):
            raise CameraError(f"depth_png_scale must be a positive number, got {self.depth_png_scale}")

    @property
    def fx(self) -> float:
        return self.K[0][0]

    @property
    def fy(self) -> float:
        return self.K[1][1]

    @property
    def cx(self) -> float:
        return self.K[0][2]

    @property
    def cy(self) -> float:
        return self.K[1][2]

    @property
    def position(self) -> tuple[float, float, float]:
        t = self.T_world_camera
        return (t[0][3], t[1][3], t[2][3])

    def rotation(self) -> np.ndarray:
        import numpy as np

        return np.array([row[:3] for row in self.T_world_camera[:3]], dtype=np.float64)

    def scaled(self, factor: float) -> Camera:
        """The same camera at ``factor`` times the resolution (intrinsics scaled with it)."""
        w, h = max(1, round(self.width * factor)), max(1, round(self.height * factor))
        sx, sy = w / self.width, h / self.height
        k = ((self.fx * sx, 0.0, self.cx * sx), (0.0, self.fy * sy, self.cy * sy), (0.0, 0.0, 1.0))
        return Camera(w, h, k, self.T_world_camera, self.depth_png_scale)

    # -- geometry ------------------------------------------------------------------------
    def pixel_rays(self, stride: int = 1) -> np.ndarray:
        """Camera-frame ray directions with z = 1 for pixel centres, shape (H', W', 3)."""
        import numpy as np

        u = (np.arange(0, self.width, stride) + 0.5 - self.cx) / self.fx
        v = (np.arange(0, self.height, stride) + 0.5 - self.cy) / self.fy
        uu, vv = np.meshgrid(u, v)
        return np.stack([uu, vv, np.ones_like(uu)], axis=-1)

    def back_project(self, us: np.ndarray, vs: np.ndarray, z: np.ndarray) -> np.ndarray:
        """World points (N, 3) of pixels (column ``us``, row ``vs``) at camera depth ``z``."""
        import numpy as np

        pc = np.stack([(us + 0.5 - self.cx) / self.fx * z, (vs + 0.5 - self.cy) / self.fy * z, z], axis=-1)
        t = np.array([row[3] for row in self.T_world_camera[:3]])
        return pc @ self.rotation().T + t

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixel coordinates (continuous; centre of pixel (u, v) at u + 0.5) and depth of world points."""
        import numpy as np

        t = np.array([row[3] for row in self.T_world_camera[:3]])
        pc = (points - t) @ self.rotation()
        z = pc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            return pc[:, 0] / z * self.fx + self.cx, pc[:, 1] / z * self.fy + self.cy, z

    def pixel_box(self, points: np.ndarray) -> tuple[int, int, int, int]:
        """``(u0, u1, v0, v1)``: the pixel rectangle (half-open, clipped to the image) covering the
        projections of ``points``; the whole image when any point is at or behind the camera."""
        import numpy as np

        u, v, z = self.project(points)
        if np.any(z <= 1e-6):
            return 0, self.width, 0, self.height
        return (max(0, int(np.floor(u.min()))), min(self.width, int(np.ceil(u.max())) + 1),
                max(0, int(np.floor(v.min()))), min(self.height, int(np.ceil(v.max())) + 1))

    # -- serialisation -----------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        return {"format": CAMERA_FORMAT, "version": CAMERA_VERSION, "width": self.width, "height": self.height,
                "K": [list(r) for r in self.K], "T_world_camera": [list(r) for r in self.T_world_camera],
                "depth_png_scale": self.depth_png_scale}

    @staticmethod
    def from_json(doc: Any, source: str = "camera.json") -> Camera:
        if not isinstance(doc, Mapping):
            raise CameraError(f"{source}: expected a JSON object")
        unknown = set(doc) - _KEYS
        if unknown:
            raise CameraError(f"{source}: unknown key(s) {sorted(unknown)}; expected {sorted(_KEYS)}")
        for key in ("width", "height", "K", "T_world_camera"):
            if key not in doc:
                what = "intrinsics" if key == "K" else "pose" if key == "T_world_camera" else "image size"
                raise CameraError(f"{source}: missing {key!r} (camera {what})")
        if doc.get("format", CAMERA_FORMAT) != CAMERA_FORMAT:
            raise CameraError(f"{source}: format must be {CAMERA_FORMAT!r}, got {doc['format']!r}")
        if doc.get("version", CAMERA_VERSION) != CAMERA_VERSION:
            raise CameraError(f"{source}: cannot read camera version {doc['version']!r} (this robosr reads 1)")
        try:
            k = tuple(tuple(float(x) for x in row) for row in doc["K"])
            t = tuple(tuple(float(x) for x in row) for row in doc["T_world_camera"])
        except (TypeError, ValueError):
            raise CameraError(f"{source}: K and T_world_camera must be nested lists of numbers") from None
        return Camera(doc["width"], doc["height"], k, t, float(doc.get("depth_png_scale", DEFAULT_DEPTH_PNG_SCALE)))

    def save(self, path: str | Path) -> None:
        from robosr.fsio import atomic_write_json

        atomic_write_json(path, self.to_json())

    @staticmethod
    def load(path: str | Path) -> Camera:
        from robosr.textio import load_json

        p = Path(path)
        if not p.exists():
            raise CameraError(f"camera file not found: {p}")
        return Camera.from_json(load_json(p, CameraError), str(p))  # folder, bytes, depth, huge ints: one error

    @staticmethod
    def look_at(eye: tuple[float, float, float], target: tuple[float, float, float], *, width: int = 640,
                height: int = 480, fov_x_deg: float = 70.0, up: tuple[float, float, float] = (0.0, 1.0, 0.0)) -> Camera:
        """A camera at ``eye`` looking at ``target`` (world up = +y), square pixels, centred principal point."""
        f = [t - e for t, e in zip(target, eye)]
        n = math.sqrt(sum(x * x for x in f))
        if n == 0:
            raise CameraError("look_at: eye and target coincide")
        z = [x / n for x in f]
        x = [z[1] * up[2] - z[2] * up[1], z[2] * up[0] - z[0] * up[2], z[0] * up[1] - z[1] * up[0]]
        nx = math.sqrt(sum(c * c for c in x))
        if nx < 1e-9:
            raise CameraError("look_at: viewing direction is parallel to up")
        x = [c / nx for c in x]
        y = [z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]]
        fx = width / 2 / math.tan(math.radians(fov_x_deg) / 2)
        k = ((fx, 0.0, width / 2), (0.0, fx, height / 2), (0.0, 0.0, 1.0))
        t = tuple((x[i], y[i], z[i], eye[i]) for i in range(3)) + ((0.0, 0.0, 0.0, 1.0),)
        return Camera(width, height, k, t)


def default_camera(width: int = 640, height: int = 480) -> Camera:
    """GEOMETRY.md's view: from the front (+z) looking down at the table at about 45 degrees, whole table in view."""
    return Camera.look_at((0.0, 95.0, 100.0), (0.0, 0.0, 2.0), width=width, height=height, fov_x_deg=75.0)


def overhead_camera(width: int = 640, height: int = 480) -> Camera:
    """A steep view (about 65 degrees down) of the whole table: box walls hide little of their contents."""
    return Camera.look_at((0.0, 125.0, 58.0), (0.0, 0.0, 0.0), width=width, height=height, fov_x_deg=80.0)


def _check_matrix(m: Any, n: int, name: str) -> None:
    ok = isinstance(m, tuple) and len(m) == n and all(isinstance(r, tuple) and len(r) == n for r in m)
    if not ok:
        raise CameraError(f"{name} must be a {n}x{n} matrix")
    if not all(isinstance(v, int | float) and math.isfinite(v) for r in m for v in r):
        raise CameraError(f"{name} holds a non-finite value")


__all__ = ["CAMERA_FORMAT", "CAMERA_VERSION", "DEFAULT_DEPTH_PNG_SCALE", "Camera", "default_camera", "overhead_camera"]
