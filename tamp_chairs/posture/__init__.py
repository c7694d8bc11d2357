"""Posture selection (Sec. IV-B): candidates p1..p3, scorers (Eq. 1 as "paper"), selection."""

from tamp_chairs.posture.base import Candidate, GraspMode, PostureScorer, ScoringContext
from tamp_chairs.posture.candidates import CandidateOffsets, grasp_candidates, stow_candidates
from tamp_chairs.posture.clearance import ClearanceScorer, ClearanceScorerOptions
from tamp_chairs.posture.paper import PaperScorer, PaperScorerOptions, paper_score
from tamp_chairs.posture.selection import (
    RegraspDecision,
    Selection,
    regrasp_decision,
    select_candidates,
)

__all__ = [
    "Candidate",
    "CandidateOffsets",
    "ClearanceScorer",
    "ClearanceScorerOptions",
    "GraspMode",
    "PaperScorer",
    "PaperScorerOptions",
    "PostureScorer",
    "RegraspDecision",
    "ScoringContext",
    "Selection",
    "grasp_candidates",
    "paper_score",
    "regrasp_decision",
    "select_candidates",
    "stow_candidates",
]
