"""The whole jobs: one trial (:mod:`~gaitfsr.pipeline.assess`), a study
(:mod:`~gaitfsr.pipeline.cohort`), the synthetic demo (:mod:`~gaitfsr.pipeline.demo`) and the
body model's simulated swing (:mod:`~gaitfsr.pipeline.model_swing`).

``options`` parses the choices they share, ``outputs`` writes steps.csv and summary.json
(and owns their schema), ``subject_fsr`` computes and caches a subject's own FSR.
"""
