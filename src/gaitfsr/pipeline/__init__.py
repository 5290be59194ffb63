"""The whole jobs: one trial (:mod:`~gaitfsr.pipeline.assess`), a study
(:mod:`~gaitfsr.pipeline.cohort`) and the synthetic demo (:mod:`~gaitfsr.pipeline.demo`).

``options`` parses the choices they share, ``outputs`` writes steps.csv and summary.json
(and owns their schema), ``subject_fsr`` computes and caches a subject's own FSR.
"""
