"""The replica's colours: one per ALFRED object type, as far apart in chromaticity as they can be.

Shading scales a face's RGB and keeps its ratios, so what a detector can tell classes apart by is
chromaticity, ``rgb / rgb.sum()``. Random colours (``film_pip.viz.label_colour``) put 18 pairs of
ALFRED's 110 types within 0.011 of each other there, and FloorLamp and Sofa within 0.014 in plain RGB
(under 4 of 255 levels), margins a small network trained on a handful of frames per class does not
learn (the same recipe: object pixel mIoU 0.55 with them, 0.87 with this palette; benchmarks/NOTES.md).
This palette places the 110 types by farthest-point sampling over the chromaticity triangle, away
from the floor, wall and furniture colours, at a fixed brightness (largest channel 0.9): the closest
pair is 0.07 apart. A type outside ALFRED's list keeps its random colour.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from film_pip.viz import label_colour

# every object type of ALFRED's floor plans (the union of ``layouts/FloorPlan*-objects.json``)
ALFRED_OBJECT_TYPES = (
    "AlarmClock", "Apple", "ArmChair", "BaseballBat", "BasketBall", "Bathtub", "BathtubBasin", "Bed", "Blinds",
    "Book", "Boots", "Bowl", "Box", "Bread", "ButterKnife", "CD", "Cabinet", "Candle", "Cart", "CellPhone", "Chair",
    "Cloth", "CoffeeMachine", "CoffeeTable", "CounterTop", "CreditCard", "Cup", "Curtains", "Desk", "DeskLamp",
    "DiningTable", "DishSponge", "Drawer", "Dresser", "Egg", "Faucet", "FloorLamp", "Footstool", "Fork", "Fridge",
    "GarbageCan", "Glassbottle", "HandTowel", "HandTowelHolder", "HousePlant", "Kettle", "KeyChain", "Knife",
    "Ladle", "Lamp", "Laptop", "LaundryHamper", "LaundryHamperLid", "Lettuce", "LightSwitch", "Microwave", "Mirror",
    "Mug", "Newspaper", "Ottoman", "Painting", "Pan", "PaperTowelRoll", "Pen", "Pencil", "PepperShaker", "Pillow",
    "Plate", "Plunger", "Poster", "Pot", "Potato", "RemoteControl", "Safe", "SaltShaker", "ScrubBrush", "Shelf",
    "ShowerCurtain", "ShowerDoor", "ShowerGlass", "ShowerHead", "SideTable", "Sink", "SinkBasin", "SoapBar",
    "SoapBottle", "Sofa", "Spatula", "Spoon", "SprayBottle", "Statue", "StoveBurner", "StoveKnob", "TVStand",
    "TeddyBear", "Television", "TennisRacket", "TissueBox", "Toaster", "Toilet", "ToiletPaper",
    "ToiletPaperHanger", "Tomato", "Towel", "TowelHolder", "Vase", "Watch", "WateringCan", "Window", "WineBottle",
)
# instance ids 1, 2, 3 of the segmentation
STUFF_COLOURS = {1: (0.85, 0.8, 0.7), 2: (0.92, 0.92, 0.9), 3: (0.55, 0.4, 0.3)}
BRIGHTNESS = 0.9


def chromaticity(rgb: np.ndarray) -> np.ndarray:
    rgb = np.asarray(rgb, np.float64)
    return rgb / np.maximum(rgb.sum(-1, keepdims=True), 1e-9)


@lru_cache(maxsize=1)
def _palette() -> dict[str, tuple[float, float, float]]:
    step = 0.005
    r, g = np.meshgrid(np.arange(0, 1 + step / 2, step), np.arange(0, 1 + step / 2, step), indexing="ij")
    keep = r + g <= 1 + 1e-9
    chroma = np.stack([r[keep], g[keep], np.clip(1 - r[keep] - g[keep], 0, 1)], 1)
    # the darkest channel at least 5 % of the brightest: a face in shade still renders every channel
    chroma = chroma[chroma.min(1) >= 0.05 * chroma.max(1)]
    nearest = np.full(len(chroma), np.inf)
    for c in STUFF_COLOURS.values():
        nearest = np.minimum(nearest, np.linalg.norm(chroma - chromaticity(c), axis=1))
    picked = []
    for _ in ALFRED_OBJECT_TYPES:
        k = int(nearest.argmax())
        picked.append(chroma[k])
        nearest = np.minimum(nearest, np.linalg.norm(chroma - chroma[k], axis=1))
    return {name: tuple(float(v) for v in BRIGHTNESS * c / c.max())
            for name, c in zip(ALFRED_OBJECT_TYPES, picked)}


def replica_colour(label: str) -> tuple[float, float, float]:
    """The colour the replica paints an object of type ``label``."""
    return _palette().get(label) or label_colour(label)
