"""Depth -> world point cloud (open3d), and voxelisation that keeps a label per voxel."""

from __future__ import annotations

import numpy as np

from mapping.camera import Intrinsics
from mapping.o3d import open3d


def depth_to_points(depth: np.ndarray, intrinsics: Intrinsics, cam_to_world: np.ndarray,
                    max_range: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    """World points (N, 3) of the valid pixels of a metric depth frame, and each point's flat pixel
    index (so that labels of the frame can follow the points).

    Invalid depth (NaN, inf, zero or negative, beyond ``max_range``) never becomes a point.
    """
    depth = np.asarray(depth, dtype=np.float32)
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(f"depth frame: expected {(intrinsics.height, intrinsics.width)} to match the camera, "
                         f"got {depth.shape}")
    valid = np.isfinite(depth) & (depth > 0) & (depth <= max_range)
    clean = np.where(valid, depth, 0.0).astype(np.float32)
    o3d = open3d()
    pinhole = o3d.camera.PinholeCameraIntrinsic(intrinsics.width, intrinsics.height, intrinsics.fx,
                                                intrinsics.fy, intrinsics.cx, intrinsics.cy)
    # open3d's extrinsic maps world to camera; with project_valid_depth_only=False it returns one
    # point per pixel in row-major order (NaN where depth is 0), which keeps the pixel index.
    cloud = o3d.geometry.PointCloud.create_from_depth_image(
        o3d.geometry.Image(clean), pinhole, np.linalg.inv(cam_to_world), depth_scale=1.0,
        depth_trunc=float(max_range) + 1.0, stride=1, project_valid_depth_only=False)
    points = np.asarray(cloud.points)
    index = np.flatnonzero(valid.ravel())
    return points[index], index


_OFFSET, _MASK = 1 << 20, (1 << 21) - 1  # voxel indices within +-2^20 of the origin


def voxelize(points: np.ndarray, voxel: float, labels: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray | None]:
    """One point per occupied voxel (the mean of its points). With ``labels`` (int, -1 = none), a voxel takes the
    largest label id among its points, so a labelled surface is never erased by unlabelled ones."""
    if len(points) == 0:
        return points.reshape(0, 3), (labels[:0] if labels is not None else None)
    cells = np.floor(points / voxel).astype(np.int64) + _OFFSET  # one int64 key per voxel: 1-D unique is fast
    keys = (cells[:, 0] << 42) | (cells[:, 1] << 21) | cells[:, 2]
    uniq, inverse = np.unique(keys, return_inverse=True)
    inverse = inverse.ravel()
    counts = np.bincount(inverse, minlength=len(uniq)).astype(np.float64)
    # the mean of each voxel's points, not its centre: a centre can push a surface that lies on a
    # cell border into the next cell
    centres = np.stack([np.bincount(inverse, points[:, k], len(uniq)) for k in range(3)], axis=1) / counts[:, None]
    if labels is None:
        return centres, None
    out = np.full(len(uniq), -1, dtype=np.int64)
    np.maximum.at(out, inverse, labels.astype(np.int64))
    return centres, out
