"""A Foxglove layout for the dataset: open an MCAP file, import it, see the hand grasp.

Panels: a 3D view following the object (hand link meshes, object mesh, contact markers,
the `/tf` frames), a plot of the first joints' positions, one image panel per camera and
the `/episode` message (object, task, outcome). Written next to the MCAP files by the
export stage as `foxglove_layout.json` (Foxglove: Layouts -> Import from file).
"""

from __future__ import annotations

from typing import Any

from factory.dataset import topics

PLOTTED_JOINTS = 4


def layout(joint_names: list[str], cameras: list[str]) -> dict[str, Any]:
    """Return the layout as a JSON-ready dict.

    Args:
        joint_names: hand joints, MJCF order; the first few are plotted.
        cameras: camera names (one image panel each).

    """
    three_d = {
        "followMode": "follow-position",
        "followTf": topics.OBJECT_FRAME,
        "cameraState": {
            "distance": 0.45,
            "perspective": True,
            "phi": 55,
            "thetaOffset": 45,
            "targetOffset": [0, 0, 0],
            "fovy": 45,
            "near": 0.01,
            "far": 100,
        },
        "scene": {"transforms": {"showLabel": False, "axisScale": 0.3}},
        "transforms": {},
        "topics": {
            topics.HAND_SCENE: {"visible": True},
            topics.SCENE: {"visible": True},
            topics.CONTACTS: {"visible": True},
        },
        "layers": {
            "grid": {
                "visible": True,
                "layerId": "foxglove.Grid",
                "frameId": topics.WORLD_FRAME,
                "size": 1,
                "divisions": 20,
                "lineWidth": 1,
                "color": "#248eff40",
                "position": [0, 0, 0],
                "rotation": [0, 0, 0],
            }
        },
    }
    config: dict[str, Any] = {
        "3D!hand": three_d,
        "Plot!joints": {
            "title": "joint positions (rad)",
            "paths": [
                {
                    "value": f'{topics.JOINT_STATES}.joints[:]{{name=="{name}"}}.position',
                    "enabled": True,
                    "timestampMethod": "receiveTime",
                }
                for name in joint_names[:PLOTTED_JOINTS]
            ],
            "showLegend": True,
        },
        "RawMessages!episode": {"topicPath": topics.EPISODE, "expansion": "all"},
    }
    right: Any = {"first": "Plot!joints", "second": "RawMessages!episode", "direction": "column"}
    for cam in cameras:
        panel = f"Image!{cam}"
        config[panel] = {"imageMode": {"imageTopic": topics.CAMERA_PREFIX + cam}}
        right = {"first": panel, "second": right, "direction": "column"}
    return {
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1.0},
        "layout": {"first": "3D!hand", "second": right, "direction": "row", "splitPercentage": 62},
    }
