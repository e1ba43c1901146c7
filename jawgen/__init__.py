"""jawgen: design parallel-jaw gripper fingers that re-orient a part while they grasp it (compensatory
grasping).

The library API (lengths in the part's units, angles in degrees):

    part = jawgen.load_part("parts/videotape-lever.toml")  # or jawgen.Part(outline=..., com=..., ...)
    jawgen.analyze(part)                      # constrained toppling graph, feasible dA per dA'
    jawgen.toppling_verdict(part, d_A=2.0, d_A_prime=0.9)  # ok / criterion / edge / angle_deg / message
    design = jawgen.design(part)              # four-tip design, ranked alternatives
    jawgen.run(part, "out/lever")             # the whole pipeline: jaws, checks, report

Errors form one hierarchy (jawgen.errors): JawgenError, PartError (bad input, naming the field),
InfeasibleGeometry, MissingExtra (an optional dependency, naming the extra that installs it).
"""
from ._version import __version__
from .errors import InfeasibleGeometry, JawgenError, MissingExtra, PartError
from .grasp.search import design
from .mechanics.analysis import analyze, toppling_verdict
from .part import Gripper, Part, load_part
from .pipeline import run

__all__ = ["Part", "Gripper", "PartError", "load_part", "analyze", "toppling_verdict", "design", "run",
           "JawgenError", "InfeasibleGeometry", "MissingExtra", "__version__"]

