"""The 31 VMRD classes as 3D shapes built from primitives, with real proportions (metres).

Each class is a function of a random generator and a size scale that returns
its parts; per-instance variation comes from the generator. Parts carry their
own colour and say whether a parallel gripper may close on them.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from dataclasses import asdict, dataclass

from hitlgrasp.structures.scene import CLASSES

RGBA = tuple[float, float, float, float]


@dataclass(frozen=True)
class Part:
    """One primitive: ``box`` (half extents), ``cylinder``/``capsule`` (radius, length; axis local z), ``sphere``."""

    kind: str
    size: tuple[float, ...]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    euler: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: RGBA = (0.5, 0.5, 0.5, 1.0)
    graspable: bool = True

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> Part:
        return cls(data["kind"], tuple(data["size"]), tuple(data["position"]), tuple(data["euler"]),
                   tuple(data["rgba"]), bool(data["graspable"]))


class Maker:
    """Draws sizes and colours for one instance."""

    def __init__(self, rng: random.Random, scale: float, colour_shift: float):
        self.rng, self.scale, self.colour_shift = rng, scale, colour_shift

    def size(self, low: float, high: float) -> float:
        return self.rng.uniform(low, high) * self.scale

    def colour(self, *choices: tuple[float, float, float]) -> RGBA:
        r, g, b = self.rng.choice(choices)
        jitter = [self.rng.uniform(-0.06, 0.06) + self.colour_shift for _ in range(3)]
        return (*(min(1.0, max(0.0, c + j)) for c, j in zip((r, g, b), jitter)), 1.0)


DARK = ((0.08, 0.08, 0.09), (0.15, 0.15, 0.18))
BRIGHT = ((0.85, 0.15, 0.12), (0.15, 0.45, 0.85), (0.15, 0.65, 0.3), (0.95, 0.75, 0.1), (0.6, 0.2, 0.7))
METAL = ((0.7, 0.7, 0.72), (0.55, 0.56, 0.6))
WHITE = ((0.92, 0.92, 0.9), (0.85, 0.88, 0.92))
BROWN = ((0.55, 0.38, 0.22), (0.4, 0.26, 0.14), (0.72, 0.55, 0.35))
HALF_PI = math.pi / 2


LYING = (0.0, HALF_PI, 0.0)  # Euler angles that lay a z-axis cylinder along x


def box(m: Maker) -> list[Part]:
    c = m.colour(*BROWN, *WHITE, *BRIGHT)
    return [Part("box", (m.size(0.04, 0.07), m.size(0.03, 0.045), m.size(0.02, 0.04)), rgba=c)]


def banana(m: Maker) -> list[Part]:
    r, seg, bend = m.size(0.016, 0.02), m.size(0.05, 0.065), m.rng.uniform(0.25, 0.45)
    c = m.colour((0.95, 0.85, 0.2), (0.85, 0.8, 0.25))
    parts = []
    for k in (-1, 0, 1):
        angle = k * bend
        x, y = k * seg * math.cos(angle) * 0.95, abs(k) * seg * math.sin(bend) * 0.5
        parts.append(Part("cylinder", (r, seg * 1.05), (x, y, 0.0), (0.0, HALF_PI, -angle), c))
    return parts


def notebook(m: Maker) -> list[Part]:
    return [Part("box", (m.size(0.075, 0.105), m.size(0.05, 0.075), m.size(0.004, 0.008)),
                 rgba=m.colour(*BRIGHT, *DARK, *WHITE))]


def screwdriver(m: Maker) -> list[Part]:
    hl, hr, sl = m.size(0.08, 0.1), m.size(0.012, 0.015), m.size(0.07, 0.09)
    return [Part("cylinder", (hr, hl), (-sl / 2, 0, 0), LYING, m.colour(*BRIGHT)),
            Part("cylinder", (0.003, sl), (hl / 2, 0, 0), LYING, m.colour(*METAL), graspable=False)]


def toothpaste(m: Maker) -> list[Part]:
    return [Part("box", (m.size(0.075, 0.095), m.size(0.017, 0.022), m.size(0.013, 0.017)),
                 rgba=m.colour(*WHITE, (0.85, 0.2, 0.2), (0.2, 0.4, 0.85)))]


def apple(m: Maker) -> list[Part]:
    return [Part("sphere", (m.size(0.035, 0.045),), rgba=m.colour((0.8, 0.1, 0.1), (0.45, 0.75, 0.2)))]


def stapler(m: Maker) -> list[Part]:
    lx, ly = m.size(0.065, 0.08), m.size(0.016, 0.02)
    c = m.colour(*DARK, *BRIGHT)
    return [Part("box", (lx, ly, 0.012), (0, 0, -0.01), rgba=c),
            Part("box", (lx * 0.95, ly * 0.85, 0.01), (0, 0, 0.012), rgba=m.colour(*METAL, *DARK))]


def mobile_phone(m: Maker) -> list[Part]:
    return [Part("box", (m.size(0.07, 0.08), m.size(0.034, 0.038), m.size(0.004, 0.005)), rgba=m.colour(*DARK))]


def bottle(m: Maker) -> list[Part]:
    r, body = m.size(0.028, 0.035), m.size(0.16, 0.2)
    return [Part("cylinder", (r, body), (0, 0, 0), LYING, m.colour((0.7, 0.85, 0.95), *BRIGHT)),
            Part("cylinder", (r * 0.45, 0.04), (body / 2 + 0.02, 0, 0), LYING, m.colour(*WHITE, *BRIGHT))]


def pen(m: Maker) -> list[Part]:
    length = m.size(0.13, 0.15)
    return [Part("cylinder", (m.size(0.005, 0.006), length), euler=LYING, rgba=m.colour(*DARK, *BRIGHT))]


def mouse(m: Maker) -> list[Part]:
    r = m.size(0.028, 0.032)
    return [Part("capsule", (r, m.size(0.04, 0.05)), euler=LYING, rgba=m.colour(*DARK, *WHITE, *METAL))]


def umbrella(m: Maker) -> list[Part]:
    r, length = m.size(0.02, 0.025), m.size(0.22, 0.26)
    c = m.colour(*DARK, *BRIGHT)
    return [Part("cylinder", (r, length), euler=LYING, rgba=c),
            Part("cylinder", (0.011, 0.07), (length / 2 + 0.005, 0.03, 0), (HALF_PI, 0, 0), m.colour(*DARK))]


def remote_controller(m: Maker) -> list[Part]:
    return [Part("box", (m.size(0.08, 0.095), m.size(0.02, 0.025), m.size(0.009, 0.012)),
                 rgba=m.colour(*DARK, *METAL))]


def cans(m: Maker) -> list[Part]:
    return [Part("cylinder", (m.size(0.031, 0.034), m.size(0.1, 0.12)),
                 rgba=m.colour((0.85, 0.1, 0.1), *METAL, (0.1, 0.3, 0.8)))]


def ring(m: Maker, radius: float, height: float, wall: float, segments: int, rgba: RGBA,
         z: float = 0.0) -> list[Part]:
    """A hollow ring of box segments, for tape and cup walls."""
    half_len = radius * math.tan(math.pi / segments) * 1.05
    parts = []
    for k in range(segments):
        a = 2 * math.pi * k / segments
        parts.append(Part("box", (wall / 2, half_len, height / 2), (radius * math.cos(a), radius * math.sin(a), z),
                          (0, 0, a), rgba))
    return parts


def tape(m: Maker) -> list[Part]:
    return ring(m, m.size(0.04, 0.05), m.size(0.02, 0.03), m.size(0.012, 0.018), 10,
                m.colour((0.9, 0.85, 0.7), *BRIGHT))


def knife(m: Maker) -> list[Part]:
    blade, handle = m.size(0.1, 0.13), m.size(0.09, 0.11)
    return [Part("box", (blade / 2, 0.012, 0.002), (blade / 2, 0, -0.005), rgba=m.colour(*METAL), graspable=False),
            Part("box", (handle / 2, 0.01, 0.008), (-handle / 2, 0, 0), rgba=m.colour(*DARK, *BROWN))]


def wrench(m: Maker) -> list[Part]:
    length = m.size(0.13, 0.17)
    c = m.colour(*METAL)
    return [Part("box", (length / 2, 0.009, 0.004), rgba=c),
            Part("cylinder", (0.017, 0.008), (length / 2, 0, 0), rgba=c, graspable=False),
            Part("cylinder", (0.014, 0.008), (-length / 2, 0, 0), rgba=c, graspable=False)]


def cup(m: Maker) -> list[Part]:
    r, h = m.size(0.035, 0.042), m.size(0.08, 0.1)
    c = m.colour(*WHITE, *BRIGHT)
    walls = ring(m, r, h, 0.006, 12, c, z=h / 2)
    return [Part("cylinder", (r, 0.006), (0, 0, 0.003), rgba=c, graspable=False), *walls,
            Part("box", (0.012, 0.004, h * 0.3), (r + 0.012, 0, h / 2), rgba=c, graspable=False)]


def charger(m: Maker) -> list[Part]:
    c = m.colour(*WHITE, *DARK)
    s = m.size(0.022, 0.028)
    return [Part("box", (s, s, 0.014), rgba=c),
            Part("box", (0.008, 0.002, 0.006), (s + 0.008, 0.006, 0), rgba=m.colour(*METAL), graspable=False),
            Part("box", (0.008, 0.002, 0.006), (s + 0.008, -0.006, 0), rgba=m.colour(*METAL), graspable=False)]


def badminton(m: Maker) -> list[Part]:
    return [Part("sphere", (0.013,), (-0.035, 0, 0), rgba=m.colour(*WHITE), graspable=False),
            Part("cylinder", (m.size(0.022, 0.026), 0.06), (0.0, 0, 0), LYING, m.colour(*WHITE))]


def wallet(m: Maker) -> list[Part]:
    return [Part("box", (m.size(0.05, 0.06), m.size(0.04, 0.047), m.size(0.006, 0.009)),
                 rgba=m.colour(*BROWN, *DARK))]


def wrist_developer(m: Maker) -> list[Part]:
    length, spread = m.size(0.09, 0.11), m.rng.uniform(0.25, 0.4)
    c = m.colour(*BRIGHT, *DARK)
    return [Part("cylinder", (0.012, length), (length / 2, 0.022, 0), (0, HALF_PI, -spread / 2), c),
            Part("cylinder", (0.012, length), (length / 2, -0.022, 0), (0, HALF_PI, spread / 2), c),
            Part("sphere", (0.016,), (0, 0, 0), rgba=m.colour(*METAL), graspable=False)]


def glasses(m: Maker) -> list[Part]:
    r = m.size(0.022, 0.026)
    frame = m.colour(*DARK, *BROWN)
    lens = (0.75, 0.8, 0.85, 1.0)
    return [Part("cylinder", (r, 0.004), (0, r + 0.008, 0), rgba=lens),
            Part("cylinder", (r, 0.004), (0, -(r + 0.008), 0), rgba=lens),
            Part("box", (0.004, 0.01, 0.003), rgba=frame, graspable=False),
            Part("box", (0.06, 0.002, 0.003), (-0.06, 2 * r + 0.01, 0), rgba=frame, graspable=False),
            Part("box", (0.06, 0.002, 0.003), (-0.06, -(2 * r + 0.01), 0), rgba=frame, graspable=False)]


def pliers(m: Maker) -> list[Part]:
    handle, spread = m.size(0.09, 0.11), m.rng.uniform(0.18, 0.3)
    grip = m.colour((0.85, 0.15, 0.12), (0.1, 0.3, 0.75), *DARK)
    hx, hy = handle / 2 * math.cos(spread), handle / 2 * math.sin(spread)
    return [Part("box", (handle / 2, 0.007, 0.006), (-hx, hy, 0), (0, 0, -spread), grip),
            Part("box", (handle / 2, 0.007, 0.006), (-hx, -hy, 0), (0, 0, spread), grip),
            Part("box", (0.03, 0.009, 0.007), (0.03, 0, 0), rgba=m.colour(*METAL))]


def headset(m: Maker) -> list[Part]:
    r = m.size(0.07, 0.085)
    c = m.colour(*DARK, *WHITE)
    band = []
    for k in range(5):
        a = math.pi * (k + 0.5) / 5
        band.append(Part("box", (0.008, r * 0.33, 0.004), (r * math.sin(a) - r * 0.5, r * math.cos(a), 0),
                         (0, 0, -a), c, graspable=False))
    return [*band, Part("cylinder", (0.03, 0.022), (-r * 0.5, r, 0), rgba=c),
            Part("cylinder", (0.03, 0.022), (-r * 0.5, -r, 0), rgba=c)]


def toothbrush(m: Maker) -> list[Part]:
    length = m.size(0.15, 0.18)
    c = m.colour(*BRIGHT, *WHITE)
    return [Part("box", (length / 2, 0.006, 0.005), rgba=c),
            Part("box", (0.013, 0.0065, 0.008), (length / 2 - 0.013, 0, 0.008), rgba=m.colour(*WHITE),
                 graspable=False)]


def card(m: Maker) -> list[Part]:
    return [Part("box", (0.043 * m.scale, 0.027 * m.scale, 0.0012), rgba=m.colour(*BRIGHT, *METAL))]


def paper(m: Maker) -> list[Part]:
    return [Part("box", (m.size(0.05, 0.07), m.size(0.03, 0.04), m.size(0.002, 0.004)), rgba=m.colour(*WHITE))]


def towel(m: Maker) -> list[Part]:
    return [Part("box", (m.size(0.06, 0.08), m.size(0.035, 0.045), m.size(0.01, 0.015)),
                 rgba=m.colour(*WHITE, *BRIGHT))]


def shaver(m: Maker) -> list[Part]:
    c = m.colour(*DARK, *METAL)
    body = m.size(0.055, 0.065)
    return [Part("box", (body, 0.02, 0.015), rgba=c),
            Part("box", (0.015, 0.026, 0.013), (body + 0.015, 0, 0.002), rgba=m.colour(*METAL), graspable=False)]


def watch(m: Maker) -> list[Part]:
    c = m.colour(*DARK, *BROWN, *METAL)
    strap = m.size(0.09, 0.11)
    return [Part("box", (strap, 0.01, 0.002), rgba=c, graspable=False),
            Part("cylinder", (m.size(0.018, 0.022), 0.01), (0, 0, 0.004), rgba=m.colour(*METAL, *DARK))]


BUILDERS: dict[str, Callable[[Maker], list[Part]]] = {
    "box": box, "banana": banana, "notebook": notebook, "screwdriver": screwdriver, "toothpaste": toothpaste,
    "apple": apple, "stapler": stapler, "mobile phone": mobile_phone, "bottle": bottle, "pen": pen,
    "mouse": mouse, "umbrella": umbrella, "remote controller": remote_controller, "cans": cans, "tape": tape,
    "knife": knife, "wrench": wrench, "cup": cup, "charger": charger, "badminton": badminton, "wallet": wallet,
    "wrist developer": wrist_developer, "glasses": glasses, "pliers": pliers, "headset": headset,
    "toothbrush": toothbrush, "card": card, "paper": paper, "towel": towel, "shaver": shaver, "watch": watch,
}
assert set(BUILDERS) == set(CLASSES), "every VMRD class needs a shape"

# Objects others are often stacked on: large and flat.
SUPPORTS = frozenset({"box", "notebook", "wallet", "towel", "paper", "mobile phone", "remote controller", "card"})


def make_parts(name: str, rng: random.Random, scale: float = 1.0, colour_shift: float = 0.0) -> list[Part]:
    return BUILDERS[name](Maker(rng, scale, colour_shift))
