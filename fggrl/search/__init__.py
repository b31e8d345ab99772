"""Searching the readings of the paper for the front of fit to section 6 against departures from its text.

``spec`` reads a search file (specs/searches/*.toml) and grades its values (fggrl.specs.grades);
``objective`` is the statistic a trial is judged by; ``propose`` chooses the points, level by level;
``optimize`` runs them in seeded batches on ``pool``'s workers and keeps them in the optuna study of
``storage``; ``confirm`` re-runs each level's best on held-out seeds; ``front`` builds the front and
applies the rule that picks the profile, which ``profile`` writes; ``effects`` says which readings matter.
"""
