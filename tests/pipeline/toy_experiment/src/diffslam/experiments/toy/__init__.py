"""A toy experiment that the end-to-end tests add to a clone by the README's "Adding a model" recipe: a constant
predictor of a small synthetic series, with its table, stages and report (`tests/pipeline/conftest.py`)."""
