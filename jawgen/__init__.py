"""jawgen: design parallel-jaw gripper fingers that re-orient a part while they grasp it (compensatory grasping).

The library API (lengths in the part's units, angles in degrees):

    part = jawgen.load_part("parts/videotape-lever.toml")      # or jawgen.Part(outline=..., com=..., ...)
    jawgen.analyze(part)                                        # constrained toppling graph, feasible dA per dA'
    jawgen.toppling_verdict(part, d_A=2.0, d_A_prime=0.9)       # ok / criterion / edge / angle_deg / message
    design = jawgen.design(part)                                # four-tip design, ranked alternatives
    jawgen.run(part, "out/lever")                               # the whole pipeline: jaws, checks, report
"""
from .part import Gripper, Part, PartError, load_part
from .mechanics.analysis import analyze, toppling_verdict

__version__ = "0.1.0"

__all__ = ["Part", "Gripper", "PartError", "load_part", "analyze", "toppling_verdict", "design", "run",
           "__version__"]


def __getattr__(name):
    # the grasp and pipeline layers load lazily so that `import jawgen` and the analysis stay fast
    if name == "design":
        from .grasp.search import design
        return design
    if name == "run":
        from .pipeline import run
        return run
    raise AttributeError(f"module 'jawgen' has no attribute {name!r}")
