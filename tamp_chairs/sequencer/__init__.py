"""Sequencers: which chair next, which grasp mode; built-ins register on import."""

from tamp_chairs.sequencer.base import ChairOutcome, Sequencer, SequenceResult
from tamp_chairs.sequencer.greedy import GreedyOptions, GreedySequencer

__all__ = ["ChairOutcome", "GreedyOptions", "GreedySequencer", "SequenceResult", "Sequencer"]
