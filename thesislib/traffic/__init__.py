"""Distances between vehicles in wide-angle video (thesis Chapter 4): simulated intersections and
box noise; the distance module comes with notebook 06."""

from ..lazy import exports

_LAZY = {  # each public name and the module that defines it
    "corner_box": ".boxes", "noisy_boxes": ".boxes", "VehiclePairs": ".dataset", "crop_boxes": ".dataset",
    "generate_dataset": ".dataset", "VEHICLE_KINDS": ".scene", "Frame": ".scene",
    "intersection_camera": ".scene", "simulate_frame": ".scene", "simulate_sequence": ".scene"
}
__all__ = ["corner_box", "noisy_boxes", "VehiclePairs", "crop_boxes", "generate_dataset", "VEHICLE_KINDS", "Frame",
           "intersection_camera", "simulate_frame", "simulate_sequence"]


# read on first use: the chapter object (chapters.py) loads without pybullet or torch
__getattr__, __dir__ = exports(__name__, _LAZY)
