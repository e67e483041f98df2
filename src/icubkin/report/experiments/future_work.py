"""The heading of the seed's "Future work" questions; each question is an experiment of its own.

The questions follow it in the registry: :mod:`.torso`, :mod:`.orientation`, :mod:`.tree`.
"""

from __future__ import annotations

from ..common import Experiment, Results
from ..document import Block, Heading

__all__ = ["EXPERIMENT"]


def section(res: Results) -> list[Block]:
    return [Heading(2, "The seed's open questions, answered by measurement", "future-work")]


EXPERIMENT = Experiment("future_work", section, anchor="future-work")
