"""Generates the mesh object preset ``hex-prism-40x60mm.stl`` (issue 40): a hexagonal prism 40 mm
across its corners and 60 mm tall, centred on the origin, its axis along z, its corners at 30 +
60 k deg (so that a face looks along -x and the paper's contacts at 180 and +-60 deg sit on face
centres), in metres. Made with
trimesh's own primitive (not copied from any dataset); run ``python make_meshes.py`` here to make
it again."""

from pathlib import Path

import numpy as np
import trimesh

if __name__ == "__main__":
    prism = trimesh.creation.cylinder(radius=0.020, height=0.060, sections=6)
    prism.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 6, [0, 0, 1]))
    prism.export(Path(__file__).with_name("hex-prism-40x60mm.stl"))
