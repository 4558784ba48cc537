"""jumper: planar musculoskeletal inverse dynamics of jumps (Blajer et al. 2013) on Pinocchio.

The public contract (design section 3)::

    model = jumper.load_model()
    sol = jumper.inverse_dynamics(model, p, p_ddot, support)

Imports are lazy so that ``import jumper`` does no work and pulls in no heavy module.
"""

from jumper.errors import JumperError

__all__ = ["JumperError", "load_model", "inverse_dynamics", "__version__"]
__version__ = "0.1.0"


def __getattr__(name):
    if name == "load_model":
        from jumper.model.loading import load_model

        return load_model
    if name == "inverse_dynamics":
        from jumper.pipeline import inverse_dynamics

        return inverse_dynamics
    raise AttributeError(f"module 'jumper' has no attribute {name!r}")
