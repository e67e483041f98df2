"""The thin layer between the public API and the kernels: validate, reshape, call, reshape back."""

from .evaluate import fk_all, fk_tip, jacobian_tip

__all__ = ["fk_tip", "fk_all", "jacobian_tip"]
