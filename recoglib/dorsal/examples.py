"""Chapter 3's example views: one arm view of each of a few catalogue boxes, measured on the stereo head.

:func:`measure_examples` places each box of :data:`EXAMPLES` on the table, looks at it with the
arm's camera, records the pair as the thesis robot's head would
(:func:`~recoglib.dorsal.head.record_pair`), measures it by the stereo corners and tabulates the
dimensions with their SOS and AOS responses (eqs. 8.1-8.2).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from recoglib.dorsal.cip import aos_activation, cip_activations
from recoglib.dorsal.head import DEPTH_SENSOR, IMAGE_NOISE, record_pair
from recoglib.dorsal.stereo_box import measure_box_stereo
from recoglib.sim.objects import ObjectSpec

__all__ = ["EXAMPLES", "measure_examples"]


#: The chapter's six example views (box name, yaw on the table in degrees): flat, compact, elongated.
EXAMPLES = (("book", 20), ("tile", 25), ("brick", 20), ("bar", 30), ("stick", 25), ("bottle_box", 25))


def measure_examples(
    rig,
    boxes,
    examples=EXAMPLES,
    xy=(0.55, 0.0),
    view=(-30.0, 40.0, 0.5),
    seed: int = 0,
    depth_sensor=DEPTH_SENSOR,
    image_noise=IMAGE_NOISE,
) -> tuple[pd.DataFrame, dict, dict]:
    """One arm view of each box of ``examples`` (name, yaw in degrees), measured by the stereo corners.

    Each box is placed at ``xy``, the arm looks at its centre from ``view`` = (azimuth deg,
    elevation deg, distance m) (:meth:`recoglib.sim.Rig.look_at`), the pair is rendered with
    ``seed`` and recorded by the stereo head (:func:`~recoglib.dorsal.head.record_pair`,
    ``depth_sensor``, ``image_noise``), measured (:func:`~recoglib.dorsal.stereo_box.measure_box_stereo`,
    strict: a refused view raises) and removed. Returns the table (one row per object: kind, true
    and measured dimensions in mm, the largest relative error in per cent, SOS, corrected AOS and
    printed AOS of the measurement), the recorded left images (name -> RGB) and the measurements
    (name -> :class:`~recoglib.dorsal.stereo_box.BoxMeasurement`).
    """
    by_name = {b.name: b for b in boxes}
    rows, images, measured = [], {}, {}
    for name, yaw in examples:
        b = by_name[name]
        obj = rig.add_object(ObjectSpec(name, shape="box", size=b.size_m, color=b.color), xy, yaw_rad=np.radians(yaw))
        try:
            rig.look_at(
                (*xy, rig.table_top_z + b.size_m[2] / 2), azimuth_deg=view[0], elevation_deg=view[1], distance=view[2]
            )
            cap = record_pair(rig.capture(seed=seed), seed, depth_sensor=depth_sensor, image_noise=image_noise)
            m = measure_box_stereo(cap, body_id=obj.body)
        finally:
            rig.remove_object(obj)
        s, a = cip_activations(m.dims_mm)
        rows.append(
            {
                "object": name,
                "kind": b.kind,
                "true (mm)": " x ".join(f"{v:.0f}" for v in b.dims_mm),
                "stereo (mm)": " x ".join(f"{v:.1f}" for v in m.dims_mm),
                "max err %": round(float(np.abs(100 * m.relative_errors(b.dims_mm)).max()), 2),
                "SOS": round(float(s), 3),
                "AOS": round(float(a), 3),
                "AOS printed": round(float(aos_activation(m.dims_mm)), 3),
            }
        )
        images[name], measured[name] = cap.left.rgb, m
    return pd.DataFrame(rows).set_index("object"), images, measured
