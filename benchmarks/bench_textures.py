"""The texture file pybullet loads: :func:`recoglib.sim.textures.renderer_texture` (the PNG's pixels
as an uncompressed BMP) against the PNG itself, one ``pybullet.loadTexture`` of a 1024 x 1024
texture of the rig's objects, in one DIRECT server; both give the same rendered pixels (checked on a
textured cube first)."""

import numpy as np
import pybullet as pb
from cpu_timing import best_cpu_of

from recoglib.sim.textures import TextureSpec, renderer_texture, texture_path

png = texture_path(TextureSpec("marble", ((0.8, 0.8, 0.75), (0.3, 0.3, 0.35)), scale=6.0, size=1024), seed=0)
bmp = renderer_texture(png)
client = pb.connect(pb.DIRECT)


def render_with(path):
    pb.resetSimulation(physicsClientId=client)
    vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[0.1] * 3, physicsClientId=client)
    body = pb.createMultiBody(0, -1, vis, physicsClientId=client)
    tid = pb.loadTexture(str(path), physicsClientId=client)
    pb.changeVisualShape(body, -1, textureUniqueId=tid, physicsClientId=client)
    view = pb.computeViewMatrix((0.4, 0.3, 0.3), (0, 0, 0), (0, 0, 1))
    proj = pb.computeProjectionMatrixFOV(50, 4 / 3, 0.1, 2)
    return np.asarray(pb.getCameraImage(160, 120, view, proj, physicsClientId=client)[2])


assert np.array_equal(render_with(png), render_with(bmp)), "the BMP copy renders other pixels than the PNG"
pb.resetSimulation(physicsClientId=client)
a = best_cpu_of(lambda: pb.loadTexture(str(bmp), physicsClientId=client), 10)[0]
b = best_cpu_of(lambda: pb.loadTexture(str(png), physicsClientId=client), 10)[0]
pb.disconnect(client)
print(
    f"one 1024 x 1024 texture loaded by pybullet (CPU): BMP copy {1000 * a:.1f} ms, "
    f"PNG {1000 * b:.1f} ms, ratio {a / b:.2f}"
)
