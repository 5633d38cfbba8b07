"""Builders of small synthetic inputs the tests share (rooms, sequences, benchmark sets, pipeline outputs)."""
