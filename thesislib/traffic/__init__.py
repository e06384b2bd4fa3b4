"""Distances between vehicles in wide-angle video (thesis Chapter 4): simulated intersections and
box noise; the distance module comes with notebook 06."""

import importlib

_LAZY = {  # each public name and the module that defines it
    "corner_box": ".boxes", "noisy_boxes": ".boxes", "VehiclePairs": ".dataset", "crop_boxes": ".dataset",
    "generate_dataset": ".dataset", "VEHICLE_KINDS": ".scene", "Frame": ".scene",
    "intersection_camera": ".scene", "simulate_frame": ".scene", "simulate_sequence": ".scene"
}
__all__ = ["corner_box", "noisy_boxes", "VehiclePairs", "crop_boxes", "generate_dataset", "VEHICLE_KINDS", "Frame",
           "intersection_camera", "simulate_frame", "simulate_sequence"]


def __getattr__(name: str):
    # imported on first use, so that the chapter objects (thesislib.traffic.chapters) load without pybullet or torch
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_LAZY])
