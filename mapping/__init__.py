"""Mapping: depth + pose + detections -> world point cloud (open3d) -> voxels -> z-max-pooled
semantic grid (FILM's 240 x 240, 5 cm map) -> 48 x 48 canvas of label ids -> text embeddings.

Each piece works alone:
- ``Intrinsics``, ``camera_to_world``: the pinhole model and an agent's camera pose;
- ``MapGeometry``: world (X, Y) to FILM's map rows and columns;
- ``depth_to_points``, ``voxelize``: back-projection and voxels with labels;
- ``pool_points``: one frame's obstacle / explored / semantic layers;
- ``SemanticMapper``: the layers accumulated over frames;
- ``CanvasLayers``, ``label_canvas`` (``canvas_labels`` for a grid), ``embed_canvas``: the planner's canvas,
  built in this one place for the FILM slot, ALFRED and the replica.
"""

from mapping.camera import Intrinsics, camera_to_world
from mapping.canvas import CanvasLayers, canvas_labels, embed_canvas, label_canvas, pool_max
from mapping.frame import MapGeometry
from mapping.grid import SemanticGrid, pool_points
from mapping.pointcloud import depth_to_points, voxelize
from mapping.semantic_map import SemanticMapper

__all__ = ["CanvasLayers", "Intrinsics", "MapGeometry", "SemanticGrid", "SemanticMapper", "camera_to_world", "canvas_labels",
           "depth_to_points", "embed_canvas", "label_canvas", "pool_max", "pool_points", "voxelize"]
