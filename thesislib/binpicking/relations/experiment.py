"""Deprecated: notebook 03's pieces now live in modules of one idea each --
:mod:`~thesislib.binpicking.relations.arms` (the arms and the models by kind),
:mod:`~thesislib.binpicking.relations.ablation` (the 2^3 ablation) and
:mod:`~thesislib.binpicking.relations.protocol` (train, choose on validation, score on test);
this alias goes in the next release."""

import warnings

from .ablation import ABLATION, FACTORS, ablation_key, main_effects  # noqa: F401
from .arms import MODEL_KINDS, arm_name, make_model  # noqa: F401
from .protocol import (CURVE_SETS, fragment_free_scores, held_out_scores, load_scenes, scores_at,  # noqa: F401
                       train_with_curves)

warnings.warn("thesislib.binpicking.relations.experiment is split into relations.arms, relations.ablation and "
              "relations.protocol", DeprecationWarning, stacklevel=2)
